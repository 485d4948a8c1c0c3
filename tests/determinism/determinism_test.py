"""Determinism of the simulators' outputs, compared bit for bit with h5py
(h5compare.py: every group, dataset and attribute of every .h5 file the run
leaves, wall-clock fields excepted):

  dem direct|near_far|near_far_inner|near_far_held
                        a charging bed (130 grains: the electrostatics' team
                        threshold is 128 targets; near_far_inner: near_far
                        with electrostatics.near_inner_rel = 1.25; near_far_held:
                        near_far with electrostatics.near_rate = false) with the threaded loops forced
                        ([execution] parallel_min_grains = 0), run with
                        OMP_NUM_THREADS=1 and =2; and a run stopped part-way
                        (--max-steps, then SIGINT) and resumed (--resume) with the
                        other thread count, against the uninterrupted run.
  turing                the exact and Euler solvers with a fitted rate map,
                        OMP_NUM_THREADS=1 against =2.

The reference is the run itself under another schedule: docs/dem.md promises
results that do not depend on the thread count and a resume that continues
the same trajectory."""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from h5compare import compare, strip_wall  # noqa: E402

BIN = os.environ["SELFCHARGE_BIN"]
failures = []

def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg, flush=True)
    if not cond:
        failures.append(msg)


def run(args, threads, expect=0):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    r = subprocess.run([BIN] + args, capture_output=True, text=True, env=env)
    check(r.returncode == expect,
          f"{' '.join(args[:2])} ... with {threads} thread(s) exits {r.returncode} ({r.stderr.strip()[-300:]})")
    return r


def same_outputs(dir_a, dir_b, what, skip=("checkpoint.h5",)):
    files = sorted(f for f in os.listdir(dir_a) if f.endswith(".h5") and f not in skip)
    check(len(files) > 0, f"{what}: {dir_a} holds .h5 outputs ({files})")
    for f in files:
        pb = os.path.join(dir_b, f)
        if not os.path.exists(pb):
            check(False, f"{what}: {f} missing from {dir_b}")
            continue
        diffs, n = compare(os.path.join(dir_a, f), pb)
        check(n > 0 and not diffs, f"{what}: {f}: {n} datasets bit-identical {diffs[:5]}")
    with open(os.path.join(dir_a, "summary.json")) as fa, open(os.path.join(dir_b, "summary.json")) as fb:
        a, b = strip_wall(json.load(fa)), strip_wall(json.load(fb))
    check(a == b, f"{what}: summary.json equal apart from wall-clock keys")


def dem(method, d):
    cfg = os.path.join(d, "bed.toml")
    # near_far_inner: near_far with the inner zone following the motion
    # between near evaluations (its state is in the checkpoint too).
    # near_far_held: the held forces without their rate (near_rate = false).
    extra = {"near_far_inner": "near_inner_rel = 1.25\nnear_rate = false\n",
             "near_far_held": "near_rate = false\n"}.get(method, "")
    with open(cfg, "w") as f:
        # 1.5 ms: about 800 steps, the bed's first floor contacts charge it.
        f.write("[box]\nlx_m = 0.012\nly_m = 0.012\n[bed]\ngrains = 130\n"
                "[run]\nsettle_max_s = 0.001\nt_end_s = 0.0015\n"
                "[charging]\nchi_e = 1.0\neta = 1.0\n"
                f"[electrostatics]\nmethod = \"{method.replace('_inner', '').replace('_held', '')}\"\n{extra}"
                "[execution]\nparallel_min_grains = 0\n"
                "[output]\nsnapshot_interval_s = 0.0005\ncheckpoint_interval_s = 0.0005\n")
    one, two = os.path.join(d, "t1"), os.path.join(d, "t2")
    r1 = run(["dem", "--config", cfg, "--out", one], 1)
    r2 = run(["dem", "--config", cfg, "--out", two], 2)
    # The start line names the thread count: the two runs really differ in it.
    check(", 1 threads" in r1.stderr and ", 2 threads" in r2.stderr,
          f"{method}: the runs used 1 and 2 threads")
    same_outputs(one, two, f"{method}: 1 vs 2 threads")
    with h5py.File(os.path.join(one, "dem.h5")) as f:
        q = np.abs(f["/particles/all/charge/value"][-1])
    # Not a vacuous comparison: the grains carry charge, so the field acts.
    check(np.count_nonzero(q) > 0, f"{method}: {np.count_nonzero(q)} grains charged at the end")

    # Stopped twice (a step budget, then a signal) and resumed, threads alternating.
    cut = os.path.join(d, "cut")
    run(["dem", "--config", cfg, "--out", cut, "--max-steps", "301"], 2)
    check(os.path.exists(os.path.join(cut, "checkpoint.h5")) and not os.path.exists(os.path.join(cut, "summary.json")),
          f"{method}: --max-steps leaves a checkpoint and no summary.json")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    ck = os.path.join(cut, "checkpoint.h5")
    before = os.stat(ck).st_mtime_ns
    p = subprocess.Popen([BIN, "-q", "dem", "--config", cfg, "--out", cut, "--resume"],
                         stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + 120
    while p.poll() is None and time.time() < deadline and os.stat(ck).st_mtime_ns == before:
        time.sleep(0.02)
    interrupted = p.poll() is None
    if interrupted:
        p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=60)[1]
    check(p.returncode == (1 if interrupted else 0), f"{method}: SIGINT during the resumed run: exit {p.returncode} ({err.strip()[-200:]})")
    run(["-q", "dem", "--config", cfg, "--out", cut, "--resume"], 2)
    same_outputs(one, cut, f"{method}: uninterrupted vs stopped twice and resumed")


def turing(d):
    args = ["--nx", "16", "--ny", "16", "--nz", "6", "--t-end", "4e4", "--map", "--map-fit",
            "--map-A", "0:0.001:3", "--map-AmB", "-0.001:0.0005:3"]
    for solver in ("exact", "euler"):
        one, two = os.path.join(d, solver + "1"), os.path.join(d, solver + "2")
        run(["-q", "turing", "--out", one, "--solver", solver] + args, 1)
        run(["-q", "turing", "--out", two, "--solver", solver] + args, 2)
        same_outputs(one, two, f"turing {solver}: 1 vs 2 threads")


d = tempfile.mkdtemp(prefix="selfcharge_determinism_")
try:
    what = sys.argv[1]
    if what == "dem":
        dem(sys.argv[2], d)
    elif what == "turing":
        turing(d)
    else:
        sys.exit(f"unknown case {what}")
finally:
    shutil.rmtree(d, ignore_errors=True)
print("FAILED" if failures else "all determinism checks passed")
sys.exit(1 if failures else 0)
