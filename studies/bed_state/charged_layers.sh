#!/usr/bin/env bash
# The charged layers of the bed-state table (docs/dem.md): the paper's
# charging bed (sample_data/dem_charging.toml: 1000 grains, χe = η = 1,
# damped settling) kicked for a short charging window with each kick reading
# in each box reading, then a table of summary.json's bed_state per run.
# A run stopped by the overlap guard is reported as such (exit 1 of the run).
#   studies/bed_state/charged_layers.sh BIN OUT_DIR [WINDOW_S=0.25]
# Finished runs are kept (a rerun only runs what is missing; a stopped run
# resumes from its checkpoint). ~5–7 min of CPU per run on a free core.
set -uo pipefail
BIN=${1:?selfcharge binary}
OUT=${2:?output directory}
WINDOW=${3:-0.25}
mkdir -p "$OUT"
RUNS="additive-diameters quadrature-diameters set_on_touch-diameters max_on_release-diameters
additive-radii_literal quadrature-radii_literal set_on_touch-radii_literal max_on_release-radii_literal"
for c in $RUNS; do
  km=${c%-*}; box=${c#*-}
  cfg="$OUT/$c.toml"
  cat > "$cfg" <<TOML
[box]
reading = "$box"
[run]
kick_mode = "$km"
settle = true
kick = true
t_end_s = $WINDOW
settle_max_s = 5.0
[bed]
grains = 1000
[charging]
chi_e = 1.0
eta = 1.0
[output]
sample_interval_s = 1e-3
snapshot_interval_s = 0.01
checkpoint_interval_s = 0.05
TOML
  [ -f "$OUT/$c/summary.json" ] && continue
  [ -f "$OUT/$c.stopped" ] && continue
  if [ -f "$OUT/$c/checkpoint.h5" ]; then mode=--resume; else mode=--force; fi
  if ! /usr/bin/time -f "%e s wall %U s user" -o "$OUT/$c.time" \
       "$BIN" -q dem --config "$cfg" --out "$OUT/$c" $mode 2> "$OUT/$c.log"; then
    cp "$OUT/$c.log" "$OUT/$c.stopped"
  fi
done
/usr/bin/python3 - "$OUT" $RUNS <<'PY'
import json, os, sys
import h5py
out, runs = sys.argv[1], sys.argv[2:]
print("| reading | box | window (s) | most-charged layer (D) | fastest-charging layer (D) | q-bar start -> end (C) | rate log10 q-bar (1/s) | p99 / dense top (D) | first touches | force error (tolerance) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for c in runs:
    km, box = c.split("-", 1)
    s = os.path.join(out, c, "summary.json")
    if not os.path.exists(s):
        why = open(os.path.join(out, c + ".stopped")).read().strip() if os.path.exists(os.path.join(out, c + ".stopped")) else "not run"
        print(f"| {km} | {box} | stopped: {why[:160]} |||||||")
        continue
    j = json.load(open(s)); b = j["bed_state"]; D = b["slice_D"]
    with h5py.File(os.path.join(out, c, "dem.h5"), "r") as h:
        ph = h["timeseries/phase"][()]; qb = h["timeseries/q_bar_C"][()][ph == 1]
    q = {"initial": qb[0], "final": qb[-1]} if len(qb) else {}
    e = j["electrostatics"]
    w = j["fit_window_s"]
    print(f"| {km} | {box} | {j['agitation_s']:.3g} | {b['most_charged_layer_D']} | {b['fastest_charging_layer_D']} | "
          f"{q.get('initial', float('nan')):.3g} -> {q.get('final', float('nan')):.3g} | {j['rate_log10_per_s']:.3g} ± {j['rate_log10_stderr_per_s']:.2g} "
          f"({w[0]:.3f}-{w[1]:.3f} s) | {b['p99_height_m']/D:.2f} / {b['dense_top_m']/D:.2f} | {j['first_touches']} | "
          f"{e['measured_rel_force_error']:.2g} ({e['tolerance']:.0e}) |")
PY
