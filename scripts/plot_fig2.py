#!/usr/bin/python3
"""The paper's Fig. 2a, 2b and 2c from a DEM rate map (rate_map.h5 of
`selfcharge sweep dem`, e.g. the shipped sample_data/maps/dem_paper_map.h5).

    /usr/bin/python3 scripts/plot_fig2.py MAP.h5 --out-dir DIR [--chi-e 0.6] [--eta 1.0]

- fig2a.png: log10 q̄(t) from the first kick at fixed χe (default 0.6), one
  line per η (the paper's Fig. 2a: η = 0.2 … 1.0 at χe = 0.6);
- fig2b.png: the same at fixed η (default 1.0), one line per χe (Fig. 2b);
- fig2c.png: the growth rate of log10 q̄ over (χe, η), each cell labelled
  with its rate and marked + (grows), − (decays) or 0 (neither, within two
  standard errors), blank where no point finished (Fig. 2c and its onset).

The curves are the map's coarse log10_q_bar_C (every 10 ms of agitation,
kept per point); η = 0 points are not run (no charge can change, q̄ is
constant exactly) and appear only in fig2c. The χe and η asked for are
taken as the nearest values on the map's axes. Plotted with gnuplot (as
every figure of the project); each script is saved beside its PNG. Needs
h5py (Debian python3-h5py). Exit 2 on bad input, one line on stderr.
"""
import argparse
import os
import sys

import h5py
import numpy as np

import gnuplot_png  # scripts/gnuplot_png.py, beside this script

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]


def fail(msg, code=2):
    sys.stderr.write("plot_fig2: error: " + msg + "\n")
    sys.exit(code)


def load(path):
    if not os.path.isfile(path):
        fail(path + " does not exist")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        fail("%s is not an HDF5 file (%s)" % (path, e))
    with f:
        if f.attrs.get("simulator") != "dem":
            fail(path + " is not a DEM rate map (attribute simulator = %r)" % f.attrs.get("simulator"))
        for k in ("chi_e", "eta", "rate_log10_per_s", "rate_log10_stderr_per_s", "done"):
            if k not in f:
                fail("%s has no dataset %s" % (path, k))
        m = {k: f[k][()] for k in ("chi_e", "eta", "rate_log10_per_s", "rate_log10_stderr_per_s", "done")}
        m["stop"] = f["stop_reason"][()] if "stop_reason" in f else None
        m["meanings"] = f["stop_reason"].attrs["flag_meanings"].split() if "stop_reason" in f else []
        if "log10_q_bar_C" in f:
            m["t"] = f["time_from_first_kick_s"][()]
            m["lq"] = f["log10_q_bar_C"][()]
        else:
            m["t"], m["lq"] = None, None
        m["bed"] = str(f.attrs.get("bed", ""))
    return m


def nearest(values, v, name):
    k = int(np.argmin(np.abs(values - v)))
    if abs(values[k] - v) > 1e-9:
        sys.stderr.write("plot_fig2: %s = %g is not on the map's axis; taking %g\n" % (name, v, values[k]))
    return k


def curves(m, fixed_axis, k, title, out, size):
    """log10 q̄(t) of every finished, run point with index k on fixed_axis ('chi_e' or 'eta')."""
    if m["lq"] is None:
        fail("the map has no log10_q_bar_C (made before maps kept each point's q-bar); run the sweep again")
    other = "eta" if fixed_axis == "chi_e" else "chi_e"
    blocks, plots = [], []
    for j, v in enumerate(m[other]):
        iy, ix = (j, k) if fixed_axis == "chi_e" else (k, j)
        q = m["lq"][iy, ix, :]
        ok = np.isfinite(q)
        if not m["done"][iy, ix] or ok.sum() < 2:
            continue
        rate = m["rate_log10_per_s"][iy, ix]
        name = "%s = %g" % ("η" if other == "eta" else "χ_e", v)
        if np.isfinite(rate):
            name += ": %.3g ± %.2g decades/s" % (rate, m["rate_log10_stderr_per_s"][iy, ix])
        n = len(blocks)
        blocks.append("$q%d << EOD\n" % n + "".join("%.9g %.9g\n" % p for p in zip(m["t"][ok], q[ok])) + "EOD\n")
        plots.append("$q%d using 1:2 with lines lw 2 lc rgb '%s' title '%s'" % (n, COLOURS[n % len(COLOURS)], name))
    if not plots:
        fail("no finished, run point at %s = %g has a q-bar series" % (fixed_axis, m[fixed_axis][k]))
    body = ("".join(blocks) +
            "set xlabel 't after the first kick (s)'\nset ylabel 'log_{10} q-bar (C)'\nset grid\n"
            "set key left bottom box opaque\nset title '%s'\n" % title +
            "plot " + ", \\\n     ".join(plots) + "\n")
    return gnuplot_png.write(body, out, size, fail), len(plots)


