"""SIGKILL at random moments (docs/hardening.md, groups kill9_dem,
kill9_sweep). A kill -9 runs no handler: what is on disk must already be
safe. `dem` with a checkpoint every few steps is killed again and again
(several kills land inside a checkpoint write: its temporary is on disk),
resumed each time; the end must equal an uninterrupted run bit for bit
(every dataset of dem.h5 compared with h5py, exact equality). A DEM sweep
killed several times and rerun must give the uninterrupted map and final
grains.

usage: kill9.py dem|sweep"""
import json
import os
import random
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

from harness import BIN, check, finish, listing, run, tmpdir, write

d = tmpdir()
GROUP = sys.argv[1]
rng = random.Random(int(os.environ.get("SELFCHARGE_KILL_SEED", "20170104")))

# Wall-clock quantities differ between any two runs; everything else must not.
WALL = {"wall_s", "particle_steps_per_s", "command_line"}


def datasets(path):
    out = {}
    with h5py.File(path) as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
    return out


def same_h5(a, b, label):
    da, db = datasets(a), datasets(b)
    check(set(da) == set(db), f"{label}: the same datasets ({len(da)} vs {len(db)})")
    bad = [k for k in da if k in db and not (da[k].shape == db[k].shape and
                                             np.array_equal(da[k], db[k], equal_nan=da[k].dtype.kind == "f"))]
    check(not bad, f"{label}: all {len(da)} datasets bit-identical (differing: {bad[:5]})")


def summary(path):
    s = json.load(open(path))
    return {k: v for k, v in s.items() if k not in WALL}


STREAM, STREAM_COPY = ".dem.h5.partial", ".dem.h5.checkpointed"


def opens(path):
    try:
        with h5py.File(path, "r"):
            return True
    except OSError:
        return False


