#!/usr/bin/python3
"""The paper's Fig. 2a from DEM runs: log10 q̄(t) of several runs overlaid,
each with its fitted growth line, labelled by (χe, η).

    /usr/bin/python3 scripts/plot_fig2a.py RUN_DIR|SWEEP_DIR ... --out fig2a.png

Each argument is a `selfcharge dem` output directory (summary.json + dem.h5)
or a `selfcharge sweep dem` directory (its points/p*/ are taken in order).
q̄ is /timeseries/q_bar_C of dem.h5 over the agitated phase (phase 1); the
line is the run's own fit (summary.json rate_log10_per_s over fit_window_s),
drawn through the least-squares intercept of log10 q̄ at that slope over
the window (the fit's own intercept: same points, same slope). Time starts
at the end of settling, as in the paper's figure.

Plotted with gnuplot (as every figure of the project); the script is saved
beside the PNG (fig2a.gp) so the figure can be restyled and redrawn. Needs
h5py (Debian python3-h5py, in scripts/setup-deps.sh). Exit 2 on bad input,
one line on stderr.
"""
import argparse
import json
import os
import sys

import h5py
import numpy as np

import gnuplot_png  # scripts/gnuplot_png.py, beside this script


def fail(msg, code=2):
    sys.stderr.write("plot_fig2a: error: " + msg + "\n")
    sys.exit(code)


def run_dirs(paths):
    out = []
    for p in paths:
        if os.path.isfile(os.path.join(p, "sweep.json")):
            pts = os.path.join(p, "points")
            found = sorted(d for d in os.listdir(pts) if os.path.isfile(os.path.join(pts, d, "dem.h5"))) \
                if os.path.isdir(pts) else []
            if not found:
                fail(p + " is a sweep without finished DEM points (no points/p*/dem.h5)")
            out += [os.path.join(pts, d) for d in found]
        elif os.path.isfile(os.path.join(p, "summary.json")) and os.path.isfile(os.path.join(p, "dem.h5")):
            out.append(p)
        else:
            fail(p + " is neither a dem run (summary.json + dem.h5) nor a dem sweep (sweep.json)")
    return out


def load(d):
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    with h5py.File(os.path.join(d, "dem.h5"), "r") as h:
        if "/timeseries/q_bar_C" not in h:
            fail(d + "/dem.h5 has no /timeseries/q_bar_C (a run without the charge model?)")
        t = h["/timeseries/time_s"][()]
        q = h["/timeseries/q_bar_C"][()]
        ph = h["/timeseries/phase"][()]
    keep = (ph == 1) & (q > 0)
    if keep.sum() < 2:
        fail(d + ": fewer than two agitated samples with q_bar > 0")
    settle = s.get("settle", {}).get("end_s", 0.0) or 0.0
    ch = s.get("charging", {})
    run = {"dir": d, "t": t[keep] - settle, "lq": np.log10(q[keep]),
           "chi_e": ch.get("chi_e"), "eta": ch.get("eta"), "rate": s.get("rate_log10_per_s"),
           "window": s.get("fit_window_s"), "line": None}
    if run["rate"] is not None and run["window"]:
        a, b = run["window"]
        w = (t >= a) & (t <= b) & keep
        if w.sum() >= 2:
            c = np.mean(np.log10(q[w]) - run["rate"] * t[w])
            run["line"] = ([a - settle, b - settle], [c + run["rate"] * a, c + run["rate"] * b])
    return run


def label(r):
    txt = "chi_e = %g, eta = %g" % (r["chi_e"], r["eta"])
    if r["rate"] is not None:
        txt += ": %.3g decades/s" % r["rate"]
    return txt


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", help="dem run directories or dem sweep directories")
    ap.add_argument("--out", required=True, help="PNG to write (the gnuplot script goes beside it)")
    ap.add_argument("--size", default="900,600", help="width,height in pixels (default 900,600)")
    ap.add_argument("--title", default="DEM: log10 q-bar(t) and fitted growth (paper Fig. 2a)")
    a = ap.parse_args()
    size = gnuplot_png.parse_size(a.size, fail)
    runs = [load(d) for d in run_dirs(a.dirs)]
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]
    blocks, plots = [], []
    for k, r in enumerate(runs):
        blocks.append("$q%d << EOD\n" % k + "".join("%.9g %.9g\n" % p for p in zip(r["t"], r["lq"])) + "EOD\n")
        col = colours[k % len(colours)]
        plots.append("$q%d using 1:2 with lines lw 1.5 lc rgb '%s' title '%s'" % (k, col, label(r)))
        if r["line"]:
            (t0, t1), (y0, y1) = r["line"]
            blocks.append("$f%d << EOD\n%.9g %.9g\n%.9g %.9g\nEOD\n" % (k, t0, y0, t1, y1))
            plots.append("$f%d using 1:2 with lines lw 3 dt 2 lc rgb '%s' notitle" % (k, col))
    body = ("".join(blocks) +
            "set xlabel 't after settling (s)'\nset ylabel 'log10 q-bar (C)'\nset grid\n"
            "set key left top\nset title '%s' noenhanced\n" % a.title.replace("'", "") +
            "plot " + ", \\\n     ".join(plots) + "\n")
    out = gnuplot_png.write(body, a.out, size, fail)
    print("plot_fig2a: %d runs -> %s" % (len(runs), out))


if __name__ == "__main__":
    main()
