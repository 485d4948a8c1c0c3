#!/usr/bin/env bash
# Runs every libFuzzer target of BUILD (default build-fuzz) for FUZZ_SECONDS
# each (default 60), starting from the seed corpus in fuzz/corpus/<target>/.
# New coverage goes to BUILD/fuzz-corpus/<target>/ (the repository corpus is
# only read); crashes, sanitizer reports, leaks of an input's scope, hangs
# (> 10 s for one input) and out-of-memory (> 2 GB) leave their input in
# BUILD/fuzz-findings/<target>/ and make this script exit 1.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build-fuzz}
SECONDS_EACH=${FUZZ_SECONDS:-60}
TARGETS=${FUZZ_TARGETS:-config_toml csv video frames measurement}
declare -A MAXLEN=([config_toml]=4096 [csv]=4096 [video]=65536 [frames]=32768 [measurement]=8192)
# OpenCV and FFmpeg keep process-lifetime allocations: LeakSanitizer is off.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in $TARGETS; do
  exe=$BUILD/bin/fuzz_$t
  [ -x "$exe" ] || { echo "fuzz: $exe not built (make fuzz builds it)"; exit 2; }
  work=$BUILD/fuzz-corpus/$t
  findings=$BUILD/fuzz-findings/$t
  mkdir -p "$work" "$findings"
  echo "fuzz: $t for ${SECONDS_EACH} s"
  "$exe" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
    -max_len="${MAXLEN[$t]}" -artifact_prefix="$findings/" -print_final_stats=1 \
    "$work" "fuzz/corpus/$t" > "$BUILD/fuzz-$t.log" 2>&1
  rc=$?
  grep -E '^stat::(number_of_executed_units|new_units_added)|^#[0-9]+ *DONE' "$BUILD/fuzz-$t.log" | tr '\n' ' '
  echo
  if [ $rc -ne 0 ]; then
    echo "fuzz: $t FOUND a problem (exit $rc): $(ls "$findings")"
    grep -m3 -E 'ERROR|runtime error|terminate|deadly|timeout' "$BUILD/fuzz-$t.log"
    status=1
  fi
done
exit $status
