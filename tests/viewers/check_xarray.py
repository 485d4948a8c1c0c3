"""Opens the HDF5 outputs with xarray (h5netcdf engine), as a user would, and
selects by coordinate: dimension scales must give every dataset named
dimensions tied to its coordinates. Usage: check_xarray.py ANALYZE_DIR TURING_DIR DEM_DIR"""
import json
import os
import sys

import numpy as np
import xarray as xr

an, tu, de = sys.argv[1:4]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def opened(path, group=None):
    return xr.open_dataset(path, engine="h5netcdf", group=group)


p = opened(os.path.join(an, "analysis.h5"), "profiles")
check(p.gray.dims == ("t", "height"), f"profiles/gray dims {p.gray.dims}")
row = p.gray.sel(t=p.t.values[2])
check(np.array_equal(row.values, p.gray.values[2]), "gray.sel(t=...) is the third profile")
check(p.height.attrs.get("units") in ("px", "mm"), "height carries its units")
h = opened(os.path.join(an, "analysis.h5"), "heights")
check(h.h.dims == ("t",) and float(h.h.sel(t=h.t.values[0])) == float(h.h.values[0]), "heights/h over t")
s = opened(os.path.join(an, "analysis.h5"), "superpositions")
check(s.images.dims == ("t_mid", "row", "column"), f"superpositions/images dims {s.images.dims}")
lv = opened(os.path.join(an, "analysis.h5"), "level")
check(lv.scores.dims == ("candidates",), "level/scores over candidates")

t = opened(os.path.join(tu, "turing.h5"))
check(t.mean_abs_C.dims == ("time",), f"turing mean_abs_C dims {t.mean_abs_C.dims}")
check(float(t.mean_abs_C.sel(time=0.0)) == float(t.mean_abs_C.values[0]), "mean_abs_C.sel(time=0)")
sn = opened(os.path.join(tu, "turing.h5"), "snapshots")
check(sn.C.dims == ("time", "x", "y", "z"), f"snapshots/C dims {sn.C.dims}")
m = opened(os.path.join(tu, "rate_map.h5"))
check(m.rate_dispersion_ln_per_unit.dims == ("A_minus_B", "A"), f"rate map dims {m.rate_dispersion_ln_per_unit.dims}")
v = m.rate_dispersion_ln_per_unit.sel(A=m.A.values[-1], A_minus_B=m.A_minus_B.values[0])
check(float(v) == float(m.rate_dispersion_ln_per_unit.values[0, -1]), "rate_map.sel(A=..., A_minus_B=...)")

d = opened(os.path.join(de, "dem.h5"), "timeseries")
check(d.kinetic_energy_J.dims == ("time_s",), f"dem timeseries dims {d.kinetic_energy_J.dims}")
last = d.kinetic_energy_J.sel(time_s=d.time_s.values[-1])
check(float(last) == float(d.kinetic_energy_J.values[-1]), "kinetic_energy_J.sel(time_s=...)")
pos = xr.open_dataset(os.path.join(de, "dem.h5"), engine="h5netcdf",
                      group="particles/all/position", phony_dims="sort")
check(pos.step.dims == ("time",) and pos.value.shape[0] == pos.time.size,
      f"H5MD position: step over time, value has one row per time ({pos.value.dims})")
ec = opened(os.path.join(de + "_charged", "dem.h5"), "electrostatics_checks")
check(ec.error_before_refresh.dims == ("time_s",) and ec.time_s.size >= 1,
      f"electrostatics_checks over time_s ({ec.error_before_refresh.dims}, {ec.time_s.size} rows)")
with open(os.path.join(de + "_charged", "summary.json")) as f:
    es = json.load(f)["electrostatics"]
check(ec.time_s.size == es["error_checks"], f"one row per measurement ({ec.time_s.size} vs {es['error_checks']})")
worst = max(float(ec.error_before_refresh.max()), float(ec.error_after_refresh.max()))
check(worst == es["measured_rel_force_error"], f"the largest row is summary's measured_rel_force_error ({worst})")
print("FAILED" if failures else "all xarray checks passed")
sys.exit(1 if failures else 0)
