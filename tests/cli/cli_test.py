"""End-to-end checks of `selfcharge synth` / `analyze` / `fit` against the
contract (docs/contract.md): recovery of a known decay rate, output
files and keys, exit codes and one-line errors, nothing left behind."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

BIN = os.environ["SELFCHARGE_BIN"]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def run(*args, **kw):
    return subprocess.run([BIN, "-q", *args], capture_output=True, text=True, **kw)


def synth(path, fmt, a, seed, extra=()):
    r = run("synth", "--out", path, "--format", fmt, "--a-per-s", str(a), "--width", "320",
            "--height", "240", "--seed", str(seed), *extra)
    assert r.returncode == 0, r.stderr
    with open(path + ".truth.json") as f:
        return json.load(f)


def recover(fmt, a, seed, fps_arg):
    d = tempfile.mkdtemp(prefix="selfcharge_cli_")
    try:
        src = os.path.join(d, "video.avi" if fmt == "mjpg" else "frames")
        truth = synth(src, fmt, a, seed)
        out = os.path.join(d, "out")
        r = run("analyze", src, "--out", out, *fps_arg)
        check(r.returncode == 0, f"{fmt}: analyze exits 0 ({r.stderr.strip()[-200:]})")
        s = json.load(open(os.path.join(out, "summary.json")))
        fit = s["fit"]
        rel = abs(fit["a_per_s"] - truth["a_per_s"]) / truth["a_per_s"]
        check(rel < 0.05, f"{fmt}: a = {fit['a_per_s']:.4f} within 5% of truth {truth['a_per_s']} ({100*rel:.2f}%)")
        lo, hi = fit["a_ci95"]
        check(lo <= truth["a_per_s"] <= hi, f"{fmt}: 95% interval [{lo:.4f}, {hi:.4f}] covers the truth")
        check(abs(s["plate_row"] - truth["plate_row"]) < 1.0,
              f"{fmt}: plate row {s['plate_row']:.2f} found within 1 px of {truth['plate_row']}")
        check(s["frames"] == truth["frames"], f"{fmt}: all {truth['frames']} frames read")
    finally:
        shutil.rmtree(d)


def outputs():
    d = tempfile.mkdtemp(prefix="selfcharge_cli_")
    try:
        src = os.path.join(d, "v.avi")
        synth(src, "mjpg", 1.31, 5)
        out = os.path.join(d, "out")
        r = run("analyze", src, "--out", out, "--px-per-mm", "30")
        check(r.returncode == 0, "analyze with --px-per-mm exits 0")
        s = json.load(open(os.path.join(out, "summary.json")))
        for k in ["frames", "fps", "window_s", "plate_row", "level", "heights", "fit"]:
            check(k in s, f"summary.json has '{k}'")
        check(set(s["level"]) >= {"value", "mode"} and s["level"]["mode"] == "auto", "level has value and mode auto")
        check(set(s["heights"]) >= {"t_s", "h", "h_stderr", "unit"} and s["heights"]["unit"] == "mm",
              "heights in mm with t_s, h, h_stderr")
        fitkeys = ["converged", "a_per_s", "a_stderr", "a_ci95", "h0", "h1", "h0_stderr", "h1_stderr",
                   "rss", "r2", "dof", "durbin_watson", "warnings"]
        for k in fitkeys:
            check(k in s["fit"], f"fit object has '{k}'")
        check(abs(s["fps"] - 110) < 1e-6 and s["window_s"] == 0.2, "fps 110 from the container, window 0.2 s")
        for f in ["analysis.h5", "superpositions.png", "profiles.png", "height_fit.png", "heights.csv"]:
            check(os.path.getsize(os.path.join(out, f)) > 0, f"{f} written")
        check(not [f for f in os.listdir(out) if f.startswith(".")], "no temporaries left in --out")
        import h5py
        with h5py.File(os.path.join(out, "analysis.h5"), "r") as h:
            names = []
            h.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
            check(len(names) >= 10, f"analysis.h5 holds {len(names)} datasets")
            for n in names:
                check("units" in h[n].attrs and "long_name" in h[n].attrs, f"{n} has units and long_name")
            k = len(s["heights"]["h"])
            check(h["profiles/gray"].shape[0] == k, "profiles are (time x height)")
            check(h["superpositions/images"].shape == (k, 240, 320), "superpositions are (time x rows x cols)")
            check(json.loads(h.attrs["config"])["px_per_mm"] == 30, "config recorded as a root attribute")
            check("OpenCV" in h.attrs["versions"], "versions recorded as a root attribute")
        # `fit` on the heights CSV agrees with the analysis
        r = run("fit", os.path.join(out, "heights.csv"), "--json")
        check(r.returncode == 0, "fit heights.csv --json exits 0")
        j = json.loads(r.stdout)
        check(abs(j["a_per_s"] - s["fit"]["a_per_s"]) < 1e-6 * s["fit"]["a_per_s"],
              "selfcharge fit reproduces the analysis fit from heights.csv")
        # refusing to overwrite, then --force
        r = run("analyze", src, "--out", out)
        check(r.returncode == 2 and "--force" in r.stderr, "existing output refused without --force")
        r = run("analyze", src, "--out", out, "--force")
        check(r.returncode == 0, "--force overwrites")
        r = subprocess.run([BIN, "--version"], capture_output=True, text=True)
        check(r.returncode == 0 and all(x in r.stdout for x in ["OpenCV", "Ceres", "HDF5", "Eigen"]),
              "--version names OpenCV, Ceres, HDF5, Eigen")
        for sub in ["analyze", "fit", "synth"]:
            r = subprocess.run([BIN, sub, "--help"], capture_output=True, text=True)
            check(r.returncode == 0 and "--" in r.stdout, f"{sub} --help exits 0")
    finally:
        shutil.rmtree(d)


def expect_error(label, args, code=2, out=None):
    r = run(*args)
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    check(r.returncode == code, f"{label}: exit {r.returncode} (want {code})")
    check(len(lines) == 1 and lines[0].startswith("selfcharge: error: "),
          f"{label}: one error line: {lines[:2]}")
    if out is not None:
        check(not os.path.exists(out), f"{label}: nothing left at {out}")


def bad_inputs():
    d = tempfile.mkdtemp(prefix="selfcharge_cli_")
    try:
        out = os.path.join(d, "out")
        expect_error("missing file", ["analyze", os.path.join(d, "nope.avi"), "--out", out], out=out)
        txt = os.path.join(d, "text.avi")
        open(txt, "w").write("this is not a video\n" * 100)
        expect_error("text file named .avi", ["analyze", txt, "--out", out], out=out)
        empty = os.path.join(d, "empty")
        os.mkdir(empty)
        expect_error("empty directory", ["analyze", empty, "--fps", "110", "--out", out], out=out)
        v = os.path.join(d, "v.avi")
        synth(v, "mjpg", 1.31, 9)
        trunc = os.path.join(d, "trunc.avi")
        data = open(v, "rb").read()
        open(trunc, "wb").write(data[: len(data) // 2])
        expect_error("truncated video", ["analyze", trunc, "--out", out], out=out)
        r = run("analyze", trunc, "--out", out, "--allow-truncated")
        check(r.returncode == 0, "truncated video analysed with --allow-truncated")
        shutil.rmtree(out, ignore_errors=True)
        expect_error("--fps 0", ["analyze", v, "--fps", "0", "--out", out], out=out)
        expect_error("window shorter than a frame", ["analyze", v, "--window-s", "0.005", "--out", out], out=out)
        expect_error("too few superpositions", ["analyze", v, "--window-s", "1.5", "--out", out], out=out)
        expect_error("unwritable --out", ["analyze", v, "--out", "/proc/selfcharge/out"])
        expect_error("NaN level", ["analyze", v, "--level", "nan", "--out", out], out=out)
        expect_error("level not crossed", ["analyze", v, "--level", "10000", "--out", out], out=out)
        expect_error("bad roi", ["analyze", v, "--roi", "0,0,5000,10", "--out", out], out=out)
        expect_error("unknown option", ["analyze", v, "--no-such-option", "--out", out], out=out)
        csv = os.path.join(d, "h.csv")
        open(csv, "w").write("t,h\n0,1\n1,nan\n2,3\n3,4\n4,5\n")
        expect_error("NaN in fit CSV", ["fit", csv])
        open(csv, "w").write("t,h\n0,1\n1,1\n2,1\n3,1\n4,1\n")
        expect_error("constant data in fit CSV", ["fit", csv])
        expect_error("missing fit CSV", ["fit", os.path.join(d, "none.csv")])
        expect_error("synth bad rate", ["synth", "--out", os.path.join(d, "x.avi"), "--a-per-s", "-1"],
                     out=os.path.join(d, "x.avi"))
        # disk full: a 1 MiB tmpfs cannot hold analysis.h5 -> runtime failure, exit 1, nothing left
        small = os.path.join(d, "small")
        os.mkdir(small)
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", small],
                          capture_output=True).returncode == 0:
            try:
                expect_error("disk full", ["analyze", v, "--out", os.path.join(small, "out")], code=1,
                             out=os.path.join(small, "out"))
            finally:
                subprocess.run(["umount", small])
        else:
            print("note: cannot mount a tmpfs here; disk-full case not exercised")
    finally:
        shutil.rmtree(d)


group = sys.argv[1]
if group == "recover_mjpg":
    recover("mjpg", 2.2, 21, [])
elif group == "recover_png":
    recover("png", 0.8, 22, ["--fps", "110"])
elif group == "recover_tiff16":
    recover("tiff16", 1.31, 23, ["--fps", "110"])
elif group == "outputs":
    outputs()
elif group == "bad_inputs":
    bad_inputs()
else:
    raise SystemExit("unknown group " + group)
print(f"{len(failures)} failed" if failures else "all passed")
sys.exit(1 if failures else 0)
