#!/usr/bin/python3
"""The tolerance study's table from its runs' outputs.

  table.py OUT_ROOT [--export DIR]

OUT_ROOT holds one `selfcharge dem` output per run, named tol<T>_seed<S> or
maps_seed<S> (the preset). Per run: tolerance, seed, rate of log10 q_bar
with its standard error, q_bar over the last 0.3 s (mean and sd, from
dem.h5), breathing period, far refreshes, largest measured force error,
wall and CPU time (GNU time in OUT_ROOT/NAME.log). Then each looser setting
against 1e-2 on the same seed: the rate difference in combined standard
errors, the saturation q_bar ratio, the CPU-time ratio.
--export copies each summary.json to DIR/NAME.json and writes q_bar(t)
every 10 ms to DIR/NAME_q_bar.csv (small; kept in the repo).
"""
import json
import math
import os
import re
import shutil
import sys

import h5py
import numpy as np


def cpu_s(root, name):
    """User + system seconds from GNU time's lines in OUT_ROOT/NAME.log (all run segments)."""
    try:
        txt = open(os.path.join(root, name + ".log")).read()
    except OSError:
        return float("nan")
    v = re.findall(r"(?:User|System) time \(seconds\): ([0-9.]+)", txt)
    return sum(map(float, v)) if v else float("nan")


def series(root, name):
    with h5py.File(os.path.join(root, name, "dem.h5"), "r") as f:
        return f["/timeseries/time_s"][...], f["/timeseries/q_bar_C"][...]


def saturation(root, name):
    """Mean and standard deviation of q_bar (pC) over the last 0.3 s."""
    t, q = series(root, name)
    w = t >= t[-1] - 0.3
    return 1e12 * float(np.mean(q[w])), 1e12 * float(np.std(q[w]))


def load(root, export=None):
    runs = {}
    for name in sorted(os.listdir(root)):
        m = re.fullmatch(r"(?:tol([0-9.e-]+)|maps)_seed(\d+)", name)
        p = os.path.join(root, name, "summary.json")
        if not m or not os.path.exists(p):
            continue
        s = json.load(open(p))
        s["_name"], s["_cpu_s"], s["_sat"] = name, cpu_s(root, name), saturation(root, name)
        runs[(float(m.group(1)) if m.group(1) else "maps", int(m.group(2)))] = s
        if export:
            os.makedirs(export, exist_ok=True)
            shutil.copy(p, os.path.join(export, name + ".json"))
            t, q = series(root, name)
            keep = np.searchsorted(t, np.arange(t[0], t[-1], 0.01))
            with open(os.path.join(export, name + "_q_bar.csv"), "w") as o:
                o.write("time_s,q_bar_C\n")
                for k in keep:
                    o.write("%.6g,%.6g\n" % (t[k], q[k]))
    return runs


def label(tol):
    return tol if isinstance(tol, str) else "%g" % tol


def order(kv):
    (tol, seed), _ = kv
    return (isinstance(tol, str), 0.0 if isinstance(tol, str) else tol, seed)


def breathing(s):
    b = s.get("breathing", {})
    return "%.3f s" % b["period_s"] if b.get("detected") else "none"


def main():
    root = sys.argv[1]
    export = sys.argv[sys.argv.index("--export") + 1] if "--export" in sys.argv else None
    runs = load(root, export)
    print("| setting | seed | rate (decades/s) | q̄ last 0.3 s (pC, mean ± sd) | breathing | far refreshes | largest force error | wall (s) | CPU (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (tol, seed), s in sorted(runs.items(), key=order):
        e = s["electrostatics"]
        print("| %s | %d | %.2f ± %.2f | %.1f ± %.1f | %s | %d | %.2g | %.0f | %.0f |" % (
            label(tol), seed, s["rate_log10_per_s"], s["rate_log10_stderr_per_s"], s["_sat"][0], s["_sat"][1],
            breathing(s), e["far_refreshes"], e["measured_rel_force_error"], s["wall_s"], s["_cpu_s"]))
    print()
    print("| setting | seed | rate − rate(1e-2), combined σ | saturation q̄ / q̄(1e-2) | CPU / CPU(1e-2) |")
    print("|---|---|---|---|---|")
    for (tol, seed), s in sorted(runs.items(), key=order):
        ref = runs.get((0.01, seed))
        if tol == 0.01 or ref is None:
            continue
        d = s["rate_log10_per_s"] - ref["rate_log10_per_s"]
        sig = math.hypot(s["rate_log10_stderr_per_s"], ref["rate_log10_stderr_per_s"])
        print("| %s | %d | %+.2f (%+.1f σ) | %.3f | %.2f |" % (
            label(tol), seed, d, d / sig if sig > 0 else float("nan"), s["_sat"][0] / ref["_sat"][0],
            s["_cpu_s"] / ref["_cpu_s"]))


if __name__ == "__main__":
    main()
