#!/usr/bin/env python3
"""Two builds of selfcharge, the same outputs: runs both binaries over the same
cases and compares every file they leave.

    /usr/bin/python3 scripts/compare_builds.py OLD_BIN NEW_BIN [WORK_DIR] [--only analyze|dem|turing|fit]

Cases: analyze over 16 option sets (t0 auto, a manual level, max and sum,
ROI and calibration, rotate and flip, one decoder thread, the OpenCV reader,
robust loss and bootstrap, compressed cube, H.264 with both luma mappings, PNG
and 16-bit TIFF sequences, no level sensitivity with the Cauchy loss); fit of
the heights; the DEM beds of the determinism tests (direct, near_far, its
inner zone and held forces; 130 grains, threaded loops forced) run whole, and
stopped with --max-steps then resumed; the two-grain scene; the Turing solvers
with a fitted rate map.

Each case runs in the same directory for both builds (outputs may name their
own path), then moves aside. HDF5 files compare dataset by dataset and
attribute by attribute, bit for bit (tests/determinism/h5compare.py);
summary.json and other JSON files as parsed data; every other file byte for
byte. Wall-clock fields and the version/revision strings are the only things
left out. Exit 0 when every output is identical, 1 otherwise.
"""
import json
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tests", "determinism"))
import h5compare  # noqa: E402

VERSION_KEYS = re.compile(r"(version|revision|git)", re.I)
h5compare.IGNORE = re.compile(h5compare.IGNORE.pattern[:-1] + r"|version|revision|git)", re.I)
# The same inside JSON kept as an HDF5 attribute (turing.h5's "summary"),
# which h5compare parses and strips of WALL_KEYS only.
h5compare.WALL_KEYS = h5compare.WALL_KEYS + ("version", "revision")

VIDEO = os.path.join(ROOT, "sample_data", "drop_tower_synth.mp4")

DEM_BED = ("[box]\nlx_m = 0.012\nly_m = 0.012\n[bed]\ngrains = 130\n"
           "[run]\nsettle_max_s = 0.001\nt_end_s = 0.0015\n"
           "[charging]\nchi_e = 1.0\neta = 1.0\n"
           "[electrostatics]\nmethod = \"{method}\"\n{extra}"
           "[execution]\nparallel_min_grains = 0\n"
           "[output]\nsnapshot_interval_s = 0.0005\ncheckpoint_interval_s = 0.0005\n")
DEM_EXTRA = {"near_far_inner": "near_inner_rel = 1.25\nnear_rate = false\n",
             "near_far_held": "near_rate = false\n"}


def inputs(work, binary):
    """Synthetic inputs (made once, by the old build) for the sequence and H.264 cases."""
    d = os.path.join(work, "inputs")
    if os.path.isdir(d):
        return d
    os.makedirs(d)
    for fmt, name in (("h264", "synth_h264.mp4"), ("png", "synth_png"), ("tiff16", "synth_tiff16")):
        subprocess.run([binary, "-q", "synth", "--out", os.path.join(d, name), "--format", fmt,
                        "--duration-s", "3", "--a-per-s", "1.5", "--seed", "7"], check=True)
    for fmt in ("h264", "png", "tiff16"):
        pass
    with open(os.path.join(d, "bed.toml.in"), "w") as f:
        f.write(DEM_BED)
    return d


def cases(inp):
    a = ["analyze"]
    v = VIDEO
    c = {
        "an_default": a + [v],
        "an_t0_auto": a + [v, "--t0-s", "auto"],
        "an_level": a + [v, "--level", "120"],
        "an_max": a + [v, "--combine", "max", "--level", "120"],  # no automatic level over maxima
        "an_sum": a + [v, "--combine", "sum"],
        "an_roi_cal": a + [v, "--roi", "20,0,280,240", "--px-per-mm", "30"],
        "an_rotate_flip": a + [v, "--rotate", "180", "--flip", "vertical"],
        "an_one_decoder": a + [v, "--decode-threads", "1"],
        "an_opencv": a + [v, "--video-reader", "opencv"],
        "an_robust_boot": a + [v, "--loss", "huber", "--bootstrap", "--bootstrap-replicates", "40", "--seed", "3"],
        "an_compressed": a + [v, "--compress-cube"],
        "an_h264_expand": a + [os.path.join(inp, "synth_h264.mp4"), "--luma", "expand"],
        "an_h264_coded": a + [os.path.join(inp, "synth_h264.mp4"), "--luma", "coded"],
        "an_png_seq": a + [os.path.join(inp, "synth_png"), "--fps", "100"],
        "an_tiff16_seq": a + [os.path.join(inp, "synth_tiff16"), "--fps", "100"],
        "an_cauchy_nolevels": a + [v, "--no-level-sensitivity", "--loss", "cauchy"],
    }
    return c


def run(binary, args, out, threads=2, cwd=None):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    r = subprocess.run([binary, "-q"] + args + ["--out", out], capture_output=True, text=True, env=env, cwd=cwd)
    return r.returncode, re.sub(r"\d+(\.\d+)? ?(s|ms|min)\b", "<t>", r.stderr)


