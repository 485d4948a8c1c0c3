#!/usr/bin/python3
"""Speed against error of the electrostatics (bench/dem/electrostatics_benchmark).

Reads the benchmark's JSON output (--benchmark_format=json), writes a data
file and a gnuplot script beside the PNG and runs gnuplot:

  build/bin/electrostatics_benchmark --benchmark_format=json > es.json
  bench/dem/plot_electrostatics.py es.json docs/figures/electrostatics_speed_error.png

x: time per step (CPU of the main thread; the direct sum once per step),
y: RMS relative force error against the direct sum, right after a refresh
and the largest over the sampled steps of the replay.
"""
import json
import os
import subprocess
import sys

LABELS = {
    "1/6/256/8/0/2/1/20/1": "grain multipoles only, near every 8",
    "1/6/256/32/1/2/20/20/1": "default (1 thread)",
    "2/6/256/32/1/2/20/20/1": "default (2 threads)",
    "1/6/256/32/1/2/20/20/0": "target dipole only",
    "1/6/256/32/1/2/30/20/0": "previous default (theta 0.3, dipole)",
    "1/6/256/32/1/2/30/20/1": "theta 0.3",
    "1/6/256/32/1/2/15/20/1": "theta 0.15",
    "1/6/256/32/0/2/20/20/1": "near held",
    "1/6/256/64/1/2/20/20/1": "near every 64",
    "1/6/256/16/1/2/20/20/1": "near every 16",
    "1/6/256/32/1/4/20/20/1": "refresh forced at 0.4 R",
    "1/8/256/32/1/2/20/20/1": "near zone 4 D",
    "1/6/256/32/1/2/20/12/1": "finest cells 1.25 D",
}


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_electrostatics.py BENCH.json OUT.png")
    src, png = sys.argv[1], sys.argv[2]
    with open(src) as f:
        runs = json.load(f)["benchmarks"]
    outdir = os.path.dirname(os.path.abspath(png))
    stem = os.path.splitext(os.path.abspath(png))[0]
    base = os.path.basename(stem)
    rows = []
    for r in runs:
        name = r["name"].replace("/iterations:1", "")
        if name.startswith("BM_Direct"):
            t = r.get("cpu_time", r["real_time"]) / 1e3  # ms -> s
            rows.append((f"direct sum ({name.split('/')[1]} thread)", t, None, None))
        elif name.startswith("BM_NearFar/"):
            key = name[len("BM_NearFar/"):]
            rows.append((LABELS.get(key, key), r["s_per_step"], r["err_after_refresh"], r["err_sampled_max"]))
    with open(stem + ".dat", "w") as f:
        f.write("# label\ts_per_step\terr_after_refresh\terr_sampled_max\n")
        for label, t, a, b in rows:
            if a is None:
                continue
            f.write(f'"{label}"\t{t:.6g}\t{a:.6g}\t{b:.6g}\n')
    direct = [t for label, t, a, _ in rows if a is None and "1 thread" in label]
    series = [(label, t, a, b) for label, t, a, b in rows if a is not None]
    gp = stem + ".gp"
    with open(gp, "w") as f:
        title = "Electrostatics, 1000-grain agitated bed: time per step against RMS force error"
        if direct:
            title += f" (direct sum: {direct[0]:.3g} s per evaluation)"
        f.write(f"""set terminal pngcairo size 1200,650 font ',10'
set output '{base}.png'
set title '{title}'
set xlabel 'time per step (s, CPU of the main thread)'
set ylabel 'RMS relative force error against the direct sum'
set logscale xy
set grid
set key outside right title 'circle: right after a refresh; triangle: largest sampled' left
set xrange [1e-3:1e-2]
set yrange [1e-4:3e-2]
set arrow from graph 0, first 1e-2 to graph 1, first 1e-2 nohead dt 2 lc rgb 'red'
set label 'default tolerance 1e-2' at graph 0.02, first 1.2e-2 tc rgb 'red'
set arrow from graph 0, first 1e-3 to graph 1, first 1e-3 nohead dt 3 lc rgb 'gray40'
set label '1e-3 right after a refresh' at graph 0.02, first 1.2e-3 tc rgb 'gray40'
""")
        colours = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666",
                   "#1f78b4", "#b2df8a", "#fb9a99", "#000000", "#cab2d6", "#ff7f00"]
        parts = []
        for i, (label, _, _, _) in enumerate(series):
            col = colours[i % len(colours)]
            parts.append(f"'{base}.dat' every ::{i}::{i} using 2:3 with points pt 7 ps 1.4 lc rgb '{col}' "
                         f"title '{label}'")
            parts.append(f"'' every ::{i}::{i} using 2:4 with points pt 9 ps 1.4 lc rgb '{col}' notitle")
        f.write("plot " + ", \\\n     ".join(parts) + "\n")
    subprocess.run(["gnuplot", os.path.basename(gp)], check=True, cwd=outdir)


if __name__ == "__main__":
    main()
