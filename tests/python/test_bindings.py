"""`import selfcharge` against the CLI (docs/python.md): each binding gives
the CLI's own numbers on the same input, bad input raises the CLI's message
as SelfchargeInputError (a ValueError), Ctrl-C stops a DEM run at a
checkpoint and the resume is bit-identical, the GIL is released while a job
runs, and every CLI flag is a keyword argument with the flag's default."""
import csv
import inspect
import os
import re
import signal
import threading
import tomllib

import h5py
import numpy as np
import pytest

import selfcharge
from conftest import BED_TOML, cli, cli_error, read_json

# Keys that depend on the wall clock or the command line, not on the computation.
WALL_KEYS = {"wall_s", "particle_steps_per_s", "wall_s_this_segment", "command_line"}


def same_json(a, b, path=""):
    """Equal to the last digit, but for wall-clock keys; returns the differing paths."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in set(a) | set(b):
            if k not in WALL_KEYS:
                out += same_json(a.get(k), b.get(k), f"{path}/{k}")
        return out
    return [] if a == b else [path]


def h5_equal(pa, pb, group):
    """Every dataset under `group` of two HDF5 files, element by element (NaN == NaN)."""
    diffs = []
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        names = []
        fa[group].visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        assert names, f"no datasets under {group}"
        for n in names:
            x, y = fa[group][n][()], fb[group][n][()]
            if x.dtype.kind == "f":
                ok = np.array_equal(x, y, equal_nan=True)
            else:
                ok = np.array_equal(x, y)
            if not ok:
                diffs.append(n)
    return diffs


def kwarg_message(cli_message):
    """The CLI's message with each flag written as its keyword (--window-s -> window_s)."""
    m = re.sub(r"--([a-z][A-Za-z0-9-]*)", lambda g: g.group(1).replace("-", "_"), cli_message)
    return m.replace("INPUT ", "input ").replace("SIMULATOR (turing or dem)", "simulator")


# ------------------------------------------------------------ same numbers as the CLI


def test_analyze_matches_cli(video, analyze_cli, work):
    s = read_json(analyze_cli / "summary.json")
    r = selfcharge.analyze(video, px_per_mm=30, quiet=True)  # out=None: nothing kept
    assert r.out is None
    assert r.a == s["fit"]["a_per_s"] and list(r.a_ci95) == s["fit"]["a_ci95"]
    assert r.t.tolist() == s["heights"]["t_s"] and r.h.tolist() == s["heights"]["h"]
    assert r.h_err.tolist() == s["heights"]["h_stderr"]
    assert r.level == s["level"]["value"] and r.unit == "mm" and r.plate_row == s["plate_row"]
    assert same_json(s, r.summary) == []
    with h5py.File(analyze_cli / "analysis.h5", "r") as f:
        assert np.array_equal(r.profiles, f["profiles/gray"][()])
        assert np.array_equal(r.profile_height, f["profiles/height"][()])
    ds = r.to_xarray()
    assert ds.profiles.dims == ("t", "height") and float(ds.h.sel(t=r.t[3])) == r.h[3]
    # out=DIR writes the CLI's files, with the same summary.
    out = work / "analyze_py"
    r2 = selfcharge.analyze(video, px_per_mm=30, out=out, quiet=True)
    assert r2.out == str(out) and same_json(s, read_json(out / "summary.json")) == []
    assert (out / "heights.csv").read_text() == (analyze_cli / "heights.csv").read_text()


def test_fit_matches_cli(analyze_cli):
    csv_path = analyze_cli / "heights.csv"
    want = __import__("json").loads(cli("fit", csv_path, "--json").stdout)
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t, h, e = (np.array([float(r[k]) for r in rows]) for k in ("t", "h", "h_stderr"))
    r = selfcharge.fit(t, h, e)
    assert same_json(want, r.json) == []
    assert r.a == want["a_per_s"] and r.converged
    # The options the flags set: a robust loss and the bootstrap.
    want = __import__("json").loads(
        cli("fit", csv_path, "--json", "--loss", "huber", "--bootstrap", "--bootstrap-replicates", "50").stdout)
    r = selfcharge.fit(t, h, e, loss="huber", bootstrap=True, bootstrap_replicates=50)
    assert same_json(want, r.json) == []


TURING_ARGS = dict(nx=8, ny=8, nz=4, dx=1.0, t_end=20000.0, n_out=100)


