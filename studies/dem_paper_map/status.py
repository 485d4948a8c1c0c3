#!/usr/bin/python3
"""Where the paper-size DEM map stands: one markdown row per point kept in
studies/dem_paper_map/points/ (rate, stop reason, simulated and wall time),
and the totals.

    /usr/bin/python3 studies/dem_paper_map/status.py [KEPT_DIR]
"""
import json
import os
import sys

here = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
rec = os.path.join(here, "sweep.json")
if not os.path.isfile(rec):
    sys.exit("status: %s has no sweep.json (no point kept yet)" % here)
sw = json.load(open(rec))
chi, eta = sw["chi_e"], sw["eta"]
n = sw["points"]


def fmt(v, p=3):
    return "—" if v is None else ("%.*g" % (p, v))


print("| point | χe | η | rate (decades/s) | stopped because | kicked (s) | first touches / grain / s | q̄ end (pC) | wall (s) |")
print("|---|---|---|---|---|---|---|---|---|")
done, wall = 0, 0.0
for i in range(n):
    iy, ix = divmod(i, len(chi))
    p = os.path.join(here, "points", "p%05d" % i, "summary.json")
    if not os.path.isfile(p):
        print("| p%05d | %g | %g | (not yet) | | | | | |" % (i, chi[ix], eta[iy]))
        continue
    s = json.load(open(p))
    done += 1
    w = s.get("wall_s") or 0.0
    wall += w
    r, e = s.get("rate_log10_per_s"), s.get("rate_log10_stderr_per_s")
    q = s.get("q_bar_final_C")
    print("| p%05d | %g | %g | %s ± %s | %s | %s | %s | %s | %s |" % (
        i, chi[ix], eta[iy], fmt(r), fmt(e, 2), s.get("stopped_because", ""), fmt(s.get("agitation_s")),
        fmt(s.get("touches_per_grain_per_s")), fmt(q * 1e12 if q else None), fmt(w, 4)))
print()
print("%d of %d points finished; %.0f s of wall time in all (%.1f h)." % (done, n, wall, wall / 3600))
