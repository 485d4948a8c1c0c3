"""Shared pieces of the hardening tests (docs/hardening.md): run the binary,
check the answer to a bad input (exit code, one line on stderr, nothing
half-written on disk), make small inputs.

Every check is judged against the outside contract (docs/contract.md),
not against what the code happens to print: exit 2 for bad input, 1 for a
runtime fault, one line `selfcharge: error: ...`, and the directory listing
before and after the run.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

BIN = os.environ["SELFCHARGE_BIN"]
failures = []
PREFIX = "selfcharge: error: "


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg, flush=True)
    if not cond:
        failures.append(msg)
    return cond


def run(args, timeout=300, env=None, user=None):
    """Runs `selfcharge -q ARGS`; with user="nobody" under setpriv (the
    permission rows: root reads and writes through chmod)."""
    cmd = [BIN, "-q", *args]
    if user and os.geteuid() == 0:
        cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--", *cmd]
    e = dict(os.environ)
    if env:
        e.update(env)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=e)


def listing(path):
    """Every file and directory under `path` (relative names), or None."""
    if not os.path.exists(path):
        return None
    if not os.path.isdir(path):
        return {"<file>": os.path.getsize(path)}
    out = {}
    for root, dirs, files in os.walk(path):
        for n in dirs + files:
            p = os.path.join(root, n)
            out[os.path.relpath(p, path)] = os.path.getsize(p) if os.path.isfile(p) else -1
    return out


def expect_error(label, args, code=2, watch=(), words=(), user=None, timeout=300):
    """The run fails with `code`, one stderr line that starts with the
    contract's prefix and holds every one of `words` (case-insensitive), and
    leaves each path in `watch` as it was before (absent stays absent, a
    directory keeps exactly its files)."""
    before = {w: listing(w) for w in watch}
    r = run(args, user=user, timeout=timeout)
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    one = len(lines) == 1 and lines[0].startswith(PREFIX)
    check(r.returncode == code, f"{label}: exit {r.returncode} (want {code})")
    check(one, f"{label}: one error line: {lines[:3]}")
    msg = lines[0] if lines else ""
    for w in words:
        check(w.lower() in msg.lower(), f"{label}: the message names '{w}' ({msg})")
    for w in watch:
        after = listing(w)
        check(after == before[w], f"{label}: {w} left as it was ({'absent' if before[w] is None else len(before[w])}"
              f" -> {'absent' if after is None else sorted(after)[:6]})")
        if before[w] is None and after is not None:  # keep one failure from failing the rows after it
            shutil.rmtree(w, ignore_errors=True) if os.path.isdir(w) else os.remove(w)
    return r


def expect_ok(label, args, timeout=600, user=None):
    r = run(args, timeout=timeout, user=user)
    check(r.returncode == 0, f"{label}: exit 0 ({r.stderr.strip()[-300:]})")
    return r


def synth(path, fmt="mjpg", a=1.5, seed=3, width=160, height=120, duration=3.0, extra=()):
    r = run(["synth", "--out", path, "--format", fmt, "--a-per-s", str(a), "--width", str(width),
             "--height", str(height), "--duration-s", str(duration), "--seed", str(seed), *extra])
    if r.returncode != 0:
        sys.exit(f"synth failed: {r.stderr}")
    with open(path + ".truth.json") as f:
        return json.load(f)


def tmpdir():
    d = tempfile.mkdtemp(prefix="selfcharge_hard_")
    os.chmod(d, 0o755)  # the permission rows run as nobody inside it
    w = os.path.join(d, "w")
    os.mkdir(w)
    os.chmod(w, 0o777)  # where nobody may write (its --out)
    return d


def nobody_out(d):
    """An --out the permission rows (run as nobody) may create."""
    return os.path.join(d, "w", "out")


def write(path, text, mode="w"):
    with open(path, mode) as f:
        f.write(text)
    return path


def mount_tmpfs(path, size="1m"):
    """A small tmpfs (root only): the disk-full rows. Returns True if mounted."""
    os.makedirs(path, exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", path],
                          capture_output=True).returncode == 0


def umount(path):
    subprocess.run(["umount", path], capture_output=True)


def finish(d=None):
    if d:
        shutil.rmtree(d, ignore_errors=True)
    print(f"{len(failures)} failed" if failures else "all passed")
    sys.exit(1 if failures else 0)


# Small jobs of every subcommand (seconds each on a loaded 2-core machine).
DEM_TINY = ("[bed]\ngrains = 8\n[box]\nlx_m = 0.006\nly_m = 0.006\n[run]\nsettle_max_s = 0.01\nt_end_s = 0.01\n"
            "[output]\nsample_interval_s = 0.001\nsnapshot_interval_s = 0.005\ncheckpoint_interval_s = 0.002\n")
TURING_TINY = ["--nx", "8", "--ny", "8", "--nz", "4", "--t-end", "5e4", "--n-out", "100"]
SWEEP_TURING_TINY = ("[sweep]\nA = { min = 0.0, max = 0.001, n = 2 }\nA_minus_B = { min = -0.001, max = 0.0, n = 2 }\n"
                     "[turing]\nnx = 8\nny = 8\nnz = 4\nt_end = 5e4\nn_out = 100\n")
FIT_JSON = {"converged": True, "a_per_s": 1.31, "a_stderr": 0.03, "a_ci95": [1.25, 1.37]}


def dem_map(path, rate=((0.1, 0.2),), units=None):
    """A hand-made DEM rate map (the layout compare reads: [eta][chi_e])."""
    import h5py
    import numpy as np
    rate = np.array(rate, dtype=float)
    with h5py.File(path, "w") as f:
        f["chi_e"] = np.linspace(0.0, 1.0, rate.shape[1])
        f["eta"] = np.linspace(0.5, 1.0, rate.shape[0])
        f["rate_log10_per_s"] = rate
        f["rate_log10_stderr_per_s"] = np.full_like(rate, 0.01)
        if units:
            f["rate_log10_per_s"].attrs["units"] = units
    return path
