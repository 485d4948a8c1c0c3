#!/usr/bin/env bash
# Runs (or resumes) the time-scale study's charging runs one after the other,
# one thread each, at low priority, so that they can share the machine.
#   bash studies/time_scale/run.sh BIN OUT_ROOT [NAME ...]
# A run with a summary.json is done; one with a checkpoint.h5 resumes; the
# runs checkpoint every 0.05 s of simulated time. Each run's stderr goes to
# OUT_ROOT/NAME.log.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bin="$1"; root="$2"; shift 2
names=("$@")
[ ${#names[@]} -eq 0 ] && names=(chi06_gap005 chi06_gap025 chi10_gap035)
mkdir -p "$root"
for n in "${names[@]}"; do
  out="$root/$n"
  if [ -f "$out/summary.json" ]; then echo "$n: done"; continue; fi
  args=(dem --config "$here/$n.toml" --out "$out" --threads 1)
  [ -f "$out/checkpoint.h5" ] && args+=(--resume)
  echo "$n: start $(date -u +%FT%TZ) ${args[*]}" >> "$root/$n.log"
  # GNU time (Debian package "time") adds CPU time and memory to the log when present.
  timer=(); [ -x /usr/bin/time ] && timer=(/usr/bin/time -v)
  "${timer[@]}" nice -n 10 "$bin" "${args[@]}" >> "$root/$n.log" 2>&1
  echo "$n: exit $? $(date -u +%FT%TZ)" >> "$root/$n.log"
done
