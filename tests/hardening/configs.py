"""Configs and physics parameters (docs/hardening.md, group configs): DEM and
sweep TOML files that are missing, empty, JSON, misspelt, mistyped, NaN/Inf
or out of range; Turing flags out of range; sweeps whose grid is empty or
larger than the bound (kMaxSweepPoints = 100000 points); compare inputs
whose units or conventions disagree. Each answer: exit 2, one line naming
the file or flag and the key, nothing left at --out."""
import json
import os

import h5py

from harness import (DEM_TINY, FIT_JSON, SWEEP_TURING_TINY, TURING_TINY, dem_map, expect_error, expect_ok,
                     finish, nobody_out, tmpdir, write)

d = tmpdir()
out = os.path.join(d, "out")
W = [out]


def dem_refuses(label, text, words=(), name=None):
    p = write(os.path.join(d, name or (label.replace(" ", "_").replace("/", "_") + ".toml")), text)
    expect_error("dem config: " + label, ["dem", "--config", p, "--out", out], watch=W,
                 words=[os.path.basename(p), *words])


# --- files
expect_error("dem config: missing file", ["dem", "--config", os.path.join(d, "nope.toml"), "--out", out], watch=W,
             words=["nope.toml"])
locked = write(os.path.join(d, "locked.toml"), DEM_TINY)
os.chmod(locked, 0o000)
expect_error("dem config: unreadable (mode 000, run as nobody)", ["dem", "--config", locked, "--out", nobody_out(d)],
             user="nobody", watch=[nobody_out(d)], words=["locked.toml"])
os.mkdir(os.path.join(d, "cfgdir"))
expect_error("dem config: a directory", ["dem", "--config", os.path.join(d, "cfgdir"), "--out", out], watch=W,
             words=["cfgdir"])
dem_refuses("zero-length file", "", words=["empty"], name="empty.toml")
dem_refuses("a JSON file named .toml", json.dumps({"bed": {"grains": 8}, "run": {"t_end_s": 0.01}}),
            words=["syntax"], name="json.toml")
dem_refuses("binary bytes", "\x00\x01\x02\xff" * 40, name="binary.toml")

# --- keys
dem_refuses("unknown section", DEM_TINY + "[charge]\nchi_e = 1.0\n", words=["charge"])
dem_refuses("unknown key", DEM_TINY.replace("t_end_s = 0.01", "t_end_s = 0.01\nt_final_s = 0.02"),
            words=["t_final_s"])
dem_refuses("a key without its unit suffix", DEM_TINY.replace("t_end_s", "t_end"), words=["t_end"])
dem_refuses("a key in the wrong section", DEM_TINY.replace("[box]\n", "[box]\ngrains = 3\n"), words=["grains"])
dem_refuses("a string where a number belongs", DEM_TINY.replace("grains = 8", 'grains = "eight"'),
            words=["grains"])
dem_refuses("a float where an integer belongs", DEM_TINY.replace("grains = 8", "grains = 8.5"), words=["grains"])
dem_refuses("a number where a boolean belongs", DEM_TINY.replace("[run]\n", "[run]\nsettle = 1\n"),
            words=["settle"])
dem_refuses("a scalar where a vector belongs", DEM_TINY.replace("[run]\n", "[run]\ngravity_m_s2 = -9.81\n"),
            words=["gravity_m_s2"])
dem_refuses("a section that is a value", "box = 3\n" + DEM_TINY.split("[box]")[0], words=["box"])

# --- NaN / Inf and out-of-range physics
for label, old, new, word in [
        ("t_end_s = nan", "t_end_s = 0.01", "t_end_s = nan", "t_end_s"),
        ("t_end_s = inf", "t_end_s = 0.01", "t_end_s = inf", "t_end_s"),
        ("lx_m = -inf", "lx_m = 0.006", "lx_m = -inf", "lx_m"),
        ("grains = 0", "grains = 8", "grains = 0", "grains"),
        ("grains = -5", "grains = 8", "grains = -5", "grains"),
        ("lx_m = 0", "lx_m = 0.006", "lx_m = 0.0", "lx_m"),
        ("t_end_s < 0", "t_end_s = 0.01", "t_end_s = -1.0", "t_end_s"),
        ("checkpoint_interval_s = 0", "checkpoint_interval_s = 0.002", "checkpoint_interval_s = 0.0",
         "checkpoint_interval_s")]:
    dem_refuses(label, DEM_TINY.replace(old, new), words=[word])
for label, extra, word in [
        ("radius_mean_m < 0", "radius_mean_m = -0.00075", "radius_mean_m"),
        ("radius_mean_m = nan", "radius_mean_m = nan", "radius_mean_m"),
        ("radius_sd_rel = 0.9", "radius_sd_rel = 0.9", "radius_sd_rel"),
        ("density_kg_m3 = 0", "density_kg_m3 = 0.0", "density_kg_m3")]:
    dem_refuses(label, DEM_TINY.replace("grains = 8", "grains = 8\n" + extra), words=[word])
