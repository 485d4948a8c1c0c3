#!/usr/bin/env bash
# analyze against FFmpeg's own decoding, side by side in one run: a 10 s
# 640x480 MJPG AVI from `selfcharge synth`, then, interleaved, REPEAT times:
#   ffmpeg -threads 1 -i V -f null -     (decode only, one thread: the reference)
#   ffmpeg -threads 0 -i V -f null -     (decode only, all cores)
#   selfcharge analyze V --out DIR       (the whole command: process start, chain, fit, files,
#                                         into a new directory, as a first run writes)
#   the same with --force over the previous round's output (the replaced files are freed
#                                         inside the renames: ~0.1 s on the ext4 measured)
#   the same with --video-reader opencv  (the reader before the libav one)
#   $BASELINE analyze V --out DIR        (when BASELINE names another selfcharge binary,
#                                         e.g. one built from an earlier commit)
#   selfcharge --version                 (process start alone: the shared libraries)
#   imaging_speed superpose V            (superpose alone, libav reader; and with the OpenCV reader)
# Prints the median wall and CPU (user + sys, children included) of each and
# the throughput ratio (ffmpeg wall / wall: >= 0.8 is the target), then where
# analyze's wall time goes: start-up (--version), decoding + the per-frame
# chain (analyze's own "N frames in T s" line: from its first frame request to
# the last window) and the rest after the last frame (level, fit, level
# sensitivity and every output file and figure, which run beside each other).
# Before each run (untimed): the previous run's output directory is removed
# where a new one is measured, and `sync` writes back what earlier runs left
# dirty, so no run pays for another's writeback.
# Usage: [BASELINE=path/to/selfcharge] bench/analyze/vs_ffmpeg.sh [BUILD_DIR=build] [REPEAT=5] [SECONDS=10]
set -euo pipefail
BUILD=${1:-build}
REPEAT=${2:-5}
SECONDS_=${3:-10}
BIN=$BUILD/bin/selfcharge
SPEED=$BUILD/bin/imaging_speed
for b in "$BIN" "$SPEED" ${BASELINE:+"$BASELINE"}; do [ -x "$b" ] || { echo "vs_ffmpeg: $b not built" >&2; exit 2; }; done
D=$(mktemp -d /tmp/selfcharge_vs_ffmpeg.XXXXXX)
trap 'rm -rf "$D"' EXIT
V=$D/v.avi
"$BIN" -q synth --out "$V" --format mjpg --width 640 --height 480 --duration-s "$SECONDS_" >/dev/null 2>&1

# analyze runs without -q: its stderr (a few lines, to a file) carries the
# "frames in T s" line of the breakdown.
declare -A CMDS=(
  [a_ffmpeg1]="ffmpeg -hide_banner -loglevel error -threads 1 -i $V -f null -"
  [b_ffmpeg0]="ffmpeg -hide_banner -loglevel error -threads 0 -i $V -f null -"
  [c_analyze]="$BIN analyze $V --out $D/out"
  [c_analyze_force]="$BIN analyze $V --out $D/out_force --force"
  [c_analyze_opencv]="$BIN analyze $V --out $D/out_cv --video-reader opencv"
  [d_superpose]="$SPEED superpose $V libav"
  [e_superpose_opencv]="$SPEED superpose $V opencv"
  [f_version]="$BIN --version"
)
if [ -n "${BASELINE:-}" ]; then
  CMDS[c_analyze_baseline]="$BASELINE analyze $V --out $D/out_base"
  CMDS[g_version_baseline]="$BASELINE --version"
fi
NAMES=$(printf '%s\n' "${!CMDS[@]}" | sort)
for r in $(seq "$REPEAT"); do
  for n in $NAMES; do
    case $n in c_analyze) rm -rf "$D/out" ;; c_analyze_opencv) rm -rf "$D/out_cv" ;; c_analyze_baseline) rm -rf "$D/out_base" ;; esac
    sync
    /usr/bin/time -f "$n %e %U %S" -a -o "$D/times" ${CMDS[$n]} >/dev/null 2>"$D/err"
    sed -n "s/^analyze: \([0-9]*\) frames in \([0-9.]*\) s.*/$n decode \2/p" "$D/err" >>"$D/times"
  done
done
echo "# $(date -u +%F) $(nproc) cores, load average at end: $(cut -d' ' -f1-3 /proc/loadavg); $REPEAT interleaved runs, medians"
echo "# video: ${SECONDS_} s 640x480 MJPG, $(stat -c %s "$V") bytes; analyze decoder: $(/usr/bin/python3 -c "import json;print(json.load(open('$D/out/summary.json'))['decoder'])")"
/usr/bin/python3 - "$D/times" <<'PY'
import sys, statistics as st
rows, decode = {}, {}
for line in open(sys.argv[1]):
    p = line.split()
    if len(p) == 4 and p[1][0].isdigit():
        rows.setdefault(p[0], []).append((float(p[1]), float(p[2]) + float(p[3])))
    elif len(p) == 3 and p[1] == "decode":
        decode.setdefault(p[0], []).append(float(p[2]))
label = {"a_ffmpeg1": "ffmpeg -threads 1 -f null (decode only)",
         "b_ffmpeg0": "ffmpeg -threads 0 -f null (decode only, all cores)",
         "c_analyze": "selfcharge analyze (whole command, new output directory)",
         "c_analyze_force": "selfcharge analyze --force (over the previous output)",
         "c_analyze_baseline": "baseline selfcharge analyze (BASELINE)",
         "c_analyze_opencv": "selfcharge analyze --video-reader opencv (the previous reader)",
         "d_superpose": "superpose alone (libav reader)",
         "e_superpose_opencv": "superpose alone (OpenCV reader)",
         "f_version": "selfcharge --version (start-up alone)",
         "g_version_baseline": "baseline selfcharge --version"}
med = lambda k, i: st.median(x[i] for x in rows[k])
w1, w0 = med("a_ffmpeg1", 0), med("b_ffmpeg0", 0)
print("| run | median wall s | median CPU s | throughput vs ffmpeg -threads 1 | vs ffmpeg -threads 0 | walls |")
print("|---|---:|---:|---:|---:|---|")
for k in sorted(rows):
    w, c = med(k, 0), med(k, 1)
    print(f"| {label[k]} | {w:.2f} | {c:.2f} | {w1 / w:.2f} | {w0 / w:.2f} | {' '.join(f'{x:.2f}' for x, _ in rows[k])} |")
print()
print("| where analyze's wall time goes (medians) | start-up | decode + chain | after the last frame | whole |")
print("|---|---:|---:|---:|---:|")
for k, v in (("c_analyze", "f_version"), ("c_analyze_force", "f_version"),
             ("c_analyze_baseline", "g_version_baseline"), ("c_analyze_opencv", "f_version")):
    if k in rows and k in decode:
        w, d, start = med(k, 0), st.median(decode[k]), med(v, 0)
        print(f"| {label[k]} | {start:.2f} | {d:.2f} | {w - start - d:.2f} | {w:.2f} |")
PY
