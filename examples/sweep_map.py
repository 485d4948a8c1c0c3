"""A small (chi_e, eta) sweep of the DEM and its rate map (docs/python.md).

    python3 examples/sweep_map.py sample_data/sweep_dem.toml --out sweep_out --plot rate_map.png

Runs selfcharge.sweep("dem", ...) with a progress callback (tqdm when it is
installed), then plots rate_log10_per_s over (chi_e, eta) from the sweep's
rate_map.h5 as an xarray.Dataset. Rerunning skips the finished points;
Ctrl-C stops it, keeping them."""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import selfcharge

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("config")
ap.add_argument("--out", default="sweep_out")
ap.add_argument("--plot", default="rate_map.png")
args = ap.parse_args()

try:
    from tqdm import tqdm

    bars = {}

    def progress(done, total, label, unit):
        bar = bars.setdefault(label, tqdm(desc=label, unit=unit, total=total or None, leave=False))
        bar.total = total or None
        bar.n = done
        bar.refresh()
except ImportError:
    def progress(done, total, label, unit):
        if label == "sweep":
            print(f"sweep: {done}/{total} {unit}", flush=True)

r = selfcharge.sweep("dem", args.config, out=args.out, quiet=True, progress=progress)
print(f"{r.points_done}/{r.points} points done ({r.computed} computed now, {r.skipped} already done)")
m = r.to_xarray()
rate = m.rate_log10_per_s  # [eta, chi_e]
print(rate.to_pandas() if hasattr(rate, "to_pandas") else rate.values)
fig, ax = plt.subplots(figsize=(5, 4))
rate.plot.pcolormesh(ax=ax, x="chi_e", y="eta", cmap="RdBu_r", center=0,
                     cbar_kwargs={"label": "log10 q growth [decades/s]"})
ax.set_title("DEM rate map")
fig.tight_layout()
fig.savefig(args.plot, dpi=100)
print(f"wrote {args.plot}")
