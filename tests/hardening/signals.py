"""SIGINT and SIGTERM during `analyze` and `sweep` (docs/hardening.md, groups
signals_analyze, signals_sweep): the process stops within a second of the
signal, exits 1 with one line, leaves no final file of the interrupted job,
and keeps what a rerun continues (a sweep's finished points, a DEM point's
checkpoint). References: the listing of the directory, and for the sweep
the map of an uninterrupted run (exact equality, h5py).

usage: signals.py analyze|sweep_turing|sweep_dem"""
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

from harness import BIN, check, finish, listing, run, synth, tmpdir, write

d = tmpdir()
GROUP = sys.argv[1]


TICK = os.sysconf("SC_CLK_TCK")


def stat(pid):
    """(state, user + system CPU seconds of the process's own threads, not its children)."""
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return f[0], (int(f[11]) + int(f[12])) / TICK


def wall_bound():
    """1 s on an idle machine. On a loaded one a process gets a share of the
    cores only, so the wall-clock bound is 1 s times the run queue per core
    (the CPU-time bound below stays 1 s)."""
    return max(1.0, os.getloadavg()[0] / os.cpu_count())


def interrupt(label, args, ready, sig, delay=0.0, timeout=300):
    """Starts the job, waits until ready(p) says it is working (+ delay), sends
    `sig`; checks that it stops within a second (CPU time spent after the
    signal < 1 s, wall time < wall_bound()), exits 1, says so in one line."""
    p = subprocess.Popen([BIN, "-q", *args], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + timeout
    while not ready(p) and p.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    time.sleep(delay)
    if p.poll() is not None:
        check(False, f"{label}: the job ended before the signal (exit {p.returncode}): {p.stderr.read()[-300:]}")
        return None, p.returncode, []
    bound = wall_bound()
    cpu0 = stat(p.pid)[1]
    t0 = time.time()
    p.send_signal(sig)
    # Until it is a zombie: its stat then holds its final CPU time.
    state, cpu1 = stat(p.pid)
    while state != "Z" and time.time() - t0 < 60:
        time.sleep(0.002)
        state, cpu1 = stat(p.pid)
    dt = time.time() - t0
    if state != "Z":
        p.kill()
    p.wait()
    err = p.stderr.read()
    cpu = cpu1 - cpu0
    lines = [l for l in err.splitlines() if l.strip()]
    name = signal.Signals(sig).name
    check(p.returncode == 1, f"{label} {name}: exit {p.returncode} (want 1)")
    check(cpu < 1.0 and dt < bound,
          f"{label} {name}: stopped {dt:.2f} s after the signal (bound {bound:.1f} s), {cpu:.2f} s of CPU (< 1 s)")
    check(len(lines) == 1 and lines[0].startswith("selfcharge: error: interrupted"),
          f"{label} {name}: one line: {lines[:3]}")
    return dt, p.returncode, lines


def reading(p, path):
    """The process has `path` open (it is past its start-up and reading its input)."""
    try:
        fds = os.listdir(f"/proc/{p.pid}/fd")
    except OSError:
        return False
    for fd in fds:
        try:
            if os.readlink(f"/proc/{p.pid}/fd/{fd}") == path:
                return True
        except OSError:
            pass
    return False


def same_maps(a, b):
    with h5py.File(a) as fa, h5py.File(b) as fb:
        return set(fa) == set(fb) and all(np.array_equal(fa[k][()], fb[k][()], equal_nan=True) for k in fa)


def done_points(out):
    p = os.path.join(out, "points")
    if not os.path.isdir(p):
        return []
    return sorted(n for n in os.listdir(p) if os.path.exists(os.path.join(p, n, "summary.json")))


if GROUP == "analyze":
    # A video long enough that decoding takes seconds on a loaded machine.
    video = os.path.join(d, "long.avi")
    synth(video, width=320, height=240, duration=20.0)
    t0 = time.time()
    r = run(["analyze", video, "--out", os.path.join(d, "whole")])
    whole_s = time.time() - t0
    check(r.returncode == 0, f"uninterrupted analyze exits 0 in {whole_s:.1f} s ({r.stderr.strip()[-200:]})")
    # While decoding (the directory exists: the job is reading frames), while
    # analysis.h5 is written (its temporary exists) and while a figure is drawn
    # (its gnuplot script exists), both signals.
    def has(out, part):
        return lambda p: os.path.isdir(out) and any(part in n for n in os.listdir(out))
    for k, (sig, stage) in enumerate([(signal.SIGINT, "decoding"), (signal.SIGTERM, "decoding"),
                                      (signal.SIGINT, "writing analysis.h5"), (signal.SIGTERM, "drawing a figure")]):
        out = os.path.join(d, f"cut{k}")
        ready = {"decoding": lambda p: os.path.isdir(out), "writing analysis.h5": has(out, "analysis.h5"),
                 "drawing a figure": has(out, "profiles.gp")}[stage]
        interrupt(f"analyze ({stage})", ["analyze", video, "--out", out], ready, sig,
                  delay=0.2 if stage == "decoding" else 0.0)
        check(listing(out) is None, f"analyze cut {k}: the --out directory it created is gone ({listing(out)})")
    # An existing --out (with --force): the files of the earlier run stay, no temporaries.
    out = os.path.join(d, "whole")
    before = listing(out)
    interrupt("analyze --force over an earlier output", ["analyze", video, "--out", out, "--force"],
              lambda p: reading(p, video), signal.SIGINT, delay=0.2)
    after = listing(out)
    check(after == before, f"analyze --force interrupted: the earlier output is as it was ({sorted(after)[:5]})")
    check(not any(n.startswith(".") for n in after), "analyze --force interrupted: no temporaries left")

elif GROUP in ("sweep_turing", "sweep_dem"):
    if GROUP == "sweep_turing":
        sim = "turing"
        cfg = write(os.path.join(d, "sweep.toml"),
                    "[sweep]\nA = { min = 0.0, max = 0.001, n = 4 }\nA_minus_B = { min = -0.001, max = 0.0, n = 3 }\n"
                    "seed_stride = 1\n[turing]\nnx = 12\nny = 12\nnz = 6\nt_end = 5e4\nn_out = 100\n")
        npts = 12
    else:
        sim = "dem"
        cfg = write(os.path.join(d, "sweep.toml"),
                    "[sweep]\nchi_e = [0.5, 1.0]\neta = [0.5, 1.0]\nseed_stride = 1\n"
                    "[dem.box]\nlx_m = 0.006\nly_m = 0.006\n[dem.bed]\ngrains = 10\n"
                    "[dem.run]\nsettle_max_s = 0.01\nt_end_s = 0.03\n"
                    "[dem.output]\nsample_interval_s = 0.001\nsnapshot_interval_s = 0.005\n"
                    "checkpoint_interval_s = 0.002\n")
        npts = 4
    ref = os.path.join(d, "ref")
    r = run(["sweep", sim, "--config", cfg, "--out", ref], timeout=900)
    check(r.returncode == 0, f"uninterrupted {sim} sweep exits 0 ({r.stderr.strip()[-200:]})")
    for sig in (signal.SIGINT, signal.SIGTERM):
        out = os.path.join(d, f"cut_{int(sig)}")
        if sim == "turing":
            ready = lambda p: len(done_points(out)) >= 2  # noqa: E731
        else:  # inside the second point, after its first checkpoint
            ready = lambda p: os.path.exists(os.path.join(out, "points", "p00001", "checkpoint.h5"))  # noqa: E731
        interrupt(f"sweep {sim}", ["sweep", sim, "--config", cfg, "--out", out], ready, sig, timeout=900)
        name = signal.Signals(sig).name
        kept = done_points(out)
        check(len(kept) >= (2 if sim == "turing" else 1) and len(kept) < npts,
              f"sweep {sim} {name}: {len(kept)} finished point(s) kept")
        for f in ("rate_map.h5", "rate_map.png", "summary.json"):
            check(not os.path.exists(os.path.join(out, f)), f"sweep {sim} {name}: no {f} (the map is not merged)")
        errs = [n for n in os.listdir(os.path.join(out, "points")) if n.endswith(".error.txt")]
        check(not errs, f"sweep {sim} {name}: no point is recorded as failed ({errs})")
        tmps = [n for n, _ in listing(out).items() if os.path.basename(n).startswith(".") and ".tmp-" in n]
        check(not tmps, f"sweep {sim} {name}: no temporaries ({tmps})")
        if sim == "dem":
            check(os.path.exists(os.path.join(out, "points", "p00001", "checkpoint.h5")),
                  f"sweep dem {name}: the interrupted point keeps its checkpoint")
        r = run(["sweep", sim, "--config", cfg, "--out", out], timeout=900)
        check(r.returncode == 0, f"sweep {sim} {name}: the rerun exits 0 ({r.stderr.strip()[-200:]})")
        s = json.load(open(os.path.join(out, "summary.json")))
        check(s["points_done"] == npts and s["computed_now"] == npts - len(kept),
              f"sweep {sim} {name}: the rerun ran only the {npts - len(kept)} missing point(s) ({s['computed_now']})")
        check(same_maps(os.path.join(ref, "rate_map.h5"), os.path.join(out, "rate_map.h5")),
              f"sweep {sim} {name}: interrupted + rerun map equals the uninterrupted map exactly")
        if sim == "dem":
            fg = [json.load(open(os.path.join(o, "points", f"p{i:05d}", "summary.json")))["final_grains"]
                  for o in (ref, out) for i in range(npts)]
            check(fg[:npts] == fg[npts:], f"sweep dem {name}: every point's final grains bit-identical")
else:
    sys.exit("unknown group " + GROUP)
finish(d)
