#!/usr/bin/env bash
# Runs every benchmark executable that was built (Google Benchmark; not part of
# ctest) and the peer comparisons that have scripts, printing their tables.
set -uo pipefail
BUILD=${1:-build}
for b in "$BUILD"/bin/*_benchmark; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b")"
  "$b" --benchmark_report_aggregates_only=true
done
for s in bench/*/run_*.sh; do
  [ -f "$s" ] || continue
  echo "== $s"
  bash "$s" "$BUILD"
done
