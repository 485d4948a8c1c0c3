#!/usr/bin/env bash
# The whole chain on sample_data/ with small defaults (CONTRACT.md `make demo`):
#   1. analyze the sample drop-tower video -> superpositions, profiles, h(t), fit of a
#   2. the Turing model (exact solver, paper's Fig. 5b parameters) and its rate map
#   3. a small DEM bed (settle, then kick)
#   4. out/demo/report.md: what each step measured, with the conventions used.
set -euo pipefail
BIN=${1:-build/bin/selfcharge}
OUT=${2:-out/demo}
mkdir -p "$OUT"
echo "== 1/3 analyze sample_data/drop_tower_synth.mp4 -> $OUT/analyze" >&2
"$BIN" analyze sample_data/drop_tower_synth.mp4 --out "$OUT/analyze" --px-per-mm 30 --force
echo "== 2/3 turing -> $OUT/turing" >&2
"$BIN" turing --out "$OUT/turing" --map --force
echo "== 3/3 dem (200 grains, short) -> $OUT/dem" >&2
"$BIN" dem --config sample_data/dem_small_bed.toml --out "$OUT/dem" --force
/usr/bin/python3 scripts/demo_report.py "$OUT" > "$OUT/.report.md.tmp"
mv "$OUT/.report.md.tmp" "$OUT/report.md"
echo "demo: report at $OUT/report.md" >&2