def heat(m, out, size):
    chi, eta, r, se, done = m["chi_e"], m["eta"], m["rate_log10_per_s"], m["rate_log10_stderr_per_s"], m["done"]
    rows, labels = [], []
    for iy, e in enumerate(eta):
        for ix, c in enumerate(chi):
            v = r[iy, ix] if done[iy, ix] and np.isfinite(r[iy, ix]) else float("nan")
            rows.append("%.9g %.9g %s\n" % (c, e, "NaN" if not np.isfinite(v) else "%.9g" % v))
            if np.isfinite(v):
                s = se[iy, ix] if np.isfinite(se[iy, ix]) else 0.0
                not_run = m["stop"] is not None and m["meanings"][m["stop"][iy, ix]] == "eta_zero_not_run"
                word = "not run: 0" if not_run else ("grows" if v > 2 * s and v > 0 else
                                                    ("decays" if v < -2 * s else "neither"))
                text = word if not_run else "%+.2g\\n%s" % (v, word)
                labels.append("set label \"%s\" at %.9g,%.9g center front font ',10'\n" % (text, c, e))
        rows.append("\n")
    dx = (chi[1] - chi[0]) / 2 if len(chi) > 1 else 0.1
    dy = (eta[1] - eta[0]) / 2 if len(eta) > 1 else 0.1
    fin = r[(done == 1) & np.isfinite(r)]
    lim = max(float(np.max(np.abs(fin))) if fin.size else 1.0, 1e-12)
    body = ("$m << EOD\n" + "".join(rows) + "EOD\n" + "".join(labels) +
            "set xlabel 'χ_e'\nset ylabel 'η'\nset cblabel 'rate (decades of q-bar per s)'\n"
            "set xrange [%.9g:%.9g]\nset yrange [%.9g:%.9g]\n" % (chi[0] - dx, chi[-1] + dx, eta[0] - dy, eta[-1] + dy) +
            "set palette defined (-1 '#3b4cc0', 0 '#f7f7f7', 1 '#b40426')\nset cbrange [%.9g:%.9g]\n" % (-lim, lim) +
            "set title 'DEM growth rate of log_{10} q-bar (grows / decays: beyond two standard errors; paper Fig. 2c)'\n"
            "plot $m using 1:2:3 with image notitle\n")
    return gnuplot_png.write(body, out, size, fail)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("map", help="rate_map.h5 of a DEM sweep")
    ap.add_argument("--out-dir", required=True, help="directory for fig2a.png, fig2b.png, fig2c.png (and .gp)")
    ap.add_argument("--chi-e", type=float, default=0.6, help="χe of fig2a (default 0.6, as the paper's)")
    ap.add_argument("--eta", type=float, default=1.0, help="η of fig2b (default 1.0, as the paper's)")
    ap.add_argument("--size", default="900,560", help="width,height in pixels (default 900,560)")
    a = ap.parse_args()
    size = gnuplot_png.parse_size(a.size, fail)
    if not os.path.isdir(a.out_dir):
        fail("--out-dir %s is not a directory" % a.out_dir)
    m = load(a.map)
    kx = nearest(m["chi_e"], a.chi_e, "chi_e")
    ky = nearest(m["eta"], a.eta, "eta")
    pa, na = curves(m, "chi_e", kx, "DEM log_{10} q-bar at χ_e = %g, by η (paper Fig. 2a)" % m["chi_e"][kx],
                    os.path.join(a.out_dir, "fig2a.png"), size)
    pb, nb = curves(m, "eta", ky, "DEM log_{10} q-bar at η = %g, by χ_e (paper Fig. 2b)" % m["eta"][ky],
                    os.path.join(a.out_dir, "fig2b.png"), size)
    pc = heat(m, os.path.join(a.out_dir, "fig2c.png"), size)
    print("plot_fig2: %s (%d curves), %s (%d curves), %s" % (pa, na, pb, nb, pc))


if __name__ == "__main__":
    main()