def strip(obj):
    obj = h5compare.strip_wall(obj)
    if isinstance(obj, dict):
        return {k: strip(v) for k, v in obj.items() if not VERSION_KEYS.search(k)}
    if isinstance(obj, list):
        return [strip(v) for v in obj]
    return obj


def compare_dirs(da, db):
    diffs = []
    files = set()
    for base in (da, db):
        for root, _, names in os.walk(base):
            for n in names:
                files.add(os.path.relpath(os.path.join(root, n), base))
    for rel in sorted(files):
        pa, pb = os.path.join(da, rel), os.path.join(db, rel)
        if not (os.path.exists(pa) and os.path.exists(pb)):
            diffs.append(f"{rel}: only in {'old' if os.path.exists(pa) else 'new'}")
            continue
        if rel.endswith(".h5"):
            d, n = h5compare.compare(pa, pb)
            if d:
                diffs.append(f"{rel}: {d[:3]}")
        elif rel.endswith(".json"):
            with open(pa) as fa, open(pb) as fb:
                if strip(json.load(fa)) != strip(json.load(fb)):
                    diffs.append(f"{rel}: JSON differs")
        elif rel.endswith((".html", ".md")):
            with open(pa) as fa, open(pb) as fb:
                ta = re.sub(r"(version|revision|git)[^<\n]*", "", fa.read())
                tb = re.sub(r"(version|revision|git)[^<\n]*", "", fb.read())
            if ta != tb:
                diffs.append(f"{rel}: text differs")
        else:
            with open(pa, "rb") as fa, open(pb, "rb") as fb:
                if fa.read() != fb.read():
                    diffs.append(f"{rel}: bytes differ")
    return diffs, len(files)


def main():
    args = [x for x in sys.argv[1:] if not x.startswith("--only")]
    only = next((x.split("=", 1)[1] for x in sys.argv[1:] if x.startswith("--only=")), None)
    old, new = os.path.abspath(args[0]), os.path.abspath(args[1])
    work = os.path.abspath(args[2] if len(args) > 2 else "/tmp/selfcharge_compare_builds")
    os.makedirs(work, exist_ok=True)
    inp = inputs(work, old)
    jobs = []  # (name, [steps]) each step: (args, out_rel, threads)
    for name, a in cases(inp).items():
        jobs.append((name, "analyze", [(a, "out", 2)]))
    jobs.append(("fit_heights", "fit", [(["fit", "FITCSV", "--json"], None, 1)]))
    for method in ("direct", "near_far", "near_far_inner", "near_far_held"):
        cfg = os.path.join(inp, f"bed_{method}.toml")
        with open(cfg, "w") as f:
            f.write(DEM_BED.format(method=method.replace("_inner", "").replace("_held", ""),
                                   extra=DEM_EXTRA.get(method, "")))
        jobs.append((f"dem_{method}", "dem", [(["dem", "--config", cfg], "out", 2)]))
        jobs.append((f"dem_{method}_resumed", "dem",
                     [(["dem", "--config", cfg, "--max-steps", "301"], "out", 1),
                      (["dem", "--config", cfg, "--resume"], "out", 2)]))
    jobs.append(("dem_two_grains", "dem",
                 [(["dem", "--config", os.path.join(ROOT, "sample_data", "dem_two_grains.toml")], "out", 2)]))
    targs = ["--nx", "16", "--ny", "16", "--nz", "6", "--t-end", "4e4", "--map", "--map-fit",
             "--map-A", "0:0.001:3", "--map-AmB", "-0.001:0.0005:3"]
    for solver in ("exact", "euler"):
        jobs.append((f"turing_{solver}", "turing", [(["turing", "--solver", solver] + targs, "out", 2)]))

    failures = 0
    for name, kind, steps in jobs:
        if only and kind != only:
            continue
        results = {}
        for tag, binary in (("old", old), ("new", new)):
            rund = os.path.join(work, "run", name)
            shutil.rmtree(rund, ignore_errors=True)
            os.makedirs(rund)
            log = []
            for sargs, out, threads in steps:
                if sargs[0] == "fit":
                    csv = os.path.join(work, tag, "an_default", "out", "heights.csv")
                    r = subprocess.run([binary] + [csv if x == "FITCSV" else x for x in sargs],
                                       capture_output=True, text=True)
                    with open(os.path.join(rund, "fit.json"), "w") as f:
                        f.write(r.stdout)
                    log.append((r.returncode, r.stderr))
                else:
                    log.append(run(binary, sargs, os.path.join(rund, out), threads, cwd=rund))
            dest = os.path.join(work, tag, name)
            shutil.rmtree(dest, ignore_errors=True)
            os.makedirs(os.path.dirname(dest), exist_ok=True)
            shutil.move(rund, dest)
            results[tag] = log
        diffs, n = compare_dirs(os.path.join(work, "old", name), os.path.join(work, "new", name))
        codes_old = [c for c, _ in results["old"]]
        codes_new = [c for c, _ in results["new"]]
        if codes_old != codes_new:
            diffs.append(f"exit codes {codes_old} vs {codes_new}")
        ok = not diffs
        failures += not ok
        print(f"{'same' if ok else 'DIFF'} {name}: {n} files, exit {codes_new}" + ("" if ok else f" {diffs[:6]}"),
              flush=True)
    print("all outputs identical" if not failures else f"{failures} case(s) differ")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
