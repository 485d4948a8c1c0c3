"""A `selfcharge dem` run that fails at the overlap guard keeps its last
checkpoint: exit 1 with one line naming it, checkpoint.h5 and failure.txt in
the directory, no summary.json and no dem.h5. Resumed with a wider
[run] overlap_guard_rel (the one option changed, besides a longer t_end_s in
the second case), it runs to the end, and its dem.h5 and summary equal — bit
for bit — those of a run that had the wider guard from the start (datasets
compared with h5py, an independent reader). A resume that changes any other
option is refused (exit 2); a run that fails before its first checkpoint
leaves no directory behind.

The scene: two charged grains meeting head-on at 1.3 m/s in free space. The
Walton–Braun loading spring k_l = 70 N/m stops them at the largest overlap
δ_max = v_rel sqrt(m*/k_l) ≈ 0.30 R, so a 25% guard trips during the
collision and a 40% guard lets it pass; checkpoints every 0.1 ms fall before
and inside the collision, so the kept one carries contact history."""
import json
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


def scene(guard, t_end=0.004, friction=0.4, ckpt=1e-4):
    return f"""[box]
lx_m = 0.01
ly_m = 0.01
bottom_wall = false
[run]
settle = false
kick = false
t_end_s = {t_end}
gravity_m_s2 = [0.0, 0.0, 0.0]
overlap_guard_rel = {guard}   # the option a resume may change
[contact]
friction = {friction}
[output]
sample_interval_s = 1e-5
snapshot_interval_s = 1e-4
checkpoint_interval_s = {ckpt}
[[grain]]
position_m   = [0.0035, 0.005, 0.005]
velocity_m_s = [0.65, 0.0, 0.0]
angular_velocity_rad_s = [0.0, 0.0, 30.0]
radius_m     = 0.00075
charges_pC   = [0.01, 0, 0, 0, 0, 0]
[[grain]]
position_m   = [0.0065, 0.0052, 0.005]
velocity_m_s = [-0.65, 0.0, 0.0]
radius_m     = 0.00075
charges_pC   = [0, -0.01, 0, 0, 0, 0]
"""


def run(cfg_text, out, *extra, name="cfg"):
    cfg = os.path.join(d, name + ".toml")
    with open(cfg, "w") as f:
        f.write(cfg_text)
    return subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", out, *extra],
                          capture_output=True, text=True)


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
    return out


def same_h5(a, b, what):
    da, db = datasets(a), datasets(b)
    check(sorted(da) == sorted(db), f"{what}: the same datasets ({len(da)})")
    diff = [k for k in da if k in db and not (da[k].shape == db[k].shape and
                                              np.array_equal(da[k], db[k], equal_nan=True))]
    check(not diff, f"{what}: every dataset bit-identical (differ: {diff[:5]})")


