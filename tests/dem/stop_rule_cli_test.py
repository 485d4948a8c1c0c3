"""[run] stop_when = "rate_known" through the binary on a 20-grain charging
bed: the run ends itself before t_end_s, says why in summary.json
(stopped_because), its last sample is the stop, and a run stopped part-way
(--max-steps, at several points) and resumed stops at the same step with the same outputs
(every dataset bit-identical, tests/determinism/h5compare.py)."""
import json
import os
import subprocess
import sys
import tempfile

import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "determinism"))
from h5compare import compare, strip_wall  # noqa: E402

BIN = os.environ["SELFCHARGE_BIN"]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg, flush=True)
    if not cond:
        failures.append(msg)


CFG = """[box]
lx_m = 0.0048
ly_m = 0.0048
[bed]
grains = 20
[run]
settle_max_s = 0.05
t_end_s = 0.5
stop_when = "rate_known"
stop_flat_s = 0.02
stop_check_interval_s = 0.005
[charging]
chi_e = 1.0
eta = 1.0
[output]
sample_interval_s = 2e-4
snapshot_interval_s = 0.005
checkpoint_interval_s = 0.01
"""

d = tempfile.mkdtemp(prefix="selfcharge_stop_rule_")
cfg = os.path.join(d, "bed.toml")
with open(cfg, "w") as f:
    f.write(CFG)
one = os.path.join(d, "one")
r = subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", one], capture_output=True, text=True)
check(r.returncode == 0, f"the run exits 0 ({r.stderr.strip()[-200:]})")
with open(os.path.join(one, "summary.json")) as f:
    s = json.load(f)
why = s.get("stopped_because", "")
check(why.startswith("rate_known: "), f"stopped_because names the rule: {why!r}")
check(s["agitation_s"] < 0.5 - 1e-6, f"it ended before t_end_s: {s['agitation_s']:.4g} s of 0.5 s")
with h5py.File(os.path.join(one, "dem.h5")) as f:
    t = f["/timeseries/time_s"][()]
    steps = f["/timeseries/step"][()]
check(len(set(steps.tolist())) == len(steps), "no step is sampled twice")
check(abs(t[-1] - (s["agitation_s"] + s["settle"]["end_s"])) < 1e-12, "the last sample is the stop")

# Stopped part-way (--max-steps) at several points before the stop, some
# inside the interval the rule stopped in, then resumed: the same stop.
for back in (40, 700, 2100):
    cut = os.path.join(d, f"cut{back}")
    subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", cut, "--max-steps", str(s["steps"] - back)],
                   capture_output=True, text=True)
    check(os.path.exists(os.path.join(cut, "checkpoint.h5")) and not os.path.exists(os.path.join(cut, "summary.json")),
          f"--max-steps {s['steps'] - back} leaves a checkpoint before the rule stops the run")
    r = subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", cut, "--resume"], capture_output=True, text=True)
    check(r.returncode == 0, f"the resumed run exits 0 ({r.stderr.strip()[-200:]})")
    diffs, n = compare(os.path.join(one, "dem.h5"), os.path.join(cut, "dem.h5"))
    check(n > 0 and not diffs, f"cut {back} steps before: dem.h5 bit-identical to the uninterrupted run {diffs[:4]}")
    with open(os.path.join(cut, "summary.json")) as f:
        s2 = json.load(f)
    check(strip_wall(s) == strip_wall(s2), f"cut {back} steps before: summary.json equal apart from wall-clock keys")
print("FAILED" if failures else "all stop-rule checks passed")
sys.exit(1 if failures else 0)
