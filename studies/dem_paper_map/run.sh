#!/usr/bin/env bash
# Runs (or continues) the paper-size DEM map of sweep.toml, one point at a
# time per shard, and keeps each finished point in this directory
# (points/pXXXXX/summary.json: a few kB, committed), so the map can be made
# over several sessions and machines: a rerun, here or on a fresh clone,
# takes the kept points (--points-from) and runs only the rest.
#
#   bash studies/dem_paper_map/run.sh BIN OUT [SHARDS] [--commit]
#
# BIN: the selfcharge binary; OUT: the sweep directory (checkpoints every
# 0.05 s of simulated time: a killed point resumes there); SHARDS (default
# 2): processes side by side, one thread each, at low priority. --commit
# commits each kept point to the repository as it finishes (git commit
# --only of that point's directory, retried while the index is locked).
# When every point is finished the map is merged into OUT/rate_map.h5;
# ship.sh then copies it to sample_data/maps/ and draws Fig. 2a-c.
# Logs: OUT/shard_I.log.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
bin="$1"; out="$2"; shards="${3:-2}"
commit=0
for a in "$@"; do [ "$a" = "--commit" ] && commit=1; done
[ "$shards" = "--commit" ] && shards=2
mkdir -p "$out"

keep_point() {  # copy a finished point's summary into the repository (and commit it)
  local p="$1"
  local src="$out/points/$p/summary.json" dst="$here/points/$p"
  [ -f "$src" ] || return 0
  if ! { [ -f "$dst/summary.json" ] && cmp -s "$src" "$dst/summary.json"; }; then
    mkdir -p "$dst"
    cp "$src" "$dst/summary.json.tmp" && mv "$dst/summary.json.tmp" "$dst/summary.json"
  fi
  # Committed unless git already has it as it is.
  if [ "$commit" = 1 ] && [ -n "$(git -C "$repo" status --porcelain -- "studies/dem_paper_map/points/$p" \
        studies/dem_paper_map/sweep.json 2>/dev/null)" ]; then
    for try in 1 2 3 4 5 6 7 8 9 10; do
      git -C "$repo" add "studies/dem_paper_map/points/$p" "studies/dem_paper_map/sweep.json" 2>/dev/null &&
        git -C "$repo" commit -q --only -m "paper-size DEM map: point $p finished" \
          -- "studies/dem_paper_map/points/$p" "studies/dem_paper_map/sweep.json" 2>/dev/null && break
      sleep $((try * 3))
    done
  fi
}

shard_loop() {  # one shard: one point per invocation until none is left
  local i="$1" log="$out/shard_$1.log"
  while :; do
    echo "shard $i: start $(date -u +%FT%TZ)" >> "$log"
    from=(); [ -f "$here/sweep.json" ] && from=(--points-from "$here")
    nice -n 10 "$bin" sweep dem --config "$here/sweep.toml" --out "$out" --shard "$i/$shards" \
      --threads 1 --max-points 1 "${from[@]}" >> "$log" 2>&1
    rc=$?
    echo "shard $i: exit $rc $(date -u +%FT%TZ)" >> "$log"
    [ -f "$out/sweep.json" ] && [ ! -f "$here/sweep.json" ] && cp "$out/sweep.json" "$here/sweep.json"
    for d in "$out"/points/p*/; do keep_point "$(basename "$d")"; done
    [ $rc -ne 0 ] && { echo "shard $i: stopped (exit $rc)" >> "$log"; return $rc; }
    # Done when this shard has no point left to run.
    left=$(/usr/bin/python3 - "$out" "$i" "$shards" <<'EOF'
import json, os, sys
out, i, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
pts = json.load(open(os.path.join(out, "sweep.json")))["points"]
print(sum(1 for p in range(pts) if p % n == i and not os.path.exists(os.path.join(out, "points", "p%05d" % p, "summary.json"))))
EOF
)
    [ "$left" = 0 ] && { echo "shard $i: done" >> "$log"; return 0; }
  done
}

pids=()
for ((i = 0; i < shards; i++)); do
  shard_loop "$i" &
  pids+=($!)
  # The first shard settles the shared bed; the others wait for it (else each would settle the same bed).
  while [ "$i" = 0 ] && [ ! -f "$out/settled/bed.h5" ] && kill -0 "${pids[0]}" 2>/dev/null; do sleep 5; done
done
status=0
for p in "${pids[@]}"; do wait "$p" || status=1; done
"$bin" -q sweep dem --config "$here/sweep.toml" --out "$out" --merge-only && echo "merged: $out/rate_map.h5"
exit $status
