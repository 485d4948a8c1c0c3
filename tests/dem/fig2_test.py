"""scripts/plot_fig2.py on a hand-made DEM rate map whose every series and
rate is known: fig2a holds the curves of every run point at the asked chi_e
(one per eta, eta = 0 left out: not run), fig2b those at the asked eta (one
per chi_e), each curve's data exactly the map's log10_q_bar_C row; fig2c
labels every finished cell with its rate and the right word (grows, decays,
neither at two standard errors, not run). Bad inputs exit 2 with one line."""
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

SCRIPT = os.environ["FIG2_SCRIPT"]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def blocks(gp):
    """The data blocks ($q0, $q1, ...) of a gnuplot script as arrays."""
    text = open(gp).read()
    out = {}
    for name, body in re.findall(r"\$(\w+) << EOD\n(.*?)EOD\n", text, re.S):
        out[name] = np.array([[float(v) for v in line.split()] for line in body.strip().splitlines()])
    return text, out


d = tempfile.mkdtemp(prefix="selfcharge_fig2_")
chi = np.array([0.0, 0.3, 0.6, 0.9])
eta = np.array([0.0, 0.5, 1.0])
t = np.arange(50) * 0.01
rate = np.array([[0, 0, 0, 0], [-0.5, 0.02, 2.0, 4.0], [-1.0, 0.01, 3.0, np.nan]])
se = np.array([[0, 0, 0, 0], [0.05, 0.05, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1]])
done = np.array([[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 1, 0]], dtype=np.uint8)
stop = np.array([[5, 5, 5, 5], [4, 4, 2, 2], [3, 4, 2, 0]], dtype=np.uint8)
lq = np.full((3, 4, 50), np.nan)
for iy in range(1, 3):
    for ix in range(4):
        if done[iy, ix]:
            n = 20 + 10 * ix  # runs of different lengths: NaN after the end
            lq[iy, ix, :n] = -14 + rate[iy, ix] * t[:n]
mp = os.path.join(d, "map.h5")
with h5py.File(mp, "w") as f:
    f.attrs["simulator"] = "dem"
    f["chi_e"], f["eta"], f["time_from_first_kick_s"] = chi, eta, t
    f["rate_log10_per_s"], f["rate_log10_stderr_per_s"], f["done"] = rate, se, done
    f["stop_reason"] = stop
    f["stop_reason"].attrs["flag_meanings"] = ("not_finished t_end_s rate_known_growth_then_saturation "
                                               "rate_known_decay rate_known_flat eta_zero_not_run other")
    f["log10_q_bar_C"] = lq
out = os.path.join(d, "figs")
os.makedirs(out)
r = subprocess.run(["/usr/bin/python3", SCRIPT, mp, "--out-dir", out, "--chi-e", "0.6", "--eta", "1"],
                   capture_output=True, text=True)
check(r.returncode == 0, f"plot_fig2 exits 0 ({r.stderr.strip()[-300:]})")
for name in ("fig2a", "fig2b", "fig2c"):
    p = os.path.join(out, name + ".png")
    check(os.path.isfile(p) and open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n", f"{name}.png is a PNG")
# fig2a: chi_e = 0.6 (ix 2), eta = 0.5 and 1.0 (eta = 0 not run).
text, b = blocks(os.path.join(out, "fig2a.gp"))
check(len(b) == 2, f"fig2a: two curves ({len(b)})")
for k, iy in enumerate((1, 2)):
    ok = np.isfinite(lq[iy, 2])
    check(np.allclose(b[f"q{k}"], np.c_[t[ok], lq[iy, 2][ok]], rtol=1e-8, atol=1e-12),
          f"fig2a curve {k}: the map's series at chi_e = 0.6, eta = {eta[iy]}")
check("η = 1: 3 ± 0.1 decades/s" in text and "η = 0.5: 2 ± 0.1 decades/s" in text, "fig2a: keys name eta and rate")
# fig2b: eta = 1 (iy 2): chi_e 0, 0.3, 0.6 finished; 0.9 not finished.
text, b = blocks(os.path.join(out, "fig2b.gp"))
check(len(b) == 3, f"fig2b: three curves, the unfinished point left out ({len(b)})")
for k, ix in enumerate((0, 1, 2)):
    ok = np.isfinite(lq[2, ix])
    check(np.allclose(b[f"q{k}"], np.c_[t[ok], lq[2, ix][ok]], rtol=1e-8, atol=1e-12),
          f"fig2b curve {k}: the map's series at eta = 1, chi_e = {chi[ix]}")
# fig2c: labels.
text = open(os.path.join(out, "fig2c.gp")).read()
labels = re.findall(r'set label "(.*?)" at ([-\d.e]+),([-\d.e]+)', text)
words = {(round(float(x), 6), round(float(y), 6)): l.split("\\n")[-1] for l, x, y in labels}
expect = {}
for iy in range(3):
    for ix in range(4):
        if not done[iy, ix] or not np.isfinite(rate[iy, ix]):
            continue
        v, s = rate[iy, ix], se[iy, ix]
        expect[(chi[ix], eta[iy])] = ("not run: 0" if stop[iy, ix] == 5 else
                                      "grows" if v > 2 * s else "decays" if v < -2 * s else "neither")
check(words == {(round(k[0], 6), round(k[1], 6)): v for k, v in expect.items()},
      f"fig2c: every finished cell labelled with its word ({sorted(words.items())[:4]} ...)")
check('"+3\\ngrows"' in text and '"-1\\ndecays"' in text and '"+0.02\\nneither"' in text,
      "fig2c: labels carry the rates")
# Bad inputs.
tur = os.path.join(d, "turing.h5")
with h5py.File(tur, "w") as f:
    f.attrs["simulator"] = "turing"
old = os.path.join(d, "old.h5")
with h5py.File(mp) as a, h5py.File(old, "w") as f:
    f.attrs["simulator"] = "dem"
    for k in ("chi_e", "eta", "rate_log10_per_s", "rate_log10_stderr_per_s", "done"):
        f[k] = a[k][()]
junk = os.path.join(d, "junk.h5")
open(junk, "w").write("not hdf5")
for args, what in (([os.path.join(d, "none.h5"), "--out-dir", out], "does not exist"),
                   ([junk, "--out-dir", out], "not an HDF5 file"),
                   ([tur, "--out-dir", out], "not a DEM rate map"),
                   ([old, "--out-dir", out], "no log10_q_bar_C"),
                   ([mp, "--out-dir", os.path.join(d, "nodir")], "not a directory")):
    r = subprocess.run(["/usr/bin/python3", SCRIPT, *args], capture_output=True, text=True)
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2 and len(lines) == 1 and what in lines[0], f"{what}: exit 2, one line ({lines})")
import shutil
shutil.rmtree(d, ignore_errors=True)
if failures:
    sys.exit(f"{len(failures)} failed")
