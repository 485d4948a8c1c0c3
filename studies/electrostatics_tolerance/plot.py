#!/usr/bin/python3
"""CPU time against the observables' change from tolerance 1e-2, per seed.

  plot.py OUT_ROOT OUT.png

Left: the rate of log10 q_bar minus the 1e-2 run's, in combined standard
errors; right: q_bar over the last 0.3 s relative to the 1e-2 run's; x the
run's CPU seconds (one thread); a marker per setting, a colour per seed.
"""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from table import load  # noqa: E402

root, out = sys.argv[1], sys.argv[2]
runs = load(root)
fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
marks = {0.01: "o", 0.03: "s", 0.1: "^", "maps": "D"}
for seed in sorted({k[1] for k in runs}):
    ref = runs.get((0.01, seed))
    if ref is None:
        continue
    for tol, mk in marks.items():
        s = runs.get((tol, seed))
        if s is None:
            continue
        sig = math.hypot(s["rate_log10_stderr_per_s"], ref["rate_log10_stderr_per_s"])
        dr = (s["rate_log10_per_s"] - ref["rate_log10_per_s"]) / sig if sig > 0 else 0.0
        dq = s["_sat"][0] / ref["_sat"][0] - 1.0
        name = tol if isinstance(tol, str) else "tol %g" % tol
        ax[0].plot(s["_cpu_s"], dr, mk, color="C%d" % seed, ms=8, label="%s, seed %d" % (name, seed))
        ax[1].errorbar(s["_cpu_s"], dq, yerr=s["_sat"][1] / ref["_sat"][0], fmt=mk, color="C%d" % seed, ms=8)
ax[0].axhspan(-2, 2, color="0.9", zorder=0)
ax[0].set_ylabel("rate − rate(tol 1e-2) [combined σ]")
ax[1].set_ylabel("q̄ last 0.3 s / q̄(tol 1e-2) − 1 (bar: its sd)")
for a in ax:
    a.set_xlabel("CPU seconds of the 0.7 s run (one thread)")
    a.axhline(0, color="k", lw=0.5)
ax[0].legend(fontsize=7, ncol=2)
fig.suptitle("Paper's charging bed (χe = η = 1), 0.7 s kicked: electrostatics settings against the observables")
fig.tight_layout()
fig.savefig(out, dpi=110)
