"""Shared set-up of the Python-module tests: the CLI binary (SELFCHARGE_BIN),
small inputs made once per session, and the CLI's own runs on them."""
import json
import os
import shutil
import subprocess

import pytest

BIN = os.environ.get("SELFCHARGE_BIN", "selfcharge")

# A 12-grain bed that settles and is kicked for 0.02 s (~9000 steps, < 1 s).
BED_TOML = """
[box]
lx_m = 0.006
ly_m = 0.006
[bed]
grains = 12
[run]
settle_max_s = 0.02
t_end_s = 0.02
[output]
sample_interval_s = 0.001
snapshot_interval_s = 0.01
checkpoint_interval_s = 0.005
"""

SWEEP_TURING_TOML = """
[sweep]
A = { min = 0.0, max = 0.001, n = 2 }
A_minus_B = { min = -0.001, max = 0.0, n = 2 }
[turing]
nx = 6
ny = 6
nz = 4
dx = 1.0
t_end = 2e4
n_out = 50
"""


def cli(*args, check=True):
    """Runs the CLI quietly; returns the CompletedProcess (text)."""
    r = subprocess.run([BIN, "-q", *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"selfcharge {' '.join(map(str, args))} exited {r.returncode}: {r.stderr}")
    return r


def cli_error(*args):
    """The one-line message of a CLI run that must fail with exit 2."""
    r = cli(*args, check=False)
    assert r.returncode == 2, (args, r.returncode, r.stderr)
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("selfcharge: error: ")
    return line[len("selfcharge: error: "):]


def read_json(path):
    with open(path) as f:
        return json.load(f)


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("selfcharge_py")
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def video(work):
    path = work / "v.avi"
    cli("synth", "--out", path, "--format", "mjpg", "--a-per-s", "1.31", "--width", "320", "--height", "240",
        "--seed", "5")
    return path


@pytest.fixture(scope="session")
def analyze_cli(work, video):
    out = work / "analyze_cli"
    cli("analyze", video, "--out", out, "--px-per-mm", "30")
    return out


@pytest.fixture(scope="session")
def bed(work):
    path = work / "bed.toml"
    path.write_text(BED_TOML)
    return path


@pytest.fixture(scope="session")
def sweep_config(work):
    path = work / "sweep_turing.toml"
    path.write_text(SWEEP_TURING_TOML)
    return path


@pytest.fixture(scope="session")
def sweep_cli(work, sweep_config):
    out = work / "sweep_cli"
    cli("sweep", "turing", "--config", sweep_config, "--out", out)
    return out
