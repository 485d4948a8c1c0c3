#!/usr/bin/python3
"""The bed's breathing (paper Fig. 3c, 4) in time: q̄(t) and Δz(t) of one DEM
charging run over a window, one above the other, with their correlation.

    /usr/bin/python3 scripts/plot_breathing.py RUN_DIR --out breathing.png [--window T0 T1]

RUN_DIR is a `selfcharge dem` output directory (summary.json + dem.h5). The
series are /timeseries/q_bar_C and /timeseries/delta_z_m of dem.h5 (every
sample, agitated phase only); the default window is the second after the
first second of agitation (clipped to the run), past the growth. The title
gives the period the run detected (summary.json `breathing`), if any.

The script prints the Pearson correlation of the two series at zero lag,
each detrended by a least-squares line over the window (as the detection
detrends them): −1 is antiphase, the bed most expanded when q̄ is lowest.
The frames of dem.h5 (`snapshot_interval_s`) are usually too sparse for a
period of tens of ms; the samples are not.

Plotted with gnuplot (as every figure of the project); the script is saved
beside the PNG (breathing.gp). Needs h5py and numpy (Debian python3-h5py,
python3-numpy, in scripts/setup-deps.sh). Exit 2 on bad input, one line on
stderr.
"""
import argparse
import json
import os
import sys

import h5py
import numpy as np

import gnuplot_png  # scripts/gnuplot_png.py, beside this script


def fail(msg, code=2):
    sys.stderr.write("plot_breathing: error: " + msg + "\n")
    sys.exit(code)


def load(d):
    sj, h5 = os.path.join(d, "summary.json"), os.path.join(d, "dem.h5")
    if not (os.path.isfile(sj) and os.path.isfile(h5)):
        fail(d + " is not a dem run (needs summary.json and dem.h5)")
    try:
        with open(sj) as f:
            s = json.load(f)
        with h5py.File(h5, "r") as h:
            for k in ("time_s", "q_bar_C", "delta_z_m", "phase"):
                if "/timeseries/" + k not in h:
                    fail(h5 + " has no /timeseries/" + k + " (a run without the charge model?)")
            t = h["/timeseries/time_s"][()]
            q = h["/timeseries/q_bar_C"][()]
            dz = h["/timeseries/delta_z_m"][()]
            ph = h["/timeseries/phase"][()]
    except (OSError, ValueError) as e:
        fail(d + ": cannot read the run: " + str(e).splitlines()[0])
    keep = (ph == 1) & np.isfinite(q) & np.isfinite(dz)
    return s, t[keep], q[keep], dz[keep]


def detrended(t, y):
    a = np.vstack([t, np.ones_like(t)]).T
    c = np.linalg.lstsq(a, y, rcond=None)[0]
    return y - a @ c


def correlation(t, q, dz):
    """Pearson correlation at zero lag of the two series, each detrended by a line."""
    x, y = detrended(t, q), detrended(t, dz)
    den = np.sqrt(np.dot(x, x) * np.dot(y, y))
    return float(np.dot(x, y) / den) if den > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="a selfcharge dem output directory")
    ap.add_argument("--out", required=True, help="PNG to write (the gnuplot script goes beside it)")
    ap.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                    help="time window in s (default: the second after the first second of agitation)")
    ap.add_argument("--size", default="1000,600", help="width,height in pixels (default 1000,600)")
    a = ap.parse_args()
    size = gnuplot_png.parse_size(a.size, fail)
    s, t, q, dz = load(a.run)
    if len(t) < 8:
        fail(a.run + ": fewer than 8 agitated samples")
    if a.window:
        t0, t1 = a.window
        if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
            fail("--window needs T0 < T1 (got %g %g)" % (t0, t1))
    else:
        t0 = t[0] + 1.0 if t[-1] - t[0] > 1.0 else t[0]
        t1 = min(t0 + 1.0, t[-1])
    sel = (t >= t0) & (t <= t1)
    if sel.sum() < 8:
        fail("the window %g-%g s holds %d agitated samples (the run covers %g-%g s); need 8"
             % (t0, t1, int(sel.sum()), t[0], t[-1]))
    tw, qw, zw = t[sel], q[sel], dz[sel]
    r = correlation(tw, qw, zw)
    br = s.get("breathing") or {}
    if br.get("detected"):
        what = "breathing detected: period %.1f ms, relative amplitude %.0f%%" % (
            1e3 * br["period_s"], 100 * br["relative_amplitude"])
    else:
        what = "no breathing detected"
    title = "DEM: q-bar and {/Symbol D}z, %.3g-%.3g s (%s; correlation %.2f)" % (tw[0], tw[-1], what, r)
    block = "$b << EOD\n" + "".join("%.9g %.9g %.9g\n" % (x, 1e12 * y, 1e3 * z)
                                    for x, y, z in zip(tw, qw, zw)) + "EOD\n"
    body = (block +
            "set multiplot layout 2,1 title '%s'\n" % title.replace("'", "") +
            "set grid\nset key off\nset xrange [%.9g:%.9g]\n" % (tw[0], tw[-1]) +
            "set ylabel 'q-bar (pC)'\nplot $b using 1:2 with lines lw 1.5 lc rgb '#1f77b4'\n"
            "set xlabel 't (s)'\nset ylabel '{/Symbol D}z = <|z_c - z_i|> (mm)'\n"
            "plot $b using 1:3 with lines lw 1.5 lc rgb '#d62728'\n"
            "unset multiplot\n")
    out = gnuplot_png.write(body, a.out, size, fail)
    print("plot_breathing: window %.6g-%.6g s, %d samples, correlation(q_bar, delta_z) at zero lag %.4f; %s -> %s"
          % (tw[0], tw[-1], len(tw), r, what, out))


if __name__ == "__main__":
    main()
