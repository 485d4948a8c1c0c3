#!/usr/bin/env bash
# selfcharge DEM vs LAMMPS (gran/hooke/history), particle-steps/s on the same
# 1000-grain agitated bed: same N, box, grains, dt, stiffness, skin, 1 core each.
#   bench/dem/run_lammps_compare.sh [BUILD_DIR] [STEPS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${1:-$root/build}
steps=${2:-20000}
work=$(mktemp -d /tmp/selfcharge_dem_bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

if ! command -v lmp >/dev/null 2>&1; then
  echo "installing LAMMPS (Debian package lammps)..." >&2
  if [ "$(id -u)" = 0 ]; then apt-get install -y lammps >&2; else sudo apt-get install -y lammps >&2; fi
fi
lmp -h > "$work/lmp_help.txt" 2>&1 || true
grep -q "gran/hooke/history" "$work/lmp_help.txt" || { echo "lmp lacks pair gran/hooke/history" >&2; exit 1; }
cmake --build "$build" --target selfcharge dem_benchmark >&2 ||
  { [ -x "$build/bin/selfcharge" ] && [ -x "$build/bin/dem_benchmark" ] || exit 1; echo "build failed; using the existing binaries" >&2; }

# 1. The agitated bed: 60000 steps of kicking from the first step, stopped
# there (its checkpoint.h5 holds the state); the same bed run to a short end
# gives dem.h5 with the radii, the box and the time step.
"$build/bin/selfcharge" -q dem --config "$here/bed_1000.toml" --out "$work/prep" --max-steps 60000 --threads 1
sed 's/^t_end_s = .*/t_end_s = 0.001/' "$here/bed_1000.toml" > "$work/bed_short.toml"
"$build/bin/selfcharge" -q dem --config "$work/bed_short.toml" --out "$work/short" --threads 1
cp "$work/short/dem.h5" "$work/prep/dem.h5"
read -r dt skin vkick < <(/usr/bin/python3 "$here/checkpoint_to_lammps.py" "$work/prep" "$work/bed.data")
[ -n "${dt:-}" ] || { echo "converting the prepared bed failed" >&2; exit 1; }

# 2./3. Alternately (so both see the same machine load), REPS times each:
# selfcharge at 1 and 2 threads from the checkpoint, LAMMPS with 1 process.
reps=${REPS:-3}
for r in $(seq "$reps"); do
  DEM_BENCH_CHECKPOINT="$work/prep/checkpoint.h5" DEM_BENCH_CONFIG="$here/bed_1000.toml" \
    "$build/bin/dem_benchmark" --benchmark_format=json --benchmark_out="$work/ours$r.json" >/dev/null
  (cd "$work" && OMP_NUM_THREADS=1 lmp -log none -screen "lammps$r.out" -in "$here/in.bed.lmp" \
    -var data bed.data -var steps "$steps" -var dt "$dt" -var skin "$skin" -var vkick "$vkick" >/dev/null)
  # LAMMPS with 2 MPI ranks (domain decomposition), beside our 2 threads.
  if command -v mpirun >/dev/null 2>&1; then
    (cd "$work" && OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np 2 lmp -log none \
      -screen "lammps2_$r.out" -in "$here/in.bed.lmp" -var data bed.data -var steps "$steps" \
      -var dt "$dt" -var skin "$skin" -var vkick "$vkick" >/dev/null 2>&1) || rm -f "$work/lammps2_$r.out"
  fi
done

/usr/bin/python3 - "$work" "$reps" "$dt" <<'PY'
# Best of REPS for each code, per wall second and per CPU second. On a shared
# machine the wall numbers follow the load; the CPU-second numbers compare work.
import json, re, sys
work, reps, dt = sys.argv[1], int(sys.argv[2]), sys.argv[3]
def lammps(prefix):
    best_w = best_c = 0.0
    info = None
    for r in range(1, reps + 1):
        try:
            txt = open("%s/%s%d.out" % (work, prefix, r)).read()
        except OSError:
            continue
        m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", txt)
        loop, procs, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
        pct = float(re.search(r"([0-9.]+)% CPU use", txt).group(1))
        best_w = max(best_w, atoms * steps / loop)
        best_c = max(best_c, atoms * steps / (loop * pct / 100.0))
        info = (procs, steps, atoms, re.search(r"Ave neighs/atom = ([0-9.]+)", txt).group(1))
    return best_w, best_c, info
lw, lc, (procs, steps, atoms, neigh) = lammps("lammps")
lw2, lc2, info2 = lammps("lammps2_")
ours = {}
for r in range(1, reps + 1):
    for b in json.load(open("%s/ours%d.json" % (work, r)))["benchmarks"]:
        thr = int(b["name"].split("/")[1])
        scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        w, c = atoms / (b["real_time"] * scale), atoms / (b["cpu_time"] * scale)
        o = ours.setdefault(thr, [0.0, 0.0, b["contacts_per_grain"], b["iterations"]])
        o[0], o[1] = max(o[0], w), max(o[1], c)
print("| code | threads | steps | particle-steps/s (wall) | per CPU-second | ratio to LAMMPS (wall / CPU) |")
print("|---|---|---|---|---|---|")
print("| LAMMPS 29Sep2021 gran/hooke/history + wall/gran | 1 | %d | %.3g | %.3g | 1 / 1 |" % (steps, lw, lc))
if info2:
    print("| LAMMPS, 2 MPI ranks | 2 | %d | %.3g | - | %.2f / - |" % (steps, lw2, lw2 / lw))
for thr, (w, c, cpg, it) in sorted(ours.items()):
    cpu = "%.3g" % c if thr == 1 else "-"
    rc = "%.2f" % (c / lc) if thr == 1 else "-"
    print("| selfcharge dem (%.2f contacts/grain) | %d | %d | %.3g | %s | %.2f / %s |" % (cpg, thr, it, w, cpu, w / lw, rc))
    if thr == 2 and info2:
        print("(2 threads vs LAMMPS 2 ranks, wall: %.2f)" % (w / lw2))
print("best of %d alternating runs; LAMMPS %s neighbours/atom (half list with skin); dt = %s s" % (reps, neigh, dt))
PY
