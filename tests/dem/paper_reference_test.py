"""scripts/paper_reference.py on runs with known answers: a synthetic run
whose q_bar grows 3 decades at 1 decade/s from the first kick, after a dip of
0.05 decades, then stays flat; a second at other parameters; a reference file
of three statements. The measured values and the verdicts are checked
against the construction, and bad input exits 2."""
import json
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

SCRIPT = os.environ["PAPER_REFERENCE_SCRIPT"]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def make_run(d, name, chi_e, eta, rate):
    run = os.path.join(d, name)
    os.makedirs(run)
    t = np.arange(0, 6.0, 0.01)
    kick = 0.5
    lq = np.full_like(t, -14.0)  # 0.01 pC
    ag = t >= kick
    tau = t[ag] - kick
    # A dip of 0.05 decades over the first 0.1 s, then growth to +3 decades.
    l = np.where(tau < 0.1, -14.0 - 0.5 * tau, -14.05 + rate * (tau - 0.1))
    lq[ag] = np.minimum(l, -11.0)
    with h5py.File(os.path.join(run, "dem.h5"), "w") as f:
        f["/timeseries/time_s"] = t
        f["/timeseries/q_bar_C"] = 10.0 ** lq
        f["/timeseries/phase"] = ag.astype(np.int64)
    with open(os.path.join(run, "summary.json"), "w") as f:
        json.dump({"charging": {"chi_e": chi_e, "eta": eta}, "rate_log10_per_s": rate,
                   "r_cg": {"bed_final": 0.2, "fastest_layers_final": 0.9},
                   "breathing": {"detected": False}, "bed_state": {"most_charged_layer_D": 14.5}}, f)
    return run


d = tempfile.mkdtemp(prefix="selfcharge_paper_ref_")
a = make_run(d, "a", 0.6, 1.0, 1.0)
b = make_run(d, "b", 1.0, 1.0, 20.0)
ref = os.path.join(d, "ref.toml")
with open(ref, "w") as f:
    f.write('[[statement]]\nid = "growth"\nsays = "x"\nwhere = "w"\nquantity = "growth_decades"\n'
            'expect = { min = 2.5, max = 3.5 }\nwhen = { eta = 1.0 }\n'
            '[[statement]]\nid = "time_scale"\nsays = "x"\nwhere = "w"\nquantity = "time_to_saturation_s"\n'
            'expect = { min = 2.5, max = 10.0 }\nwhen = { chi_e = 0.6, eta = 1.0 }\n'
            '[[statement]]\nid = "onset"\nsays = "x"\nwhere = "w"\nquantity = "rate_log10_per_s"\n'
            'expect = { min = -1e9, max = 0.0 }\nwhen = { chi_e = 0.2, eta = 1.0 }\n'
            '[[statement]]\nid = "transient"\nsays = "x"\nwhere = "w"\nquantity = "initial_dip_decades"\n'
            'expect = { min = 0.01, max = 10.0 }\nwhen = {}\n')
r = subprocess.run([sys.executable, SCRIPT, a, b, "--reference", ref], capture_output=True, text=True)
check(r.returncode == 0, f"exit 0 ({r.stderr.strip()})")
lines = {ln.split()[0]: ln for ln in r.stdout.splitlines() if ln.strip()}
print(r.stdout)
# Growth: both runs grow 3 decades (from the value at the first kick to the top).
check("growth" in lines and lines["growth"].split()[1] == "match" and "= 3 (a); 3 (b)" in lines["growth"],
      "growth: 3 decades in both runs, a match")
# Time to within 0.1 decades of the top: a reaches -11.1 at tau = 0.1 + 2.95 = 3.05 s
# (the first sample at or past it: 3.05 or 3.06 s in floating point).
check("time_scale" in lines and ("3.05 (a)" in lines["time_scale"] or "3.06 (a)" in lines["time_scale"])
      and "(b)" not in lines["time_scale"] and " match " in lines["time_scale"],
      "time scale: 3.05 s for the chi_e = 0.6 run only, a match")
check("onset" in lines and "not measured" in lines["onset"], "onset: no run at chi_e = 0.2, not measured")
check("transient" in lines and "0.05 (a)" in lines["transient"], "transient: the 0.05-decade dip is measured")
r = subprocess.run([sys.executable, SCRIPT, os.path.join(d, "missing")], capture_output=True, text=True)
check(r.returncode == 2 and r.stderr.startswith("paper_reference: error:"), f"a missing run exits 2 ({r.stderr.strip()})")
print("FAILED" if failures else "all paper_reference checks passed")
sys.exit(1 if failures else 0)