def ruin_streams(top):
    """Cuts every partial stream below `top` that has a checkpoint beside it to a third of its
    length (the worst a kill during an HDF5 metadata write can leave). Returns how many."""
    n = 0
    for root, _, files in os.walk(top):
        if STREAM in files and "checkpoint.h5" in files:
            path = os.path.join(root, STREAM)
            with open(path, "r+b") as f:
                f.truncate(os.path.getsize(path) // 3)
            n += 1
    return n


def kill_at(args, moment, out):
    """Runs the job; SIGKILLs it at `moment`: ("after", seconds) or ("checkpoint", n), the latter as
    soon as the n-th checkpoint temporary appears (a kill inside the checkpoint write).
    Returns (killed, a checkpoint temporary was on disk at the kill); when the job ended by itself
    first, (False, its exit code)."""
    p = subprocess.Popen([BIN, "-q", *args], stderr=subprocess.DEVNULL)
    kind, value = moment
    seen = 0
    t0 = time.time()
    in_write = False
    last = None
    while p.poll() is None and time.time() - t0 < 300:
        if kind == "after" and time.time() - t0 >= value:
            break
        if kind == "checkpoint":
            try:
                tmp = [n for n in os.listdir(out) if n.startswith(".checkpoint.h5.tmp-")]
            except FileNotFoundError:
                tmp = []
            if tmp and tmp[0] != last:
                seen += 1
                last = tmp[0]
                if seen >= value:
                    in_write = True
                    break
        time.sleep(0.0005 if kind == "checkpoint" else 0.005)
    if p.poll() is not None:
        return False, p.returncode
    p.send_signal(signal.SIGKILL)
    p.wait()
    left = [n for n in os.listdir(out) if n.startswith(".checkpoint.h5.tmp-")] if os.path.isdir(out) else []
    return True, in_write and bool(left)


if GROUP == "dem":
    # 24 grains with charging: a checkpoint (state, contacts, charge model) every
    # 0.0002 s of simulated time, i.e. every few tens of steps.
    cfg = write(os.path.join(d, "bed.toml"),
                "[bed]\ngrains = 24\n[box]\nlx_m = 0.006\nly_m = 0.006\n[run]\nsettle_max_s = 0.01\nt_end_s = 0.012\n"
                "[charging]\nchi_e = 1.0\neta = 1.0\n[output]\nsample_interval_s = 0.0005\n"
                "snapshot_interval_s = 0.002\ncheckpoint_interval_s = 0.0002\n")
    whole = os.path.join(d, "whole")
    t0 = time.time()
    r = run(["dem", "--config", cfg, "--out", whole], timeout=900)
    whole_s = time.time() - t0
    check(r.returncode == 0, f"uninterrupted run exits 0 in {whole_s:.1f} s ({r.stderr.strip()[-200:]})")
    out = os.path.join(d, "killed")
    kills, in_write, resumed = 0, 0, False
    # Kills at random times and inside checkpoint writes, alternating.
    plan = []
    for k in range(8):
        plan.append(("checkpoint", rng.randint(1, 6)) if k % 2 else ("after", rng.uniform(0.08, 0.2) * whole_s))
    finished_rc = None  # a resumed run that reached the end before its planned kill
    for moment in plan:
        args = ["dem", "--config", cfg, "--out", out] + (["--resume"] if resumed else [])
        killed, during = kill_at(args, moment, out)
        if not killed:
            finished_rc = during
            break
        kills += 1
        in_write += during
        # Killed before the first checkpoint: the next run starts afresh in the same directory.
        resumed = os.path.exists(os.path.join(out, "checkpoint.h5"))
    print(f"     {kills} kills, {in_write} inside a checkpoint write")
    check(kills >= 6, f"the run was killed {kills} times (>= 6)")
    check(in_write >= 2, f"{in_write} kills landed inside a checkpoint write (>= 2)")
    if finished_rc is None:
        r = run(["dem", "--config", cfg, "--out", out, "--resume"], timeout=900)
        rc, why = r.returncode, r.stderr.strip()[-300:]
    else:
        rc, why = finished_rc, "the last planned run was not killed: it finished by itself"
    check(rc == 0, f"the last --resume completes ({why})")
    if rc == 0:
        same_h5(os.path.join(whole, "dem.h5"), os.path.join(out, "dem.h5"), "dem.h5 after 8 kills")
        check(summary(os.path.join(whole, "summary.json")) == summary(os.path.join(out, "summary.json")),
              "summary.json equal but for wall-clock keys")
        a, b = listing(whole), listing(out)
        check(sorted(a) == sorted(b), f"the same files as the uninterrupted run, no temporaries ({sorted(set(b) - set(a))})")
        # Killed in the instant after the stream became dem.h5 and before summary.json
        # (made by hand): --resume refuses with one line; a fresh run starts over.
        os.remove(os.path.join(out, "summary.json"))
        r = run(["dem", "--config", cfg, "--out", out, "--resume"])
        check(r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "without --resume" in r.stderr,
              f"--resume of a run killed while finishing: exit 2, one line ({r.stderr.strip()})")
        r = run(["dem", "--config", cfg, "--out", out], timeout=900)
        check(r.returncode == 0, f"a fresh run in its directory completes ({r.stderr.strip()[-200:]})")
        same_h5(os.path.join(whole, "dem.h5"), os.path.join(out, "dem.h5"), "dem.h5 of the fresh run")

        # A kill while the library writes the stream's metadata can leave
        # .dem.h5.partial unopenable (seen under load). Made by hand: kill after a
        # checkpoint, cut the stream to a third; --resume must start from the
        # stream's copy at the checkpoint and end equal to the uninterrupted run.
        cut = os.path.join(d, "cut_stream")
        p = subprocess.Popen([BIN, "-q", "dem", "--config", cfg, "--out", cut], stderr=subprocess.DEVNULL)
        deadline = time.time() + 300
        while p.poll() is None and time.time() < deadline and not (
                os.path.exists(os.path.join(cut, "checkpoint.h5")) and
                os.path.exists(os.path.join(cut, STREAM_COPY))):
            time.sleep(0.002)
        p.send_signal(signal.SIGKILL)
        p.wait()
        ruin_streams(cut)
        check(not opens(os.path.join(cut, STREAM)), "the cut stream does not open in h5py")
        r = run(["dem", "--config", cfg, "--out", cut, "--resume"], timeout=900)
        check(r.returncode == 0, f"--resume over an unopenable stream completes ({r.stderr.strip()[-300:]})")
        if r.returncode == 0:
            same_h5(os.path.join(whole, "dem.h5"), os.path.join(cut, "dem.h5"), "dem.h5 after the cut stream")
            check(sorted(listing(whole)) == sorted(listing(cut)), "the same files, no temporaries, no stream copy")

elif GROUP == "sweep":
    cfg = write(os.path.join(d, "sweep.toml"),
                "[sweep]\nchi_e = [0.5, 1.0]\neta = [0.5, 1.0]\nseed_stride = 1\n"
                "[dem.box]\nlx_m = 0.006\nly_m = 0.006\n[dem.bed]\ngrains = 10\n"
                "[dem.run]\nsettle_max_s = 0.01\nt_end_s = 0.02\n"
                "[dem.output]\nsample_interval_s = 0.001\nsnapshot_interval_s = 0.005\ncheckpoint_interval_s = 0.001\n")
    ref = os.path.join(d, "ref")
    t0 = time.time()
    r = run(["sweep", "dem", "--config", cfg, "--out", ref], timeout=900)
    whole_s = time.time() - t0
    check(r.returncode == 0, f"uninterrupted sweep exits 0 in {whole_s:.1f} s ({r.stderr.strip()[-200:]})")
    out = os.path.join(d, "killed")
    kills, ruined = 0, 0
    # Each rerun resumes the finished points and checkpoints, so it has less
    # left to do: kills early in each run (5–20% of the whole) keep five
    # attempts from finishing the sweep before three kills landed, also when
    # the machine is busier during the reference run than after it.
    for k in range(5):
        killed, _ = kill_at(["sweep", "dem", "--config", cfg, "--out", out], ("after", rng.uniform(0.05, 0.2) * whole_s),
                            out)
        kills += killed
        ruined += ruin_streams(out) if killed else 0
    print(f"     {kills} kills, {ruined} point streams cut to a third after them")
    check(kills >= 3, f"the sweep was killed {kills} times (>= 3)")
    r = run(["sweep", "dem", "--config", cfg, "--out", out], timeout=900)
    check(r.returncode == 0, f"the rerun completes ({r.stderr.strip()[-300:]})")
    if r.returncode == 0:
        same_h5(os.path.join(ref, "rate_map.h5"), os.path.join(out, "rate_map.h5"), "rate_map.h5")
        for i in range(4):
            p = f"points/p{i:05d}"
            a, b = summary(os.path.join(ref, p, "summary.json")), summary(os.path.join(out, p, "summary.json"))
            check(a == b, f"{p}: summary.json equal but for wall-clock keys")
            same_h5(os.path.join(ref, p, "dem.h5"), os.path.join(out, p, "dem.h5"), p + "/dem.h5")
        tmps = [n for n in listing(out) if os.path.basename(n).startswith(".")]
        check(not tmps, f"no temporaries left in the sweep directory ({tmps[:4]})")
        # The instant a kill can still hit: a point whose stream just became dem.h5,
        # before its summary.json (checkpoint.h5 and dem.h5, no partial stream). Made by hand.
        os.remove(os.path.join(out, "points", "p00002", "summary.json"))
        r = run(["sweep", "dem", "--config", cfg, "--out", out], timeout=900)
        s = json.load(open(os.path.join(out, "summary.json"))) if r.returncode == 0 else {}
        check(r.returncode == 0 and s.get("computed_now") == 1,
              f"a point killed while finishing is run again ({r.returncode}, {s.get('computed_now')}: {r.stderr.strip()[-200:]})")
        same_h5(os.path.join(ref, "rate_map.h5"), os.path.join(out, "rate_map.h5"), "rate_map.h5 after it")
        check(summary(os.path.join(ref, "points/p00002/summary.json")) ==
              summary(os.path.join(out, "points/p00002/summary.json")), "p00002 equal to the uninterrupted point")
else:
    sys.exit("unknown group " + GROUP)
finish(d)