def test_turing_matches_cli(work):
    flags = [x for k, v in TURING_ARGS.items() for x in (f"--{k.replace('_', '-')}", v)]
    cli("turing", "--out", work / "turing_cli", *flags)
    r = selfcharge.turing(out=work / "turing_py", quiet=True, **TURING_ARGS)
    s = read_json(work / "turing_cli" / "summary.json")
    assert same_json(s, r.summary) == []
    assert r.onset == s["onset"]
    assert r.rate_fit_log10_per_unit == s["rate_fit_log10_per_unit"]
    assert r.rate_dispersion_ln_per_unit == s["rate_dispersion_ln_per_unit"]
    assert h5_equal(work / "turing_cli" / "turing.h5", work / "turing_py" / "turing.h5", "/") == []
    ds = r.to_xarray()
    assert ds.mean_abs_C.dims == ("time",)


def test_dem_matches_cli(work, bed):
    cli("dem", "--config", bed, "--out", work / "dem_cli")
    r = selfcharge.dem(bed, out=work / "dem_py", quiet=True)
    s = read_json(work / "dem_cli" / "summary.json")
    assert r.finished and same_json(s, r.summary) == []
    assert r.rate_log10_per_s == s["rate_log10_per_s"]
    assert h5_equal(work / "dem_cli" / "dem.h5", work / "dem_py" / "dem.h5", "/") == []
    ts = r.to_xarray()
    assert ts.kinetic_energy_J.dims == ("time_s",)
    assert np.array_equal(ts.kinetic_energy_J.values, h5py.File(work / "dem_cli" / "dem.h5")["timeseries/kinetic_energy_J"][()])
    # The same config as a dict.
    d = selfcharge.dem(tomllib.loads(BED_TOML), out=work / "dem_dict", quiet=True)
    assert same_json(s, d.summary) == []


def test_sweep_matches_cli(work, sweep_config, sweep_cli):
    r = selfcharge.sweep("turing", sweep_config, out=work / "sweep_py", quiet=True)
    assert r.points == 4 and r.points_done == 4
    s = read_json(sweep_cli / "summary.json")
    assert same_json({k: v for k, v in s.items() if k != "rate_map"},
                     {k: v for k, v in r.summary.items() if k != "rate_map"}) == []
    assert h5_equal(sweep_cli / "rate_map.h5", work / "sweep_py" / "rate_map.h5", "/") == []
    m = r.to_xarray()
    assert set(m.dims) >= {"A", "A_minus_B"}


def test_compare_matches_cli(work, analyze_cli, sweep_cli):
    sim = sweep_cli / "rate_map.h5"
    cli("compare", "--measured", f"video={analyze_cli}", "--sim", sim, "--out", work / "compare_cli")
    r = selfcharge.compare({"video": analyze_cli}, sim, out=work / "compare_py", quiet=True)
    s = read_json(work / "compare_cli" / "summary.json")
    assert same_json(s, r.summary) == []


# ------------------------------------------------------------ bad input: the CLI's message


