"""Checks one `selfcharge turing --solver euler --map` output directory:
the summary.json keys of docs/contract.md and the HDF5 datasets docs/turing.md
promises (with units and long_name), read back with h5py."""
import json
import math
import sys

import h5py

out = sys.argv[1]
d = json.load(open(f"{out}/summary.json"))
problems = [k for k in ["rate_fit_log10_per_unit", "rate_fit_log10_stderr_per_unit", "rate_dispersion_ln_per_unit",
                        "rate_dispersion_log10_per_unit", "rate_fit_vs_dispersion", "prediction", "onset", "solver",
                        "euler_stable", "dt_limit", "pattern", "transient_end", "linear_region"] if k not in d]
# Old keys are gone: every rate key names its base and time unit.
problems += ["old key " + k for k in ["rate_log10", "rate_ln", "rate_dispersion", "rate_dispersion_log10"] if k in d]
if d.get("rate_fit_vs_dispersion", {}).get("reason") not in ("agree", "run_too_short", "transient", "oscillatory",
                                                              "euler_diverged", "unexplained"):
    problems.append("rate_fit_vs_dispersion.reason")
if d.get("solver") != "euler" or not d.get("euler_stable"):
    problems.append("solver/euler_stable")
if not (isinstance(d.get("rate_dispersion_ln_per_unit"), float) and d["rate_dispersion_ln_per_unit"] >= 0):
    problems.append("rate_dispersion_ln_per_unit")
with h5py.File(f"{out}/turing.h5") as f:
    for name in ["time", "mean_abs_C", "mean_abs_P", "conserved_mean", "snapshots/time", "snapshots/P",
                 "snapshots/C", "exact/mean_abs_C", "dispersion/kappa2", "dispersion/rate", "transient/sum_norm"]:
        if name not in f or "units" not in f[name].attrs or "long_name" not in f[name].attrs:
            problems.append("turing.h5:" + name)
    if f["snapshots/C"].shape[1:] != (8, 8, 4):
        problems.append("snapshot shape")
    if f["time"].shape != f["mean_abs_C"].shape:
        problems.append("series shape")
with h5py.File(f"{out}/rate_map.h5") as f:
    for name in ["A", "A_minus_B", "rate_dispersion_ln_per_unit", "rate_dispersion_log10_per_unit",
                 "rate_nontrivial_ln_per_unit", "onset", "onset_discrete", "rate_fit_log10_per_unit",
                 "rate_fit_log10_stderr_per_unit", "dx"]:
        if name not in f or "units" not in f[name].attrs:
            problems.append("rate_map.h5:" + name)
    if f["rate_dispersion_ln_per_unit"].shape != (3, 3):
        problems.append("map shape")
print(problems or "ok")
sys.exit(1 if problems else 0)
