#!/usr/bin/env bash
# The charging rate of the fast electrostatics (near_far) against the
# reference (direct sum every step) on a bed small enough for the reference
# to run whole: sample_data/dem_charging_small.toml (80 grains, 6 D̄ box,
# χe = η = 1, 0.1 s kicked), several seeds each. Prints per-run rates of
# log10 q̄ with their standard errors, and per method the mean over seeds,
# the spread (standard deviation / √seeds) and the difference of the means
# in units of its combined uncertainty. Not a ctest: the reference costs
# ~10 min of CPU per seed.
#   studies/rate_agreement/rate_agreement.sh BIN OUT_DIR [SEEDS...]
# NEAR_FAR_OPTIONS="key=value ..." sets further [electrostatics] options of
# the near_far runs (TOML values, e.g. "near_rate=true").
set -euo pipefail
BIN=${1:?selfcharge binary}
OUT=${2:?output directory}
shift 2
SEEDS=("$@")
[ ${#SEEDS[@]} -gt 0 ] || SEEDS=(1 2 3)
HERE=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$OUT"
for seed in "${SEEDS[@]}"; do
  for method in near_far direct; do
    dir="$OUT/$method-$seed"
    [ -f "$dir/summary.json" ] && continue   # a rerun keeps finished runs
    cfg="$OUT/$method-$seed.toml"
    # The sample config plus the seed and the method (TOML tables may not repeat:
    # [run] and [electrostatics] are rewritten, the rest copied).
    /usr/bin/python3 - "$HERE/sample_data/dem_charging_small.toml" "$cfg" "$seed" "$method" \
      "${NEAR_FAR_OPTIONS:-}" <<'PY'
import sys, tomllib
src, dst, seed, method, extra = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
with open(src, "rb") as f:
    c = tomllib.load(f)
c.setdefault("run", {})["seed"] = seed
c.setdefault("electrostatics", {})["method"] = method
if method == "near_far":
    for kv in extra.split():
        k, v = kv.split("=", 1)
        c["electrostatics"][k] = tomllib.loads(f"v = {v}")["v"]
def val(v):
    if isinstance(v, bool): return "true" if v else "false"
    if isinstance(v, str): return '"' + v + '"'
    return repr(v)
with open(dst, "w") as f:
    for sec, kv in c.items():
        f.write(f"[{sec}]\n")
        for k, v in kv.items():
            f.write(f"{k} = {val(v)}\n")
PY
    /usr/bin/time -f "%e s wall, %U s user" -o "$OUT/$method-$seed.time" \
      "$BIN" -q dem --config "$cfg" --out "$dir" --force
  done
done
/usr/bin/python3 - "$OUT" "${SEEDS[@]}" <<'PY'
import json, math, sys
out, seeds = sys.argv[1], sys.argv[2:]
rates = {}
print(f"{'method':9} {'seed':>4} {'rate log10/s':>13} {'stderr':>9} {'window s':>14} {'wall':>22}")
for m in ("near_far", "direct"):
    for s in seeds:
        j = json.load(open(f"{out}/{m}-{s}/summary.json"))
        t = open(f"{out}/{m}-{s}.time").read().strip()
        rates.setdefault(m, []).append(j["rate_log10_per_s"])
        w = j["fit_window_s"]
        print(f"{m:9} {s:>4} {j['rate_log10_per_s']:13.4f} {j['rate_log10_stderr_per_s']:9.4f} "
              f"[{w[0]:.3f}, {w[1]:.3f}] {t:>22}")
def stats(v):
    mu = sum(v) / len(v)
    sd = math.sqrt(sum((x - mu) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
    return mu, sd / math.sqrt(len(v))
(mf, ef), (md, ed) = stats(rates["near_far"]), stats(rates["direct"])
z = (mf - md) / math.sqrt(ef ** 2 + ed ** 2)
print(f"near_far: mean {mf:.4f} ± {ef:.4f} /s; direct: mean {md:.4f} ± {ed:.4f} /s; "
      f"difference {mf - md:+.4f} /s = {z:+.2f} combined standard errors")
PY
