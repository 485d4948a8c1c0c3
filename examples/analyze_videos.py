"""Analyze every drop-tower video in a folder and plot the decay rate a
against the gray level that defines the bed height (docs/python.md).

    python3 examples/analyze_videos.py FOLDER --px-per-mm 30 --plot a_vs_level.png

Each video is one selfcharge.analyze call (nothing written to disk): the
automatic level's a with its 95% interval, and a(level) over the levels the
automatic rule considered (summary["level_sensitivity"])."""
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import selfcharge

VIDEO = {".avi", ".mp4", ".mkv", ".mov"}

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("folder", type=pathlib.Path)
ap.add_argument("--px-per-mm", type=float, default=0.0)
ap.add_argument("--plot", default="a_vs_level.png")
args = ap.parse_args()

videos = sorted(p for p in args.folder.iterdir() if p.suffix.lower() in VIDEO)
if not videos:
    raise SystemExit(f"no videos in {args.folder}")
fig, ax = plt.subplots(figsize=(6, 4))
print(f"{'video':<24} {'a [1/s]':>10} {'95% CI':>22} {'level':>8}")
for v in videos:
    try:
        r = selfcharge.analyze(v, px_per_mm=args.px_per_mm, quiet=True)
    except ValueError as e:  # SelfchargeInputError: this video cannot be analysed; go on
        print(f"{v.name:<24} skipped: {e}")
        continue
    lo, hi = r.a_ci95
    print(f"{v.name:<24} {r.a:10.4f} [{lo:9.4f}, {hi:9.4f}] {r.level:8.2f}")
    sens = r.summary.get("level_sensitivity") or {}
    line, = ax.plot(sens.get("levels", []), sens.get("a_per_s", []), "-", alpha=0.6)
    ax.errorbar([r.level], [r.a], yerr=[[r.a - lo], [hi - r.a]], fmt="o", color=line.get_color(), label=v.name)
ax.set_xlabel("gray level of the height")
ax.set_ylabel("a [1/s]")
ax.legend(fontsize="small")
fig.tight_layout()
fig.savefig(args.plot, dpi=100)
print(f"wrote {args.plot}")