for label, extra, word in [
        ("chi_e = 1.5", "[charging]\nchi_e = 1.5\n", "chi_e"),
        ("eta = -0.1", "[charging]\neta = -0.1\n", "eta"),
        ("chi_e = nan", "[charging]\nchi_e = nan\n", "chi_e"),
        ("friction < 0", "[contact]\nfriction = -0.3\n", "friction"),
        ("k_load > k_unload", "[contact]\nk_load_N_m = 1e6\nk_unload_N_m = 1e3\n", "k_unload_N_m"),
        ("tangential_damping_ratio = 2", "[contact]\ntangential_damping_ratio = 2.0\n", "tangential_damping_ratio")]:
    dem_refuses(label, DEM_TINY + extra, words=[word])
dem_refuses("gravity not along z", DEM_TINY.replace("[run]\n", "[run]\ngravity_m_s2 = [1.0, 0.0, -9.81]\n"),
            words=["gravity_m_s2"])
dem_refuses("a grain with radius 0", "[run]\nsettle = false\nt_end_s = 0.001\n[[grain]]\n"
            "position_m = [0.0075, 0.0075, 0.003]\nvelocity_m_s = [0.0, 0.0, 0.0]\nradius_m = 0.0\n",
            words=["radius_m"])
dem_refuses("a grain with a NaN velocity", "[run]\nsettle = false\nt_end_s = 0.001\n[[grain]]\n"
            "position_m = [0.0075, 0.0075, 0.003]\nvelocity_m_s = [nan, 0.0, 0.0]\nradius_m = 0.00075\n",
            words=["velocity"])
dem_refuses("a grain outside the box", "[run]\nsettle = false\nt_end_s = 0.001\n[[grain]]\n"
            "position_m = [0.0075, 0.0075, -0.003]\nvelocity_m_s = [0.0, 0.0, 0.0]\nradius_m = 0.00075\n",
            words=["grain"])
dem_refuses("two grains overlapping", "[run]\nsettle = false\nt_end_s = 0.001\n"
            + "".join("[[grain]]\nposition_m = [0.0075, 0.0075, 0.003]\nvelocity_m_s = [0.0, 0.0, 0.0]\n"
                      "radius_m = 0.00075\n" for _ in range(2)), words=["overlap"])
expect_error("dem --threads -1", ["dem", "--config", write(os.path.join(d, "ok.toml"), DEM_TINY), "--out", out,
                                  "--threads", "-1"], watch=W, words=["--threads"])
expect_error("dem --resume without a checkpoint", ["dem", "--config", os.path.join(d, "ok.toml"), "--out", out,
                                                   "--resume"], watch=W, words=["--resume"])

# --- turing flags
for label, extra, word in [
        ("--A nan", ["--A", "nan"], "--A"), ("--B inf", ["--B", "inf"], "--B"),
        ("--Dp -1e-5", ["--Dp", "-1e-5"], "--Dp"), ("--Dc nan", ["--Dc", "nan"], "--Dc"),
        ("--nx 0", ["--nx", "0"], "nx"), ("--dx 0", ["--dx", "0"], "--dx"),
        ("--t-end -5", ["--t-end", "-5"], "--t-end"), ("--t-end inf", ["--t-end", "inf"], "--t-end"),
        ("--n-out 0", ["--n-out", "0"], "--n-out"),
        ("a grid above 2^26 cells", ["--ny", "10000", "--nz", "1000"], "too large"),
        ("--amplitude 0", ["--amplitude", "0"], "--amplitude"),
        ("--solver rk4", ["--solver", "rk4"], "--solver"),
        ("Euler beyond its stability limit", ["--solver", "euler", "--dt", "1e6"], "--allow-unstable"),
        ("--map-A with N = 0", ["--map", "--map-A", "0:0.001:0"], "--map-A"),
        ("--map-A unordered", ["--map", "--map-A", "0.001:0:5"], "--map-A"),
        ("--snapshots beyond t_end", ["--snapshots", "1e9"], "snapshot")]:
    base = [a for k, a in enumerate(TURING_TINY)  # the tiny grid, less the flags this row sets itself
            if not (a in extra or (k > 0 and TURING_TINY[k - 1] in extra))]
    expect_error("turing " + label, ["turing", "--out", out, *base, *extra], watch=W, words=[word])

# --- sweep configs
def sweep_refuses(label, text, sim="turing", words=()):
    p = write(os.path.join(d, "sweep_" + label.replace(" ", "_").replace("/", "_") + ".toml"), text)
    expect_error("sweep config: " + label, ["sweep", sim, "--config", p, "--out", out], watch=W,
                 words=[os.path.basename(p), *words])


expect_error("sweep config: missing file", ["sweep", "turing", "--config", os.path.join(d, "nope.toml"), "--out", out],
             watch=W, words=["nope.toml"])
sweep_refuses("zero-length file", "", words=["[sweep]"])
sweep_refuses("a JSON file", json.dumps({"sweep": {"A": [0.0], "A_minus_B": [0.0]}}), words=["toml:1"])
sweep_refuses("an empty grid (n = 0)", "[sweep]\nA = { min = 0.0, max = 1.0, n = 0 }\nA_minus_B = [0.0]\n",
              words=["A"])
