"""Where the outputs go (docs/hardening.md, group outputs): an --out that
cannot be written (mode 555, run as nobody), an --out that is a file, a
full disk (a small tmpfs), and an existing output without --force, for every
subcommand that writes files; `fit` into a full stdout (/dev/full).
Each answer: the contract's exit code, one line, and the directory listing
unchanged (nothing half-written, an existing output untouched)."""
import json
import os
import subprocess

from harness import (BIN, DEM_TINY, FIT_JSON, SWEEP_TURING_TINY, TURING_TINY, check, dem_map, expect_error,
                     expect_ok, finish, listing, mount_tmpfs, synth, tmpdir, umount, write)

d = tmpdir()
video = os.path.join(d, "v.avi")
synth(video)
dem_cfg = write(os.path.join(d, "dem.toml"), DEM_TINY)
sweep_cfg = write(os.path.join(d, "sweep.toml"), SWEEP_TURING_TINY)
fit_json = write(os.path.join(d, "fit.json"), json.dumps(FIT_JSON))
sim_map = dem_map(os.path.join(d, "map.h5"))
for p in (video, dem_cfg, sweep_cfg, fit_json, sim_map):
    os.chmod(p, 0o644)

# One small job of every subcommand that writes files; `out` is where it writes.
JOBS = {
    "analyze": lambda out: ["analyze", video, "--out", out],
    "synth": lambda out: ["synth", "--out", out, "--width", "160", "--height", "120", "--duration-s", "1"],
    "turing": lambda out: ["turing", "--out", out, *TURING_TINY],
    "dem": lambda out: ["dem", "--config", dem_cfg, "--out", out],
    "sweep": lambda out: ["sweep", "turing", "--config", sweep_cfg, "--out", out],
    "compare": lambda out: ["compare", "--measured", fit_json, "--sim", sim_map, "--out", out],
}


def target(cmd, parent):
    return os.path.join(parent, "x.avi" if cmd == "synth" else "out")


# --- an --out whose parent cannot be written (mode 555; root writes anyway, so run as nobody)
ro = os.path.join(d, "readonly")
os.mkdir(ro)
os.chmod(ro, 0o555)
for cmd, job in JOBS.items():
    expect_error(f"{cmd}: --out under a read-only directory (run as nobody)", job(target(cmd, ro)), user="nobody",
                 watch=[ro], words=["readonly"])

# --- an --out that is a regular file
for cmd, job in JOBS.items():
    if cmd == "synth":
        continue  # synth's --out is a file; its existing-output row is below
    f = write(os.path.join(d, f"{cmd}_is_a_file"), "keep me\n")
    expect_error(f"{cmd}: --out is an existing file", job(f), watch=[f], words=[os.path.basename(f)])
    check(open(f).read() == "keep me\n", f"{cmd}: the file given as --out is untouched")

# --- an existing output without --force: refused, every file left as it was; --force then works.
# A sweep is the exception by design (docs/sweep.md): a rerun with the same config continues it,
# so a finished sweep rerun computes nothing and leaves every point as it was; another config is refused.
for cmd, job in JOBS.items():
    if cmd == "sweep":
        continue
    out = target(cmd, os.path.join(d, "existing_" + cmd))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    expect_ok(f"{cmd}: first run", job(out))
    before = {p: open(os.path.join(out, p) if os.path.isdir(out) else out, "rb").read()
              for p in (listing(out) if os.path.isdir(out) else {"": 0}) if not os.path.isdir(os.path.join(out, p))}
    expect_error(f"{cmd}: an existing output without --force", job(out), watch=[os.path.dirname(out)],
                 words=["--force"])
    after = {p: open(os.path.join(out, p) if os.path.isdir(out) else out, "rb").read() for p in before}
    check(before == after, f"{cmd}: every existing file byte-identical after the refusal")
    expect_ok(f"{cmd}: --force overwrites", job(out) + ["--force"])

out = os.path.join(d, "existing_sweep")
expect_ok("sweep: first run", JOBS["sweep"](out))
points = {p: open(os.path.join(out, "points", p), "rb").read() for p in listing(os.path.join(out, "points"))
          if os.path.isfile(os.path.join(out, "points", p))}
r = expect_ok("sweep: a rerun of a finished sweep", JOBS["sweep"](out))
s = json.load(open(os.path.join(out, "summary.json")))
check(s["computed_now"] == 0 and s["points_done"] == s["points"], "sweep: the rerun computed no point")
check(points == {p: open(os.path.join(out, "points", p), "rb").read() for p in points},
      "sweep: every point file byte-identical after the rerun")
other = write(os.path.join(d, "sweep_other.toml"), SWEEP_TURING_TINY.replace("n = 2 }\n[turing]", "n = 3 }\n[turing]"))
expect_error("sweep: another config in a finished sweep's directory without --force",
             ["sweep", "turing", "--config", other, "--out", out], watch=[out], words=["--force"])

# --- a full disk: a 256 KiB tmpfs filled up to ~24 KiB; every job needs more than that
full = os.path.join(d, "full")
if mount_tmpfs(full, "256k"):
    try:
        with open(os.path.join(full, "filler"), "wb") as f:
            f.write(b"\0" * (256 - 24) * 1024)
        for cmd, job in JOBS.items():
            if cmd == "compare":
                continue  # its outputs (report, figures) are smaller than the hole; the row below fills it all
            expect_error(f"{cmd}: disk full while writing", job(target(cmd, full)), code=1, watch=[full],
                         words=["disk full"] if cmd != "synth" else [])
        with open(os.path.join(full, "filler2"), "wb") as f:
            try:
                f.write(b"\0" * 1024 * 1024)
            except OSError:
                pass
        expect_error("compare: disk full while writing", JOBS["compare"](target("compare", full)), code=1,
                     watch=[full])
    finally:
        umount(full)
else:
    check(False, "cannot mount a tmpfs: the disk-full rows need root")

# --- fit prints to stdout: a stdout that cannot take it (/dev/full) is a runtime failure
csv = write(os.path.join(d, "h.csv"), "t,h\n" + "".join(f"{0.2*i},{1 + 2 * 2.718281828 ** (-1.3 * 0.2 * i)}\n"
                                                        for i in range(20)))
with open("/dev/full", "w") as devfull:
    r = subprocess.run([BIN, "-q", "fit", csv, "--json"], stdout=devfull, stderr=subprocess.PIPE, text=True)
lines = [l for l in r.stderr.splitlines() if l.strip()]
check(r.returncode == 1, f"fit --json into /dev/full: exit {r.returncode} (want 1)")
check(len(lines) == 1 and lines[0].startswith("selfcharge: error: "), f"fit into /dev/full: one error line: {lines}")

finish(d)
