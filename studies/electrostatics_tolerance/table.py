#!/usr/bin/python3
"""The tolerance study's table from its runs' summaries.

  table.py OUT_ROOT [--export DIR]

OUT_ROOT holds one `selfcharge dem` output per run, named tol<T>_seed<S>.
Per run: tolerance, seed, rate of log10 q_bar with its standard error, q_bar
at the end, breathing period, far refreshes, largest measured force error,
wall time. Then each looser tolerance against 1e-2 on the same seed: the rate
difference in combined standard errors, the q_bar ratio, the wall-time ratio.
--export copies each summary.json to DIR/NAME.json (small; kept in the repo).
"""
import json
import math
import os
import re
import shutil
import sys

root = sys.argv[1]
export = sys.argv[sys.argv.index("--export") + 1] if "--export" in sys.argv else None
runs = {}
for name in sorted(os.listdir(root)):
    m = re.fullmatch(r"tol([0-9.e-]+)_seed(\d+)", name)
    p = os.path.join(root, name, "summary.json")
    if not m or not os.path.exists(p):
        continue
    s = json.load(open(p))
    runs[(float(m.group(1)), int(m.group(2)))] = s
    if export:
        os.makedirs(export, exist_ok=True)
        shutil.copy(p, os.path.join(export, name + ".json"))

def breathing(s):
    b = s.get("breathing", {})
    return "%.3f s" % b["period_s"] if b.get("detected") else "none"

print("| tolerance | seed | rate (decades/s) | q̄ end (pC) | breathing | far refreshes | largest force error | wall (s) |")
print("|---|---|---|---|---|---|---|---|")
for (tol, seed), s in sorted(runs.items()):
    e = s["electrostatics"]
    print("| %g | %d | %.2f ± %.2f | %.1f | %s | %d | %.2g | %.0f |" % (
        tol, seed, s["rate_log10_per_s"], s["rate_log10_stderr_per_s"], 1e12 * s["q_bar_final_C"],
        breathing(s), e["far_refreshes"], e["measured_rel_force_error"], s["wall_s"]))
print()
print("| tolerance | seed | rate − rate(1e-2), combined σ | q̄ end / q̄ end(1e-2) | wall / wall(1e-2) |")
print("|---|---|---|---|---|")
for (tol, seed), s in sorted(runs.items()):
    ref = runs.get((0.01, seed))
    if tol == 0.01 or ref is None:
        continue
    d = s["rate_log10_per_s"] - ref["rate_log10_per_s"]
    sig = math.hypot(s["rate_log10_stderr_per_s"], ref["rate_log10_stderr_per_s"])
    print("| %g | %d | %+.2f (%+.1f σ) | %.3f | %.2f |" % (
        tol, seed, d, d / sig if sig > 0 else float("nan"), s["q_bar_final_C"] / ref["q_bar_final_C"],
        s["wall_s"] / ref["wall_s"]))
