"""A checkpoint written before it recorded the first-touch gap ran with the
text's own gap, or else the default of then, 0.05 R: the default config
(now 0.25 R) is refused with one line and exit 2; configs that set the gap
themselves (0.05 or 0.25) resume and end equal to their uninterrupted run.
The old checkpoint is made by deleting the attribute with h5py."""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

BIN = os.environ["SELFCHARGE_BIN"]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def run(args):
    return subprocess.run([BIN, "-q", *args], capture_output=True, text=True, timeout=600)


d = tempfile.mkdtemp(prefix="selfcharge_ckdefaults_")
base = ("[bed]\ngrains = 12\n[box]\nlx_m = 0.006\nly_m = 0.006\n[run]\nsettle_max_s = 0.01\nt_end_s = 0.03\n"
        "[charging]\nchi_e = 1.0\neta = 1.0\n%s[output]\nsample_interval_s = 0.001\nsnapshot_interval_s = 0.01\n"
        "checkpoint_interval_s = 0.002\n")
for name, extra in (("default", ""), ("explicit", "separation_gap_rel = 0.05\n"),
                    ("explicit025", "separation_gap_rel = 0.25\n")):
    cfg = os.path.join(d, name + ".toml")
    open(cfg, "w").write(base % extra)
    whole, cut = os.path.join(d, name + "_whole"), os.path.join(d, name + "_cut")
    r = run(["dem", "--config", cfg, "--out", whole])
    check(r.returncode == 0, f"{name}: the whole run exits 0 ({r.stderr.strip()[-200:]})")
    r = run(["dem", "--config", cfg, "--out", cut, "--max-steps", "6000"])
    ck = os.path.join(cut, "checkpoint.h5")
    check(os.path.exists(ck), f"{name}: a stopped run keeps its checkpoint")
    with h5py.File(ck, "r+") as f:
        check(f["/meta"].attrs["first_touch_gap_rel"] == (0.05 if name == "explicit" else 0.25),
              f"{name}: the checkpoint records the gap it ran with")
        del f["/meta"].attrs["first_touch_gap_rel"]  # as a checkpoint of the build before
    r = run(["dem", "--config", cfg, "--out", cut, "--resume"])
    lines = r.stderr.strip().splitlines()
    if name == "default":
        check(r.returncode == 2 and len(lines) == 1 and "first-touch gap 0.05 R (the default of the build that wrote it)"
              in lines[0] and "0.25 R" in lines[0], f"default: refused, one line ({lines})")
    else:
        check(r.returncode == 0, f"{name}: resumes ({lines[-1:] if lines else ''})")
        if r.returncode == 0:
            with h5py.File(os.path.join(whole, "dem.h5")) as a, h5py.File(os.path.join(cut, "dem.h5")) as b:
                q = "/timeseries/q_bar_C"
                check(np.array_equal(a[q][()], b[q][()]), f"{name}: q_bar equal to the uninterrupted run")
shutil.rmtree(d, ignore_errors=True)
if failures:
    sys.exit(f"{len(failures)} failed")
