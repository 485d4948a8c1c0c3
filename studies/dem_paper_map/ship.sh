#!/usr/bin/env bash
# Ships the paper-size DEM map: merges the points kept in this directory
# (sweep.json + points/pXXXXX/summary.json, as run.sh keeps them; nothing is
# run) in a temporary directory, copies the map to
# sample_data/maps/dem_paper_map.h5 (refused above 2 MB) and draws the
# paper's Fig. 2a-c from the shipped file into docs/figures/.
#   bash studies/dem_paper_map/ship.sh BIN
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
bin="$1"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cp "$here/sweep.json" "$out/"
cp -r "$here/points" "$out/"
"$bin" -q sweep dem --config "$here/sweep.toml" --out "$out" --merge-only
size=$(stat -c %s "$out/rate_map.h5")
[ "$size" -le 2097152 ] || { echo "ship.sh: rate_map.h5 is $size bytes (> 2 MB)" >&2; exit 1; }
mkdir -p "$repo/sample_data/maps"
cp "$out/rate_map.h5" "$repo/sample_data/maps/dem_paper_map.h5.tmp"
mv "$repo/sample_data/maps/dem_paper_map.h5.tmp" "$repo/sample_data/maps/dem_paper_map.h5"
/usr/bin/python3 "$repo/scripts/plot_fig2.py" "$repo/sample_data/maps/dem_paper_map.h5" --out-dir "$repo/docs/figures"
echo "shipped: sample_data/maps/dem_paper_map.h5 ($size bytes)"
