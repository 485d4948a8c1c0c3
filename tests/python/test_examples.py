"""The scripts in examples/ run as a user would run them (docs/python.md)."""
import os
import subprocess
import sys

from conftest import cli

SRC = os.environ.get("SELFCHARGE_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))


def run_example(name, *args, cwd):
    r = subprocess.run([sys.executable, os.path.join(SRC, "examples", name), *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_analyze_videos(tmp_path):
    videos = tmp_path / "videos"
    videos.mkdir()
    for i, a in enumerate([1.0, 1.6]):
        cli("synth", "--out", videos / f"run{i}.avi", "--format", "mjpg", "--a-per-s", a, "--width", "320",
            "--height", "240", "--seed", 10 + i)
    out = run_example("analyze_videos.py", videos, "--px-per-mm", "30", "--plot", "a.png", cwd=tmp_path)
    assert "run0.avi" in out and "run1.avi" in out
    assert (tmp_path / "a.png").stat().st_size > 0


def test_sweep_map(tmp_path):
    out = run_example("sweep_map.py", os.path.join(SRC, "sample_data", "sweep_dem.toml"), "--out", "sw",
                      "--plot", "map.png", cwd=tmp_path)
    assert "4/4 points done" in out
    assert (tmp_path / "map.png").stat().st_size > 0