def bad_cases(work, video, bed, sweep_config):
    """(id, CLI args, the same call from Python) — three per job."""
    o = str(work / "bad_out")
    missing = str(work / "no_such_file")
    unknown = work / "bad_key.toml"
    unknown.write_text(BED_TOML + "\n[run2]\nx = 1\n")
    two = work / "two.csv"
    two.write_text("t,h\n0,1\n1,0.5\n")
    big_shard = dict(shard="3/2")
    return [
        ("analyze-window", ["analyze", video, "--out", o, "--window-s", "-1"],
         lambda: selfcharge.analyze(video, window_s=-1)),
        ("analyze-missing", ["analyze", missing, "--out", o], lambda: selfcharge.analyze(missing)),
        ("analyze-level", ["analyze", video, "--out", o, "--level", "abc"],
         lambda: selfcharge.analyze(video, level="abc")),
        ("fit-loss-scale", ["fit", two, "--loss-scale", "0"], lambda: selfcharge.fit([0, 1], [1, 0.5], loss_scale=0)),
        ("fit-a-start", ["fit", two, "--a-start", "-1"], lambda: selfcharge.fit([0, 1], [1, 0.5], a_start=-1)),
        ("fit-too-few", ["fit", two], lambda: selfcharge.fit([0, 1], [1, 0.5])),
        ("turing-nx", ["turing", "--out", o, "--nx", "0"], lambda: selfcharge.turing(out=o, nx=0)),
        ("turing-solver", ["turing", "--out", o, "--solver", "rk4"], lambda: selfcharge.turing(out=o, solver="rk4")),
        ("turing-amplitude", ["turing", "--out", o, "--amplitude", "-1"],
         lambda: selfcharge.turing(out=o, amplitude=-1)),
        ("dem-missing", ["dem", "--config", missing, "--out", o], lambda: selfcharge.dem(missing, out=o)),
        ("dem-threads", ["dem", "--config", bed, "--out", o, "--threads", "-1"],
         lambda: selfcharge.dem(bed, out=o, threads=-1)),
        ("dem-unknown-key", ["dem", "--config", unknown, "--out", o], lambda: selfcharge.dem(unknown, out=o)),
        ("sweep-simulator", ["sweep", "lammps", "--config", sweep_config, "--out", o],
         lambda: selfcharge.sweep("lammps", sweep_config, out=o)),
        ("sweep-shard", ["sweep", "turing", "--config", sweep_config, "--out", o, "--shard", "3/2"],
         lambda: selfcharge.sweep("turing", sweep_config, out=o, **big_shard)),
        ("sweep-missing", ["sweep", "turing", "--config", missing, "--out", o],
         lambda: selfcharge.sweep("turing", missing, out=o)),
        ("compare-measured", ["compare", "--measured", missing, "--sim", missing, "--out", o],
         lambda: selfcharge.compare(missing, missing, out=o)),
        ("compare-time-scale", ["compare", "--measured", missing, "--sim", missing, "--out", o,
                                "--turing-time-scale-s", "10"],
         lambda: selfcharge.compare(missing, missing, out=o, turing_time_scale_s=10)),
        ("compare-z", ["compare", "--measured", missing, "--sim", missing, "--out", o, "--z", "-1"],
         lambda: selfcharge.compare(missing, missing, out=o, z=-1)),
    ]


BAD_IDS = ["analyze-window", "analyze-missing", "analyze-level", "fit-loss-scale", "fit-a-start", "fit-too-few",
           "turing-nx", "turing-solver", "turing-amplitude", "dem-missing", "dem-threads", "dem-unknown-key",
           "sweep-simulator", "sweep-shard", "sweep-missing", "compare-measured", "compare-time-scale", "compare-z"]


@pytest.mark.parametrize("case", BAD_IDS)
def test_bad_input_raises_the_cli_message(case, work, video, bed, sweep_config):
    _, args, call = next(c for c in bad_cases(work, video, bed, sweep_config) if c[0] == case)
    want = cli_error(*args)
    with pytest.raises(selfcharge.SelfchargeInputError) as e:
        call()
    assert isinstance(e.value, ValueError)
    got = str(e.value)
    if case.startswith("fit"):  # the CLI names its CSV first; the arrays have no name
        want = want.removeprefix(f"{work / 'two.csv'}: ")
    assert got == kwarg_message(want)
    assert not os.path.exists(work / "bad_out"), "a refused job leaves no output"


def test_runtime_failure_is_runtime_error(work):
    # The overlap guard trips on a head-on collision too fast for the
    # contacts (a failure while running: exit 1 in the CLI).
    cfg = {"box": {"lx_m": 0.01, "ly_m": 0.01, "bottom_wall": False},
           "run": {"settle": False, "kick": False, "t_end_s": 0.01, "gravity_m_s2": [0.0, 0.0, 0.0],
                   "overlap_guard_rel": 0.0001},
           "grain": [{"position_m": [0.003, 0.005, 0.005], "velocity_m_s": [0.5, 0.0, 0.0], "radius_m": 0.00075},
                     {"position_m": [0.007, 0.005, 0.005], "velocity_m_s": [-0.5, 0.0, 0.0], "radius_m": 0.00075}]}
    path = work / "fail.toml"
    path.write_text(selfcharge._toml(cfg))
    r = cli("dem", "--config", path, "--out", work / "dem_fail_cli", check=False)
    assert r.returncode == 1
    with pytest.raises(RuntimeError) as e:
        selfcharge.dem(cfg, out=work / "dem_fail", quiet=True)
    assert not isinstance(e.value, ValueError)
    assert str(e.value) == r.stderr.strip().splitlines()[-1].removeprefix("selfcharge: error: ").replace(
        "dem_fail_cli", "dem_fail")


# ------------------------------------------------------------ Ctrl-C, resume, GIL, progress


def long_bed():
    cfg = tomllib.loads(BED_TOML)
    cfg["run"]["t_end_s"] = 0.1  # ~27000 steps
    return cfg