d = tempfile.mkdtemp(prefix="selfcharge_failed_run_")
try:
    # The reference: the wide guard from the start.
    wide = os.path.join(d, "wide")
    r = run(scene(0.40), wide, name="wide")
    check(r.returncode == 0, f"40% guard: the run finishes ({r.stderr.strip()[-300:]})")
    with open(os.path.join(wide, "summary.json")) as f:
        ref = json.load(f)
    with h5py.File(os.path.join(wide, "dem.h5"), "r") as f:
        peak = float(np.max(f["timeseries/max_overlap_rel"][()]))
        p999 = f["timeseries/overlap_p999_rel"][()]
        mx = f["timeseries/max_overlap_rel"][()]
    check(0.26 < peak < 0.40, f"the collision overlaps by {100 * peak:.1f}% (between the guards)")
    # One contact: its 99.9th percentile is the largest overlap itself.
    check(np.allclose(p999, mx, rtol=1e-12, atol=0), "overlap_p999_rel equals max_overlap_rel (to rounding) with one contact")

    for case, resume_text in (("wider guard", scene(0.40)), ("wider guard and a longer run", scene(0.40, t_end=0.006))):
        cut = os.path.join(d, "cut_" + case.split()[-1])
        r = run(scene(0.25), cut, name="narrow")
        lines = [l for l in r.stderr.strip().splitlines() if l]
        check(r.returncode == 1, f"{case}: the 25% guard stops the run with exit 1 (got {r.returncode})")
        check(len(lines) == 1 and "overlap guard" in lines[0] and os.path.join(cut, "checkpoint.h5") in lines[0],
              f"{case}: one line naming the guard and the checkpoint: {lines}")
        check(os.path.exists(os.path.join(cut, "checkpoint.h5")), f"{case}: checkpoint.h5 kept")
        check(os.path.exists(os.path.join(cut, "failure.txt")), f"{case}: failure.txt written")
        with open(os.path.join(cut, "failure.txt")) as f:
            check(f.read().strip() == lines[0].removeprefix("selfcharge: error: "),
                  f"{case}: failure.txt holds the error line")
        check(not os.path.exists(os.path.join(cut, "summary.json")), f"{case}: no summary.json")
        check(not os.path.exists(os.path.join(cut, "dem.h5")), f"{case}: no dem.h5 under its final name")
        with h5py.File(os.path.join(cut, "checkpoint.h5"), "r") as f:
            t_ck = f["meta"].attrs["time_s"]
            touching = int(np.sum(f["contacts/flags"][()].astype(np.int64) & 1))
        check(0.0 < t_ck < 0.004, f"{case}: the kept checkpoint is from inside the run (t = {t_ck:.6g} s)")
        if case == "wider guard":
            check(touching == 1, f"{case}: the kept checkpoint is inside the collision (touching contacts: {touching})")
        # The same failure again: refused (same guard), the checkpoint stays.
        if case == "wider guard":
            r = run(scene(0.25), cut, "--resume", name="narrow")
            check(r.returncode == 1 and os.path.exists(os.path.join(cut, "checkpoint.h5")),
                  f"{case}: a resume with the same guard fails again and keeps the checkpoint ({r.returncode})")
            # Another option changed: refused as before.
            r = run(scene(0.40, friction=0.3), cut, "--resume", name="other")
            check(r.returncode == 2 and "t_end_s and overlap_guard_rel" in r.stderr,
                  f"{case}: a resume with another friction is refused, exit 2 ({r.stderr.strip()[-200:]})")
            # A t_end_s before the checkpoint: refused.
            r = run(scene(0.40, t_end=0.0001), cut, "--resume", name="short")
            check(r.returncode == 2 and "t_end_s" in r.stderr,
                  f"{case}: a t_end_s before the checkpoint is refused, exit 2 ({r.stderr.strip()[-200:]})")
        r = run(resume_text, cut, "--resume", name="resume")
        check(r.returncode == 0, f"{case}: the resume with the wider guard finishes ({r.stderr.strip()[-300:]})")
        check(not os.path.exists(os.path.join(cut, "failure.txt")), f"{case}: failure.txt gone after the resume")
        if case == "wider guard":
            same_h5(os.path.join(cut, "dem.h5"), os.path.join(wide, "dem.h5"), case)
            with open(os.path.join(cut, "summary.json")) as f:
                s = json.load(f)
            check(s["final_grains"] == ref["final_grains"] and s["steps"] == ref["steps"],
                  f"{case}: summary final_grains and steps equal the wide run's")
        else:
            # Longer: the reference is a wide-guard run of the longer length.
            longer = os.path.join(d, "wide_longer")
            r = run(scene(0.40, t_end=0.006), longer, name="wide_longer")
            check(r.returncode == 0, f"{case}: reference finishes")
            same_h5(os.path.join(cut, "dem.h5"), os.path.join(longer, "dem.h5"), case)

    # No checkpoint yet when the guard trips: nothing is kept, as before.
    early = os.path.join(d, "early")
    r = run(scene(0.25, ckpt=0.003), early, name="early")
    check(r.returncode == 1 and not os.path.exists(early),
          f"a failure before the first checkpoint leaves no directory ({r.returncode}, {os.path.exists(early)})")
finally:
    shutil.rmtree(d, ignore_errors=True)

if failures:
    print(f"{len(failures)} check(s) failed", file=sys.stderr)
    sys.exit(1)
print("all checks passed")
