#!/usr/bin/env bash
# A charged step against a mechanics step on the paper's charging bed: the
# first 0.15 s kicked of sample_data/dem_charging.toml (growth and
# saturation of q̄), the same config with the charge model off
# (chi_e = eta = 0), and the settling alone (both runs settle the same bed
# without charges), one after the other with the same build and threads:
#   bench/dem/charged_vs_mechanics.sh [BIN] [THREADS] [CONFIG]
# Prints ms per kicked step for both and their ratio. CONFIG (default
# sample_data/dem_charging.toml) is another reading of the same bed, e.g.
# with [charging] separation_gap_rel = 0.05.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${1:-$root/build/bin/selfcharge}
threads=${2:-2}
work=$(mktemp -d /tmp/selfcharge_charged_step.XXXXXX)
trap 'rm -rf "$work"' EXIT
cfg=${3:-$root/sample_data/dem_charging.toml}
sed 's/^t_end_s = .*/t_end_s = 0.15/' "$cfg" > "$work/charged.toml"
sed -e 's/^t_end_s = .*/t_end_s = 0.15/' -e 's/^chi_e = .*/chi_e = 0.0/' -e 's/^eta = .*/eta = 0.0/' "$cfg" > "$work/off.toml"
sed -e 's/^t_end_s = .*/t_end_s = 1e-5/' -e 's/^chi_e = .*/chi_e = 0.0/' -e 's/^eta = .*/eta = 0.0/' "$cfg" > "$work/settle.toml"
for n in settle off charged; do
  "$bin" -q dem --config "$work/$n.toml" --out "$work/$n" --threads "$threads"
done
/usr/bin/python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
s = {n: json.load(open("%s/%s/summary.json" % (w, n))) for n in ("settle", "off", "charged")}
out = {}
for n in ("off", "charged"):
    kicked = s[n]["steps"] - s[n]["settle"]["end_step"]
    out[n] = 1e3 * (s[n]["wall_s"] - s["settle"]["wall_s"]) / kicked
    print("%-8s %d kicked steps, %.3f ms per step (wall %.1f s, settling %.1f s)" % (
        n, kicked, out[n], s[n]["wall_s"], s["settle"]["wall_s"]))
print("charged / mechanics: %.1f x" % (out["charged"] / out["off"]))
PY