def test_keyboard_interrupt_then_resume_is_bit_identical(work):
    cfg = long_bed()
    path = work / "long_bed.toml"
    path.write_text(selfcharge._toml(cfg))
    cli("dem", "--config", path, "--out", work / "long_cli")
    sent = []

    def ctrl_c(done, total, label, unit):  # Ctrl-C from the terminal, a few thousand steps in
        if done >= 3000 and not sent:
            sent.append(done)
            os.kill(os.getpid(), signal.SIGINT)

    out = work / "long_py"
    with pytest.raises(KeyboardInterrupt) as e:
        selfcharge.dem(path, out=out, quiet=True, progress=ctrl_c)
    assert "checkpoint is saved" in str(e.value)
    assert (out / "checkpoint.h5").exists() and not (out / "summary.json").exists()
    r = selfcharge.dem(path, out=out, resume=True, quiet=True)
    assert r.finished
    s = read_json(work / "long_cli" / "summary.json")
    assert same_json(s, r.summary) == []
    assert h5_equal(work / "long_cli" / "dem.h5", out / "dem.h5", "/") == []
    # The next job in the same interpreter is not interrupted by the old signal.
    assert selfcharge.dem(path, out=work / "long_again", quiet=True, max_steps=200).step == 200


def test_progress_callback_exception_stops_the_run(work):
    class Stop(Exception):
        pass

    calls = []

    def cb(done, total, label, unit):
        calls.append((done, total, label, unit))
        if len(calls) == 2:
            raise Stop

    out = work / "stop_py"
    with pytest.raises(Stop):
        selfcharge.dem(long_bed(), out=out, quiet=True, progress=cb)
    assert calls[0][2:] == ("dem", "steps") and calls[0][1] > 0
    assert (out / "checkpoint.h5").exists(), "stopped at a checkpoint, as on SIGINT"
    r = selfcharge.dem(long_bed(), out=out, resume=True, quiet=True)
    assert r.finished


def test_gil_is_released_while_a_job_runs(work):
    # A second Python thread watches the module's count of jobs inside their
    # GIL-free part: it can only ever see one running if the job let it run.
    seen, stop = [], threading.Event()

    def watch():
        while not stop.is_set():
            if selfcharge._selfcharge._jobs_running() > 0:
                seen.append(True)
                return

    t = threading.Thread(target=watch)
    t.start()
    try:
        for i in range(5):  # one run is plenty (it lasts ~1 s); a few more make it certain
            selfcharge.dem(long_bed(), out=work / f"gil_{i}", quiet=True, max_steps=20000)
            if seen:
                break
    finally:
        stop.set()
        t.join()
    assert seen, "no other Python thread ran while the DEM job ran"


# ------------------------------------------------------------ keyword arguments = CLI flags


HELP_LINE = re.compile(r"^\s+(?:-\w,)?--([A-Za-z][\w-]*)(?: ([A-Z]+)(?::\{[^}]*\})?(?:=(\S+))?)?(?=\s|$)")
SKIP = {"help", "quiet", "out", "config"}


@pytest.mark.parametrize("cmd,func", [("analyze", selfcharge.analyze), ("fit", selfcharge.fit),
                                      ("turing", selfcharge.turing), ("dem", selfcharge.dem),
                                      ("sweep", selfcharge.sweep), ("compare", selfcharge.compare)])
def test_every_flag_is_a_keyword_with_its_default(cmd, func):
    params = inspect.signature(func).parameters
    problems = []
    for line in cli(cmd, "--help").stdout.splitlines():
        m = HELP_LINE.match(line)
        if not m or m.group(1) in SKIP:
            continue
        flag, kind, default = m.groups()
        name = flag.replace("-", "_")
        if name in ("measured", "sim") or (cmd == "fit" and name in ("json", "t_col", "h_col", "h_err_col")):
            continue  # positional in Python / the CLI's CSV and output format
        if name not in params:
            problems.append(f"--{flag} has no keyword {name}")
            continue
        py = params[name].default
        if kind is None:  # a switch
            if py is not False:
                problems.append(f"--{flag} is a switch; {name} defaults to {py!r}")
        elif default is not None:
            try:
                same = float(default) == float(py)
            except (TypeError, ValueError):
                same = str(default) == str(py)
            if not same:
                problems.append(f"--{flag} defaults to {default}; {name} to {py!r}")
    assert problems == []