sweep_refuses("an empty list of values", "[sweep]\nA = []\nA_minus_B = [0.0]\n", words=["A"])
sweep_refuses("a grid above 100000 points",
              "[sweep]\nA = { min = 0.0, max = 1.0, n = 400 }\nA_minus_B = { min = -1.0, max = 0.0, n = 400 }\n",
              words=["100000"])
sweep_refuses("one axis above 100000 values", "[sweep]\nA = { min = 0.0, max = 1.0, n = 200000 }\nA_minus_B = [0.0]\n",
              words=["100000"])
sweep_refuses("NaN on an axis", "[sweep]\nA = [0.0, nan]\nA_minus_B = [0.0]\n", words=["A"])
sweep_refuses("Inf as an axis bound", "[sweep]\nA = { min = 0.0, max = inf, n = 3 }\nA_minus_B = [0.0]\n", words=["A"])
sweep_refuses("a string on an axis", "[sweep]\nA = [\"0.1\"]\nA_minus_B = [0.0]\n", words=["A"])
sweep_refuses("unknown key", SWEEP_TURING_TINY + "Dz = 1e-5\n", words=["Dz"])
sweep_refuses("misspelt axis", SWEEP_TURING_TINY.replace("A_minus_B", "A_minus_b"), words=["A_minus_b"])
sweep_refuses("wrong value type in [turing]", SWEEP_TURING_TINY.replace("nx = 8", "nx = \"8\""), words=["nx"])
sweep_refuses("a negative diffusivity in [turing]", SWEEP_TURING_TINY + "Dp = -1e-5\n", words=["Dp"])
sweep_refuses("a Turing sweep run as dem", SWEEP_TURING_TINY, sim="dem", words=["dem"])
sweep_refuses("DEM chi_e outside [0, 1]", "[sweep]\nchi_e = [0.5, 1.5]\neta = [0.5]\n[dem.bed]\ngrains = 8\n",
              sim="dem", words=["chi_e"])
sweep_refuses("DEM config that sets chi_e itself", "[sweep]\nchi_e = [0.5]\neta = [0.5]\n[dem.charging]\nchi_e = 1.0\n",
              sim="dem", words=["chi_e"])
sweep_refuses("DEM config file missing", "[sweep]\nchi_e = [0.5]\neta = [0.5]\n[dem]\nconfig = \"nowhere.toml\"\n",
              sim="dem", words=["nowhere.toml"])
ok = write(os.path.join(d, "sweep_ok.toml"), SWEEP_TURING_TINY)
for label, extra, word in [("--shard 3/2", ["--shard", "3/2"], "--shard"), ("--shard 1/0", ["--shard", "1/0"], "--shard"),
                           ("--shard x", ["--shard", "x"], "--shard"), ("--threads -2", ["--threads", "-2"], "--threads")]:
    expect_error("sweep " + label, ["sweep", "turing", "--config", ok, "--out", out, *extra], watch=W, words=[word])

# --- compare: inputs that disagree in units or conventions
fit = write(os.path.join(d, "fit.json"), json.dumps(FIT_JSON))
good_map = dem_map(os.path.join(d, "good_map.h5"), units="decades/s")
ln_map = dem_map(os.path.join(d, "ln_map.h5"), units="1/s")
nan_axis = dem_map(os.path.join(d, "nan_axis.h5"))
with h5py.File(nan_axis, "a") as f:
    f["chi_e"][1] = float("nan")
for label, args, words in [
        ("a DEM map whose rate is in 1/s (natural log), not decades/s",
         ["--measured", fit, "--sim", ln_map], ["ln_map.h5", "units"]),
        ("a measurement whose a is in 1/ms",
         ["--measured", write(os.path.join(d, "ms.json"), json.dumps({**FIT_JSON, "a_unit": "1/ms"})),
          "--sim", good_map], ["ms.json", "a_unit"]),
        ("a Turing map with a time scale but no source",
         ["--measured", fit, "--sim", good_map, "--turing-time-scale-s", "2"], ["--time-scale-source"]),
        ("an exponent n = 0", ["--measured", fit, "--sim", good_map, "--exponent-n", "0"], ["--exponent-n"]),
        ("an exponent n = nan", ["--measured", fit, "--sim", good_map, "--exponent-n", "nan"], ["--exponent-n"]),
        ("a measurement with a_per_s = NaN",
         ["--measured", write(os.path.join(d, "nan.json"), '{"a_per_s": NaN, "a_stderr": 0.1}'), "--sim", good_map],
         ["nan.json"]),
        ("a measurement with a negative interval width",
         ["--measured", write(os.path.join(d, "inv.json"), json.dumps({**FIT_JSON, "a_ci95": [1.4, 1.2]})),
          "--sim", good_map], ["inv.json", "a_ci95"]),
        ("a map with NaN on an axis", ["--measured", fit, "--sim", nan_axis], ["nan_axis.h5", "chi_e"])]:
    expect_error("compare: " + label, ["compare", *args, "--out", out], watch=W, words=words)
expect_ok("compare: a map whose rate is in decades/s", ["compare", "--measured", fit, "--sim", good_map, "--out", out])
finish(d)
