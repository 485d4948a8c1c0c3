#!/usr/bin/env bash
# The whole chain on sample_data/ with small defaults (docs/contract.md `make demo`):
#   1. analyze the sample drop-tower video -> h(t), the fit of a        (out/demo/analyze)
#   2. a small Turing rate map over (A, A - B), 6 x 6 exact runs        (out/demo/sweep_turing)
#   3. a small DEM sweep over (chi_e, eta) on 2 MPI ranks               (out/demo/sweep_dem)
#   4. the charging bed, short: 80 grains, chi_e = eta = 1, 0.1 s kicked (out/demo/dem_charging:
#      q_bar, charge_by_height, r_cg, spectra, snapshot PNGs; dem.h5, dem.xdmf)
#   5. compare: the measured a against the maps (and the shipped paper-size DEM map), conventions stated, the Turing
#      time scale calibrated on the DEM map (out/demo/report.html, report.md,
#      summary.json, calibration.json)
# A rerun reuses finished sweep points (the sweeps skip them). docs/compare.md
# and docs/sweep.md say how to scale each step to paper size and onto a cluster.
set -euo pipefail
BIN=${1:-build/bin/selfcharge}
OUT=${2:-out/demo}
mkdir -p "$OUT"
T0=$(date +%s.%N)
stamp() { python3 -c "import time,sys; print(f'{time.time()-float(sys.argv[1]):.1f}')" "$T0"; }
TIMES="$OUT/.demo_times.tmp"
: > "$TIMES"

echo "== 1/5 analyze sample_data/drop_tower_synth.mp4 -> $OUT/analyze" >&2
"$BIN" analyze sample_data/drop_tower_synth.mp4 --out "$OUT/analyze" --px-per-mm 30 --force
echo "analyze $(stamp)" >> "$TIMES"

echo "== 2/5 sweep turing (6 x 6 points) -> $OUT/sweep_turing" >&2
"$BIN" sweep turing --config sample_data/sweep_turing.toml --out "$OUT/sweep_turing" --force
echo "sweep_turing $(stamp)" >> "$TIMES"

echo "== 3/5 sweep dem (2 x 2 points of a 12-grain bed) on 2 ranks -> $OUT/sweep_dem" >&2
if command -v mpirun >/dev/null 2>&1; then
  # OpenMPI in a container: shared memory between the ranks, no network;
  # running as root needs the two ALLOW variables.
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader \
  OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_rmaps_base_oversubscribe=1 \
    mpirun -n 2 "$BIN" sweep dem --config sample_data/sweep_dem.toml --out "$OUT/sweep_dem" --force
else
  echo "demo: mpirun not found; the DEM sweep runs on one process" >&2
  "$BIN" sweep dem --config sample_data/sweep_dem.toml --out "$OUT/sweep_dem" --force
fi
echo "sweep_dem $(stamp)" >> "$TIMES"

echo "== 4/5 dem charging bed (sample_data/dem_charging_small.toml) -> $OUT/dem_charging" >&2
"$BIN" dem --config sample_data/dem_charging_small.toml --out "$OUT/dem_charging" --force
echo "dem_charging $(stamp)" >> "$TIMES"

echo "== 5/5 compare -> $OUT/report.html" >&2
# The paper-size DEM map shipped with selfcharge, beside the demo's small live one.
SHIPPED=(); [ -f sample_data/maps/dem_paper_map.h5 ] && SHIPPED=(--sim sample_data/maps/dem_paper_map.h5)
[ ${#SHIPPED[@]} -eq 0 ] && echo "demo: sample_data/maps/dem_paper_map.h5 is not there; the report has the small maps only" >&2
"$BIN" compare --measured "sample video=$OUT/analyze" \
  --sim "$OUT/sweep_turing/rate_map.h5" --sim "$OUT/sweep_dem/rate_map.h5" "${SHIPPED[@]}" \
  --calibrate-on "$OUT/sweep_dem/rate_map.h5" --out "$OUT" --force
echo "compare $(stamp)" >> "$TIMES"

/usr/bin/python3 scripts/demo_report.py "$OUT" "$TIMES" > "$OUT/.demo.md.tmp"
mv "$OUT/.demo.md.tmp" "$OUT/demo.md"
rm -f "$TIMES"
echo "demo: report at $OUT/report.html (and report.md); the steps and their times in $OUT/demo.md" >&2
