#!/usr/bin/env bash
# Runs (or resumes) the tolerance study's charging runs, two at a time, one
# thread each, at low priority.
#   bash studies/electrostatics_tolerance/run.sh BIN OUT_ROOT [NAME ...]
# A run with a summary.json is done; one with a checkpoint.h5 resumes (they
# checkpoint every 0.05 s of simulated time). Each run's stderr goes to
# OUT_ROOT/NAME.log. Default: every NAME.toml here.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bin="$1"; root="$2"; shift 2
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in "$here"/*.toml; do names+=("$(basename "$f" .toml)"); done
fi
mkdir -p "$root"
one() {
  local n="$1" out="$root/$1"
  if [ -f "$out/summary.json" ]; then echo "$n: done"; return; fi
  local args=(dem --config "$here/$n.toml" --out "$out" --threads 1)
  [ -f "$out/checkpoint.h5" ] && args+=(--resume)
  echo "$n: start $(date -u +%FT%TZ) ${args[*]}" >> "$root/$n.log"
  # GNU time (Debian package "time") adds the CPU time to the log when present.
  local timer=(); [ -x /usr/bin/time ] && timer=(/usr/bin/time -v)
  "${timer[@]}" nice -n 10 "$bin" "${args[@]}" >> "$root/$n.log" 2>&1
  echo "$n: exit $? $(date -u +%FT%TZ)" >> "$root/$n.log"
}
export -f one; export bin root here
printf '%s\n' "${names[@]}" | xargs -P 2 -I{} bash -c 'one "$@"' _ {}
