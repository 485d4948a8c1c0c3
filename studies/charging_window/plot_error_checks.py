#!/usr/bin/python3
"""The electrostatics' measured force error over a charging run.

Reads a run's dem.h5 (group /electrostatics_checks: one row per measurement
against the direct sum), writes a data file and a gnuplot script beside the
PNG and runs gnuplot:

  studies/charging_window/plot_error_checks.py out/dem_charging/dem.h5 docs/figures/growth_force_error.png [TOLERANCE]

Top: RMS relative force error just before a far refresh (the larger of the
near zone evaluated now over the stale far cache and the held near forces)
and right after it, with the tolerance. Middle: the far and near intervals
the term chose. Bottom: the bed's total domain charge, whose change
schedules measurements during the growth.
"""
import os
import subprocess
import sys

import h5py


def main() -> int:
    if len(sys.argv) not in (3, 4):
        print("usage: plot_error_checks.py DEM_H5 OUT.png [TOLERANCE]", file=sys.stderr)
        return 2
    src, png = sys.argv[1], sys.argv[2]
    tol = float(sys.argv[3]) if len(sys.argv) == 4 else 1e-2
    try:
        with h5py.File(src, "r") as f:
            g = f["/electrostatics_checks"]
            cols = ["time_s", "error_before_refresh", "error_after_refresh", "error_before_refresh_fresh_near",
                    "error_before_refresh_held", "far_interval_steps", "near_interval_steps", "sum_abs_charge_C"]
            data = [g[c][()] for c in cols]
    except (OSError, KeyError) as e:
        print(f"plot_error_checks: {src}: no error measurements ({e})", file=sys.stderr)
        return 2
    base = os.path.splitext(png)[0]
    dat, gp = base + ".dat", base + ".gp"
    with open(dat, "w") as o:
        o.write("# " + " ".join(cols) + "\n")
        for row in zip(*data):
            o.write(" ".join(f"{v:.9g}" for v in row) + "\n")
    d = os.path.basename(dat)
    with open(gp, "w") as o:
        o.write(f"""set terminal pngcairo size 900,900 font ",10"
set output '{os.path.basename(png)}'
set multiplot layout 3,1
set logscale y
set format y "10^{{%L}}"
set grid
set key left top
set ylabel "RMS relative force error"
plot '{d}' u 1:2 w lp pt 7 ps 0.6 t "just before a refresh", \\
     '{d}' u 1:4 w p pt 6 ps 0.6 t "  near zone fresh, far cache stale", \\
     '{d}' u 1:5 w p pt 4 ps 0.6 t "  held near forces", \\
     '{d}' u 1:3 w lp pt 5 ps 0.5 t "right after", \\
     {tol} w l dt 2 lc rgb "black" t "tolerance"
set ylabel "interval (steps)"
set format y "%g"
plot '{d}' u 1:6 w steps lw 2 t "far refresh", '{d}' u 1:7 w steps lw 2 t "near evaluation"
set ylabel "sum |q| (C)"
set xlabel "t (s)"
set format y "10^{{%L}}"
plot '{d}' u 1:8 w lp pt 7 ps 0.5 t "sum of |domain charge|"
unset multiplot
""")
    r = subprocess.run(["gnuplot", os.path.basename(gp)], cwd=os.path.dirname(os.path.abspath(png)) or ".")
    return r.returncode


if __name__ == "__main__":
    sys.exit(main())
