"""scripts/plot_breathing.py on synthetic runs with known series: q̄ and Δz
sines at 10 Hz on linear trends, in antiphase (correlation −1 once both are
detrended) and a quarter period apart (0 over whole periods); the default
window is the second after the first second of agitation; the PNG and its
gnuplot script are written; bad input exits 2 with one line."""
import json
import os
import re
import shutil
import subprocess
import tempfile

import h5py
import numpy as np

from script_checks import check, finish, refused  # tests/dem/script_checks.py

SCRIPT = os.environ["BREATHING_SCRIPT"]


def fake_run(d, phase_shift, detected=True):
    """A run directory: settling to 0.3 s, then 3 s agitated, samples every 1 ms."""
    os.makedirs(d)
    t = np.arange(0.0, 3.3, 1e-3)
    ag = t >= 0.3
    w = 2 * np.pi * 10.0
    q = 60e-12 + 2e-12 * t + 10e-12 * np.sin(w * t)
    dz = 4e-3 - 1e-5 * t + 0.3e-3 * np.sin(w * t + phase_shift)
    with h5py.File(os.path.join(d, "dem.h5"), "w") as h:
        h["/timeseries/time_s"] = t
        h["/timeseries/q_bar_C"] = q
        h["/timeseries/delta_z_m"] = dz
        h["/timeseries/phase"] = ag.astype(np.int32)
    br = {"detected": True, "period_s": 0.1, "relative_amplitude": 0.17} if detected else {"detected": False}
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump({"breathing": br, "settle": {"end_s": 0.3}}, f)


def run(*args):
    return subprocess.run(["/usr/bin/python3", SCRIPT, *args], capture_output=True, text=True)


def reported(out):
    m = re.search(r"window ([-\d.e+]+)-([-\d.e+]+) s, (\d+) samples, correlation\(q_bar, delta_z\) at zero lag "
                  r"([-\d.naninf]+)", out)
    return (float(m.group(1)), float(m.group(2)), int(m.group(3)), float(m.group(4))) if m else None


d = tempfile.mkdtemp(prefix="selfcharge_breathing_")
try:
    anti, quarter, none = (os.path.join(d, n) for n in ("anti", "quarter", "none"))
    fake_run(anti, np.pi)
    fake_run(quarter, np.pi / 2)
    fake_run(none, np.pi, detected=False)
    png = os.path.join(d, "anti.png")
    r = run(anti, "--out", png)
    check(r.returncode == 0, f"antiphase run: exit 0 ({r.stderr.strip()})")
    got = reported(r.stdout)
    check(got is not None, f"reports window, samples and correlation ({r.stdout.strip()})")
    if got:
        t0, t1, n, c = got
        check(abs(t0 - 1.3) < 1.5e-3 and abs(t1 - 2.3) < 1.5e-3,
              f"default window is 1.3-2.3 s, the second after the first second of agitation (got {t0}-{t1})")
        check(n in (1000, 1001), f"1000 samples of 1 ms in it (got {n})")
        check(c < -0.9999, f"antiphase sines on trends: correlation -1 once detrended (got {c})")
    check(os.path.isfile(png) and os.path.getsize(png) > 1000, "the PNG is written")
    gp = open(os.path.join(d, "anti.gp")).read() if os.path.isfile(os.path.join(d, "anti.gp")) else ""
    check("period 100.0 ms" in gp and "relative amplitude 17%" in gp, "the title gives the detected period")
    check(not [f for f in os.listdir(d) if f.startswith("tmp") and f.endswith(".png")], "no temporary PNG left")
    r = run(quarter, "--out", os.path.join(d, "quarter.png"), "--window", "1.0", "2.0")
    got = reported(r.stdout)
    check(r.returncode == 0 and got is not None and abs(got[3]) < 0.01,
          f"a quarter period apart, whole periods: correlation 0 (got {got and got[3]})")
    r = run(none, "--out", os.path.join(d, "none.png"))
    gp = open(os.path.join(d, "none.gp")).read() if os.path.isfile(os.path.join(d, "none.gp")) else ""
    check(r.returncode == 0 and "no breathing detected" in gp, "a run without breathing says so in the title")
    for args, what in (([os.path.join(d, "missing"), "--out", os.path.join(d, "x.png")], "a missing run"),
                       ([anti, "--out", os.path.join(d, "x.png"), "--window", "5", "6"], "a window outside the run"),
                       ([anti, "--out", os.path.join(d, "x.png"), "--window", "2", "1"], "a reversed window"),
                       ([anti, "--out", os.path.join(d, "no", "x.png")], "an output directory that does not exist")):
        refused(run(*args), what)
finally:
    shutil.rmtree(d, ignore_errors=True)
finish()
