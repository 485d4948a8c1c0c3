#!/usr/bin/python3
"""How the near_far caches age on the saturated charging bed.

Reads one or more studies/far_staleness JSON outputs (their variants are
merged; a later file's variant of the same name replaces an earlier one),
writes a data file per variant and a gnuplot script beside the PNG and runs
gnuplot:

  studies/far_staleness/plot_far_staleness.py OUT.png STALENESS.json [MORE.json ...]

RMS relative force error against the direct sum over the age of the cache
(steps since the far refresh, and for the held variants since the near
evaluation too), log scale (the age linear when a variant re-evaluates its
near zone every N steps), one line per variant, with the default
tolerance and the 1e-3 a fresh evaluation must meet.
"""
import json
import os
import subprocess
import sys

LABEL = {
    "as_run": "far cache held (charges change)",
    "frozen_q": "far cache held, charges frozen",
    "frozen_q_chi0": "far cache held, charges frozen, chi_e = 0",
    "rate": "far cache with its rate (far_rate)",
    "held": "far cache with its rate, near zone held too",
    "frozen_q_rate": "far cache with its rate, charges frozen",
    "frozen_q_chi0_rate": "far cache with its rate, charges frozen, chi_e = 0",
}


def label_of(name: str) -> str:
    if name in LABEL:
        return LABEL[name]
    if name.startswith("held_inner_"):
        return "far cache with its rate, near zone held, inner zone " + name[len("held_inner_"):] + " D"
    if name.startswith("every_"):
        n = name[len("every_"):].split("_")[0]
        how = "with its rate (near_rate)" if name.endswith("_rate") else "held"
        return f"near zone every {n} steps, {how} in between"
    return name


def main() -> int:
    if len(sys.argv) < 3:
        print("usage: plot_far_staleness.py OUT.png STALENESS.json [MORE.json ...]", file=sys.stderr)
        return 2
    png = sys.argv[1]
    variants = {}
    for src in sys.argv[2:]:
        try:
            with open(src) as f:
                variants.update(json.load(f)["variants"])
        except (OSError, KeyError, ValueError) as e:
            print(f"plot_far_staleness: {src}: not a far_staleness output ({e})", file=sys.stderr)
            return 2
    base = os.path.splitext(png)[0]
    plots = []
    for name, v in variants.items():
        dat = f"{base}.{name}.dat"
        with open(dat, "w") as o:
            o.write("# age_steps rms_rel_force_error\n")
            for a, e in zip(v["age_steps"], v["rms_rel_force_error"]):
                if a > 0:
                    o.write(f"{a} {e:.9g}\n")
        label = label_of(name)
        plots.append(f"'{os.path.basename(dat)}' u 1:2 w lp pt 7 ps 0.6 t \"{label}\"")
    # Near zones re-evaluated every N steps make a sawtooth: a linear age
    # axis shows its teeth; otherwise the ages span decades.
    periodic = any(n.startswith("every_") for n in variants)
    axes = ("set logscale y\nset xrange [0:{:g}]".format(max(max(v["age_steps"]) for v in variants.values()) + 4)
            if periodic else "set logscale xy\nset xrange [6:320]")
    key = "left top" if periodic else "right bottom"
    gp = base + ".gp"
    with open(gp, "w") as o:
        o.write(f"""set terminal pngcairo size 900,600 font ",10"
set output '{os.path.basename(png)}'
{axes}
set format y "10^{{%L}}"
set grid
set key {key} noenhanced
set xlabel "age (steps of 2.0 us since the refresh)"
set ylabel "RMS relative force error against the direct sum"
plot {", ".join(plots)}, \\
     1e-2 w l dt 2 lc rgb "black" t "tolerance", 1e-3 w l dt 3 lc rgb "gray40" t "bound right after a refresh"
""")
    r = subprocess.run(["gnuplot", os.path.basename(gp)], cwd=os.path.dirname(os.path.abspath(png)) or ".")
    return r.returncode


if __name__ == "__main__":
    sys.exit(main())
