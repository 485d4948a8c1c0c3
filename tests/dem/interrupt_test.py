"""SIGINT and SIGTERM during `selfcharge dem`: the run stops within a second,
exits 1 with one line, keeps its checkpoint and writes no summary.json; the
resumed run ends bit-identical to an uninterrupted one (datasets compared
with h5py, an independent reader)."""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

BIN = os.environ["SELFCHARGE_BIN"]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


d = tempfile.mkdtemp(prefix="selfcharge_interrupt_")
try:
    cfg = os.path.join(d, "bed.toml")
    with open(cfg, "w") as f:
        f.write("[bed]\ngrains = 24\n[box]\nlx_m = 0.006\n[run]\nsettle_max_s = 0.01\nt_end_s = 0.03\n"
                "[charging]\nchi_e = 1.0\neta = 1.0\n[output]\nsnapshot_interval_s = 0.005\n"
                "checkpoint_interval_s = 0.005\n")
    whole = os.path.join(d, "whole")
    r = subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", whole], capture_output=True, text=True)
    check(r.returncode == 0, f"uninterrupted run exits 0 ({r.stderr.strip()[-200:]})")
    for sig in (signal.SIGINT, signal.SIGTERM):
        out = os.path.join(d, f"cut_{int(sig)}")
        p = subprocess.Popen([BIN, "-q", "dem", "--config", cfg, "--out", out],
                             stderr=subprocess.PIPE, text=True)
        # Wait until the first checkpoint exists, then interrupt.
        deadline = time.time() + 120
        while not os.path.exists(os.path.join(out, "checkpoint.h5")) and time.time() < deadline and p.poll() is None:
            time.sleep(0.05)
        t0 = time.time()
        p.send_signal(sig)
        try:
            err = p.communicate(timeout=10)[1]
        except subprocess.TimeoutExpired:
            p.kill()
            err = p.communicate()[1]
        dt = time.time() - t0
        name = signal.Signals(sig).name
        check(p.returncode == 1, f"{name}: exit code {p.returncode} (1 expected)")
        check(dt < 1.0, f"{name}: stopped {dt:.2f} s after the signal")
        lines = [l for l in err.strip().splitlines() if l]
        check(len(lines) == 1 and lines[0].startswith("selfcharge: error: interrupted"), f"{name}: one line: {lines}")
        check(os.path.exists(os.path.join(out, "checkpoint.h5")), f"{name}: checkpoint kept")
        check(not os.path.exists(os.path.join(out, "summary.json")), f"{name}: no summary.json")
        check(not os.path.exists(os.path.join(out, "dem.h5")), f"{name}: no dem.h5 under its final name")
        r = subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", out, "--resume"], capture_output=True, text=True)
        check(r.returncode == 0, f"{name}: --resume exits 0 ({r.stderr.strip()[-200:]})")
        with h5py.File(os.path.join(whole, "dem.h5")) as a, h5py.File(os.path.join(out, "dem.h5")) as b:
            for ds in ("/particles/all/position/value", "/particles/all/charge/value", "/timeseries/q_bar_C",
                       "/timeseries/kinetic_energy_J", "/observables/abs_charge_C"):
                check(np.array_equal(a[ds][()], b[ds][()]), f"{name}: {ds} bit-identical after resume")
finally:
    shutil.rmtree(d, ignore_errors=True)
print("FAILED" if failures else "all interrupt checks passed")
sys.exit(1 if failures else 0)
