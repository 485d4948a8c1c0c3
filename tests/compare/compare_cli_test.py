"""End-to-end tests of `selfcharge sweep` and `selfcharge compare` through the
binary. References are independent of the code under test: hand-made maps
written here with h5py and their consistent regions computed here from the
stated conventions; serial runs as the reference of MPI runs; uninterrupted
runs as the reference of interrupted ones.

usage: compare_cli_test.py GROUP   (SELFCHARGE_BIN, SELFCHARGE_SOURCE set by ctest)
"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

BIN = os.environ.get("SELFCHARGE_BIN", "build/bin/selfcharge")
SRC = os.environ.get("SELFCHARGE_SOURCE", ".")
LN10 = math.log(10.0)
MPI_ENV = {
    "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    # A container without network: shared memory between the ranks only.
    "OMPI_MCA_btl": "self,vader", "OMPI_MCA_btl_vader_single_copy_mechanism": "none",
    "OMPI_MCA_rmaps_base_oversubscribe": "1", "OMPI_MCA_oob_tcp_if_include": "lo",
}


def run(args, expect=0, env=None):
    e = dict(os.environ)
    if env:
        e.update(env)
    p = subprocess.run(args, capture_output=True, text=True, env=e, timeout=900)
    if p.returncode != expect:
        sys.exit(f"FAIL {' '.join(args)}: exit {p.returncode} (expected {expect})\n{p.stdout}\n{p.stderr}")
    return p


def check(cond, what):
    if not cond:
        sys.exit("FAIL " + what)
    print("ok  " + what)


def write_dem_map(path, chi, eta, rate, se, done=None):
    with h5py.File(path, "w") as f:
        f["chi_e"] = chi
        f["eta"] = eta
        f["rate_log10_per_s"] = rate
        f["rate_log10_stderr_per_s"] = se
        f["done"] = np.ones_like(rate, dtype=np.uint8) if done is None else done
        f.attrs["bed"] = "hand-made test map"


def expected_points(chi, eta, rate, se, lo, hi, n=2.0, z=1.96, done=None):
    """Points whose rate ± z·se overlaps [lo, hi]/(n ln 10) (the stated conventions)."""
    tlo, thi = lo / (n * LN10), hi / (n * LN10)
    pts = set()
    for j, e in enumerate(eta):
        for i, c in enumerate(chi):
            r = rate[j, i]
            if done is not None and not done[j, i]:
                continue
            if np.isfinite(r) and r + z * se[j, i] >= tlo and r - z * se[j, i] <= thi:
                pts.add((float(c), float(e)))
    return pts


def fake_analyze(d, a, lo, hi, se, levels=None):
    os.makedirs(d, exist_ok=True)
    t = np.arange(0.1, 4.0, 0.2)
    h = 1.0 + 2.0 * np.exp(-a * t)
    s = {"frames": 440, "fps": 110.0, "window_s": 0.2, "plate_row": 400.0,
         "level": {"value": 110.0, "mode": "auto"},
         "heights": {"t_s": t.tolist(), "h": h.tolist(), "h_stderr": [0.01] * len(t), "unit": "mm"},
         "fit": {"converged": True, "a_per_s": a, "a_stderr": se, "a_ci95": [lo, hi], "h0": 1.0, "h1": 2.0,
                 "r2": 0.998, "warnings": []}}
    if levels:
        s["level_sensitivity"] = levels
    json.dump(s, open(os.path.join(d, "summary.json"), "w"))


def group_handmade_map(tmp):
    chi = np.linspace(0, 1, 5)
    eta = np.linspace(0, 1, 5)
    rate = 0.6 * np.outer(eta, chi)          # [eta][chi], decades/s
    se = np.full_like(rate, 0.005)
    rate[0, 4] = np.nan                       # a point without a rate
    done = np.ones_like(rate, dtype=np.uint8)
    done[4, 0] = 0                            # a point not computed
    dem = os.path.join(tmp, "dem_map.h5")
    write_dem_map(dem, chi, eta, rate, se, done)
    # A Turing map as `turing --map` writes it (dispersion rates, no done).
    A = np.linspace(0, 0.001, 4)
    AmB = np.linspace(-0.001, 0, 3)
    tr = np.outer(np.ones(3), A) * 100.0      # decades per model time unit
    onset = (np.outer(np.ones(3), A) > 0).astype(np.uint8)
    tur = os.path.join(tmp, "turing_map.h5")
    with h5py.File(tur, "w") as f:
        f["A"] = A
        f["A_minus_B"] = AmB
        f["rate_dispersion_log10_per_unit"] = tr
        f["onset"] = onset
    # Primary: an analyze-like directory (taped plate, with a level
    # sensitivity whose last level flips the DEM judgement); second: a fit JSON.
    taped = os.path.join(tmp, "taped")
    fake_analyze(taped, 1.40, 1.34, 1.46, 0.03,
                 {"levels": [100, 110, 120], "a_per_s": [1.0, 1.40, 2.5], "a_stderr": [0.03, 0.03, 0.03],
                  "consistent": False})
    bare = os.path.join(tmp, "bare.json")
    json.dump({"converged": True, "a_per_s": 1.31, "a_stderr": 0.03, "a_ci95": [1.25, 1.37]}, open(bare, "w"))
    # Seconds per model time unit that put the taped measurement on the
    # third A column (rate 100·A[2] decades per unit).
    tau = (100.0 * A[2]) / (1.40 / (2 * LN10))
    out = os.path.join(tmp, "cmp")
    run([BIN, "-q", "compare", "--measured", "taped plate=" + taped, "--measured", "bare plate=" + bare,
         "--sim", dem, "--sim", tur, "--out", out, "--turing-time-scale-s", repr(tau),
         "--time-scale-source", "test: chosen to put the measurement on the third A column"])
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["measured"]["a_per_s"] == 1.40 and s["measured"]["a_ci95"] == [1.34, 1.46], "measured a and interval")
    c = s["conventions"]
    check(c["exponent_n"] == 2 and abs(c["time_scale"]["turing_s_per_model_time_unit"] - tau) < 1e-12,
          "conventions: n = 2 and the time scale")
    m0 = s["maps"][0]
    exp = expected_points(chi, eta, rate, se, 1.34, 1.46, done=done)
    got = {tuple(p) for p in m0["consistent"]["region"]["points"]}
    check(m0["consistent"]["any"] and got == exp and len(exp) == 2,
          f"DEM consistent region is the hand-computed one {sorted(exp)} (got {sorted(got)})")
    check(m0["level_flip"]["flips"] is True, "a gray level within the sensitivity range flips the DEM judgement")
    bare_region = {tuple(p) for p in m0["by_measurement"][1]["region"]["points"]}
    check(bare_region == expected_points(chi, eta, rate, se, 1.25, 1.37, done=done),
          "the second measurement has its own region")
    check(s["differences"][0]["differ"] is True and abs(s["differences"][0]["z_score"] + 0.09 / (0.03 * 2 ** 0.5)) < 1e-9,
          "taped vs bare: differ at 2.12 sigma")
    m1 = s["maps"][1]
    # Turing: the measurement is 100·A[2] dec/unit, band ±(0.06/(2 ln10))·tau; no stderr.
    tlo, thi = 1.34 / (2 * LN10) * tau, 1.46 / (2 * LN10) * tau
    exp_t = {(float(a), float(d)) for j, d in enumerate(AmB) for i, a in enumerate(A) if tlo <= tr[j, i] <= thi}
    got_t = {tuple(p) for p in m1["consistent"]["region"]["points"]}
    check(m1["mode"] == "rate" and got_t == exp_t and len(exp_t) == 3, f"Turing region with a time scale {sorted(exp_t)} (got {sorted(got_t)})")
    # Without a time scale: onset side.
    out2 = os.path.join(tmp, "cmp2")
    run([BIN, "-q", "compare", "--measured", bare, "--sim", tur, "--out", out2])
    s2 = json.load(open(os.path.join(out2, "summary.json")))
    check(s2["maps"][0]["mode"] == "onset_side" and s2["maps"][0]["consistent"]["region"]["count"] == int(onset.sum()),
          "Turing without a time scale: the growing side of the onset")
    check(s2["conventions"]["time_scale"]["turing_s_per_model_time_unit"] is None, "no time scale recorded as null")
    html = open(os.path.join(out, "report.html")).read()
    check("http://" not in html and "https://" not in html and html.count("data:image/png;base64,") >= 4,
          "report.html is self-contained (figures as data URIs)")
    md = open(os.path.join(out, "report.md")).read()
    check("a_h = n * a_q" in md and "flips" in md and "not the experiment" in md, "report.md states conventions, flip, beds")
    # An existing report is not overwritten without --force.
    p = run([BIN, "compare", "--measured", bare, "--sim", tur, "--out", out2], expect=2)
    check("--force" in p.stderr, "refuses to overwrite without --force")


def group_bad_inputs(tmp):
    bare = os.path.join(tmp, "bare.json")
    json.dump({"converged": True, "a_per_s": 1.31, "a_stderr": 0.03, "a_ci95": [1.25, 1.37]}, open(bare, "w"))
    empty = os.path.join(tmp, "empty.h5")
    with h5py.File(empty, "w") as f:
        f["foo"] = [1.0]
    nota = os.path.join(tmp, "notameasurement.json")
    json.dump({"frames": 3}, open(nota, "w"))
    good = os.path.join(tmp, "good.h5")
    write_dem_map(good, np.array([0.0, 1.0]), np.array([0.5]), np.array([[0.1, 0.2]]), np.zeros((1, 2)))

    def refuses(args, what):
        out = os.path.join(tmp, "o_" + str(abs(hash(what))))
        p = run([BIN] + [a.replace("OUT", out) for a in args], expect=2)
        lines = p.stderr.strip().splitlines()
        check(len(lines) == 1 and lines[0].startswith("selfcharge: error:") and not os.path.exists(out),
              f"{what}: exit 2, one line, nothing written ({lines[-1] if lines else ''})")

    refuses(["compare", "--measured", bare, "--sim", os.path.join(tmp, "missing.h5"), "--out", "OUT"], "missing map")
    refuses(["compare", "--measured", bare, "--sim", empty, "--out", "OUT"], "map without rate datasets")
    refuses(["compare", "--measured", bare, "--sim", bare, "--out", "OUT"], "map that is not HDF5")
    refuses(["compare", "--measured", nota, "--sim", good, "--out", "OUT"], "measured file neither analyze nor fit")
    refuses(["compare", "--measured", tmp, "--sim", good, "--out", "OUT"], "measured directory without summary.json")
    refuses(["compare", "--measured", bare, "--sim", good, "--out", "OUT", "--exponent-n", "0"], "exponent 0")
    refuses(["compare", "--measured", bare, "--sim", good, "--out", "OUT", "--turing-time-scale-s", "2"],
            "time scale without its source")
    cfgs = {
        "unknown key": "[sweep]\nA = [0.0]\nA_minus_B = [0.0]\nfoo = 1\n",
        "unknown table": "[sweep]\nA = [0.0]\nA_minus_B = [0.0]\n[dem]\n",
        "empty grid": "[sweep]\nA = { min = 0.0, max = 1.0, n = 0 }\nA_minus_B = [0.0]\n",
        "huge grid": "[sweep]\nA = { min = 0.0, max = 1.0, n = 400 }\nA_minus_B = { min = -1.0, max = 0.0, n = 400 }\n",
        "unsorted axis": "[sweep]\nA = [0.2, 0.1]\nA_minus_B = [0.0]\n",
    }
    for what, text in cfgs.items():
        f = os.path.join(tmp, what.replace(" ", "_") + ".toml")
        open(f, "w").write(text)
        refuses(["sweep", "turing", "--config", f, "--out", "OUT"], "sweep config: " + what)
    ok = os.path.join(tmp, "ok.toml")
    open(ok, "w").write("[sweep]\nA = [0.0]\nA_minus_B = [0.0]\n")
    refuses(["sweep", "turing", "--config", ok, "--out", "OUT", "--shard", "2/2"], "shard index out of range")
    refuses(["sweep", "granular", "--config", ok, "--out", "OUT"], "unknown simulator")


def turing_cfg(tmp, n=3):
    f = os.path.join(tmp, "sweep_turing_small.toml")
    open(f, "w").write(
        f"[sweep]\nA = {{ min = 0.0, max = 0.001, n = {n} }}\nA_minus_B = {{ min = -0.001, max = 0.0, n = {n} }}\n"
        "seed_stride = 1\n[turing]\nnx = 8\nny = 8\nnz = 4\nt_end = 5e4\nn_out = 100\n")
    return f


def dem_cfg(tmp):
    f = os.path.join(tmp, "sweep_dem_tiny.toml")
    open(f, "w").write(
        "[sweep]\nchi_e = [0.5, 1.0]\neta = [0.5, 1.0]\nseed_stride = 1\n"
        "[dem.box]\nlx_m = 0.006\nly_m = 0.006\n[dem.bed]\ngrains = 8\n"
        "[dem.run]\nsettle_max_s = 0.01\nt_end_s = 0.01\n"
        "[dem.output]\nsample_interval_s = 0.001\nsnapshot_interval_s = 0.005\ncheckpoint_interval_s = 0.002\n")
    return f


def same_maps(a, b):
    with h5py.File(a) as fa, h5py.File(b) as fb:
        if set(fa.keys()) != set(fb.keys()):
            return False
        return all(np.array_equal(fa[k][()], fb[k][()], equal_nan=True) for k in fa)


def final_grains(d, n):
    return [json.load(open(os.path.join(d, "points", f"p{i:05d}", "summary.json")))["final_grains"] for i in range(n)]


def group_calibrate_recovers_a_known_time_scale(tmp):
    # A DEM map made from a Turing map with a known tau (seconds per model
    # time unit) under the paper's correspondence A = 5e-4 chi_e,
    # A - B = -1.1e-3 + 1e-3 eta, with noise of its stated stderr: `compare
    # --calibrate-on` recovers tau within its interval, chi2/dof near 1, and a
    # saved calibration.json is taken back by --turing-time-scale-from.
    tau = 2.0e-4
    A = 5e-4 * np.linspace(0, 1, 6)
    AmB = -1.1e-3 + 1e-3 * np.linspace(0, 1, 6)
    tr = np.add.outer(40.0 * (AmB + 1.1e-3), 60.0 * A) + 0.01   # decades per unit, [AmB][A], bilinear
    tur = os.path.join(tmp, "turing_map.h5")
    with h5py.File(tur, "w") as f:
        f["A"] = A
        f["A_minus_B"] = AmB
        f["rate_dispersion_log10_per_unit"] = tr
        f["onset"] = (tr > 0).astype(np.uint8)
    chi = np.linspace(0, 1, 6)
    eta = np.linspace(0, 1, 6)
    rng = np.random.default_rng(3)
    truth = tr / tau
    se = np.full_like(truth, 0.02 * truth.mean())
    rate = truth + se * rng.standard_normal(truth.shape)
    dem = os.path.join(tmp, "dem_map.h5")
    write_dem_map(dem, chi, eta, rate, se, np.ones_like(rate, dtype=np.uint8))
    bare = os.path.join(tmp, "bare.json")
    json.dump({"converged": True, "a_per_s": 1.31, "a_stderr": 0.03, "a_ci95": [1.25, 1.37]}, open(bare, "w"))
    out = os.path.join(tmp, "cal")
    run([BIN, "-q", "compare", "--measured", bare, "--sim", tur, "--calibrate-on", dem, "--out", out])
    c = json.load(open(os.path.join(out, "calibration.json")))
    est, err = c["tau_s"], c["tau_stderr_s"]
    print(f"     tau {est:.5g} +- {err:.2g} (truth {tau}), chi2/dof {c['chi2_per_dof']:.3g}, "
          f"held-out rms z {c['held_out']['rms_z']:.3g}")
    check(est is not None and abs(est - tau) < 3 * err and err < 0.05 * tau, "tau recovered within 3 stderr (and to 5%)")
    check(0.4 < c["chi2_per_dof"] < 2.0, "chi2/dof near 1 for noise of the stated size")
    check(0.5 < c["held_out"]["rms_z"] < 2.0, "the leave-one-out predictions err by their stated errors")
    out2 = os.path.join(tmp, "reuse")
    run([BIN, "-q", "compare", "--measured", bare, "--sim", tur, "--turing-time-scale-from",
         os.path.join(out, "calibration.json"), "--out", out2])
    s = json.load(open(os.path.join(out2, "summary.json")))
    check(abs(s["conventions"]["time_scale"]["turing_s_per_model_time_unit"] - est) < 1e-15 * est,
          "--turing-time-scale-from takes the calibrated tau")


def group_sweep_dem_eta_zero_needs_no_run(tmp):
    # At eta = 0 no charge can change: the point is finished without a run,
    # its rate 0 exactly, and the merged map says so; the eta > 0 point runs.
    f = os.path.join(tmp, "sweep_eta0.toml")
    open(f, "w").write(
        "[sweep]\nchi_e = [0.5]\neta = [0.0, 0.5]\nseed_stride = 1\n"
        "[dem.box]\nlx_m = 0.006\nly_m = 0.006\n[dem.bed]\ngrains = 8\n"
        "[dem.run]\nsettle_max_s = 0.01\nt_end_s = 0.01\n")
    out = os.path.join(tmp, "eta0")
    run([BIN, "-q", "sweep", "dem", "--config", f, "--out", out])
    p0, p1 = (os.path.join(out, "points", f"p{i:05d}") for i in (0, 1))
    s0 = json.load(open(os.path.join(p0, "summary.json")))
    check(s0["rate_log10_per_s"] == 0.0 and s0["stopped_because"] == "eta = 0: not run"
          and not os.path.exists(os.path.join(p0, "dem.h5")), "the eta = 0 point is finished without a run, rate 0")
    check(os.path.exists(os.path.join(p1, "dem.h5")), "the eta = 0.5 point ran")
    notes = json.load(open(os.path.join(out, "summary.json")))["notes"]
    check(any("eta = 0 were not run" in n for n in notes), f"the map's notes say so ({notes})")
    with h5py.File(os.path.join(out, "rate_map.h5")) as m:
        check(m["rate_log10_per_s"][0, 0] == 0.0 and m["done"][0, 0] == 1, "the map holds the exact 0 as done")


def group_sweep_dem_shares_one_settled_bed(tmp):
    # [sweep] bed = "shared" (the default): one settled bed for every point,
    # each point's charges from its own seed; a point equals, bit for bit, a
    # plain run that settles the same bed itself (run.seed = the sweep's seed,
    # charging.initial_charge_seed = the point's); "per_point": own beds.
    base = ("[sweep]\nchi_e = [0.5, 1.0]\neta = [0.5]\nseed = 1\nseed_stride = 1\n{bed}"
            "[dem.box]\nlx_m = 0.006\nly_m = 0.006\n[dem.bed]\ngrains = 10\n"
            "[dem.run]\nsettle_max_s = 0.01\nt_end_s = 0.02\n")
    f = os.path.join(tmp, "shared.toml")
    open(f, "w").write(base.format(bed=""))
    out = os.path.join(tmp, "shared")
    run([BIN, "-q", "sweep", "dem", "--config", f, "--out", out])
    bed = os.path.join(out, "settled", "bed.h5")
    info = json.load(open(os.path.join(out, "settled", "settled.json")))
    check(os.path.exists(bed) and info["seed"] == 1 and info["grains"] == 10, f"the sweep settled one bed ({info})")
    with h5py.File(os.path.join(out, "points", "p00000", "dem.h5")) as a, \
            h5py.File(os.path.join(out, "points", "p00001", "dem.h5")) as b:
        same_bed = np.array_equal(a["/particles/all/position/value"][0], b["/particles/all/position/value"][0])
        diff_q = not np.array_equal(a["/particles/all/charge/value"][0], b["/particles/all/charge/value"][0])
    check(same_bed and diff_q, "both points start from the same settled positions with their own charges")
    plain = os.path.join(tmp, "plain.toml")
    open(plain, "w").write("[box]\nlx_m = 0.006\nly_m = 0.006\n[bed]\ngrains = 10\n"
                           "[run]\nsettle_max_s = 0.01\nt_end_s = 0.02\nseed = 1\n"
                           "[charging]\nchi_e = 1.0\neta = 0.5\ninitial_charge_seed = 2\n")
    run([BIN, "-q", "dem", "--config", plain, "--out", os.path.join(tmp, "plain")])
    sp = json.load(open(os.path.join(out, "points", "p00001", "summary.json")))
    sq = json.load(open(os.path.join(tmp, "plain", "summary.json")))
    check(sp["final_grains"] == sq["final_grains"] and sp["first_touches"] == sq["first_touches"]
          and sp["steps"] == sq["steps"], "a point from the shared bed equals a run that settled it itself, bit for bit")
    before = os.stat(bed).st_mtime_ns
    run([BIN, "-q", "sweep", "dem", "--config", f, "--out", out])
    check(os.stat(bed).st_mtime_ns == before, "a rerun finds the settled bed and does not settle again")
    g = os.path.join(tmp, "per_point.toml")
    open(g, "w").write(base.format(bed='bed = "per_point"\n'))
    out2 = os.path.join(tmp, "per_point")
    run([BIN, "-q", "sweep", "dem", "--config", g, "--out", out2])
    with h5py.File(os.path.join(out2, "points", "p00000", "dem.h5")) as a, \
            h5py.File(os.path.join(out2, "points", "p00001", "dem.h5")) as b:
        own = not np.array_equal(a["/particles/all/radius"][()], b["/particles/all/radius"][()])
    check(own and not os.path.exists(os.path.join(out2, "settled")), "bed = \"per_point\": each point its own bed")


def group_sweep_mpi_equals_serial(tmp):
    for sim, cfg, n in (("turing", turing_cfg(tmp), 9), ("dem", dem_cfg(tmp), 4)):
        t0 = time.time()
        run([BIN, "-q", "sweep", sim, "--config", cfg, "--out", os.path.join(tmp, sim + "_serial")])
        t1 = time.time()
        run(["mpirun", "-n", "2", "--allow-run-as-root", "--oversubscribe", BIN, "-q", "sweep", sim, "--config", cfg,
             "--out", os.path.join(tmp, sim + "_mpi")], env=MPI_ENV)
        t2 = time.time()
        print(f"     {sim}: {n} points serial {t1 - t0:.2f} s, mpirun -n 2 {t2 - t1:.2f} s")
        s = json.load(open(os.path.join(tmp, sim + "_mpi", "summary.json")))
        check(s["ranks"] == 2 and s["points_done"] == n, f"{sim}: mpirun ran 2 ranks, all {n} points")
        check(same_maps(os.path.join(tmp, sim + "_serial", "rate_map.h5"), os.path.join(tmp, sim + "_mpi", "rate_map.h5")),
              f"{sim}: the mpirun map equals the serial map exactly")
        if sim == "dem":
            check(final_grains(os.path.join(tmp, "dem_serial"), n) == final_grains(os.path.join(tmp, "dem_mpi"), n),
                  "dem: every point's final grains are bit-identical under mpirun")
        with h5py.File(os.path.join(tmp, sim + "_serial", "rate_map.h5")) as f:
            x = "chi_e" if sim == "dem" else "A"
            check(f["done"].dims[1][0].name.endswith(x), f"{sim}: rate_map.h5 has the {x} dimension scale")
    # xarray (h5netcdf) selects by the parameter coordinates.
    import xarray as xr
    ds = xr.open_dataset(os.path.join(tmp, "turing_serial", "rate_map.h5"), engine="h5netcdf", phony_dims="access")
    with h5py.File(os.path.join(tmp, "turing_serial", "rate_map.h5")) as f:
        want = f["rate_dispersion_ln_per_unit"][2, 1]
    got = float(ds["rate_dispersion_ln_per_unit"].sel(A=0.0005, A_minus_B=0.0, method="nearest"))
    check(got == want and ds["rate_fit_log10_per_unit"].dims == ("A_minus_B", "A"),
          "xarray selects the Turing map by A and A - B")
    ds = xr.open_dataset(os.path.join(tmp, "dem_serial", "rate_map.h5"), engine="h5netcdf", phony_dims="access")
    check(ds["rate_log10_per_s"].dims == ("eta", "chi_e") and int(ds["done"].sel(chi_e=1.0, eta=0.5)) == 1,
          "xarray selects the DEM map by chi_e and eta")
    # Shards of a job array, then a merge, give the same map too.
    cfg = turing_cfg(tmp)
    out = os.path.join(tmp, "turing_shards")
    for i in range(3):
        run([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", out, "--shard", f"{i}/3"])
    run([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", out, "--merge-only"])
    check(same_maps(os.path.join(tmp, "turing_serial", "rate_map.h5"), os.path.join(out, "rate_map.h5")),
          "turing: three shards + merge give the serial map")


def point_mtimes(d):
    r = {}
    for p in sorted(os.listdir(os.path.join(d, "points"))):
        s = os.path.join(d, "points", p, "summary.json")
        if os.path.exists(s):
            r[p] = os.stat(s).st_mtime_ns
    return r


def group_sweep_rerun_completes_missing(tmp):
    cfg = turing_cfg(tmp)
    ref = os.path.join(tmp, "ref")
    run([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", ref])
    # 1. Stopped after 4 points, rerun: only the other 5 run.
    out = os.path.join(tmp, "stopped")
    run([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", out, "--max-points", "4"])
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["points_done"] == 4, "stopped sweep: 4 of 9 points done, map merged with the rest missing")
    before = point_mtimes(out)
    run([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", out])
    s = json.load(open(os.path.join(out, "summary.json")))
    after = point_mtimes(out)
    check(s["computed_now"] == 5 and s["points_done"] == 9 and all(after[p] == t for p, t in before.items()),
          "rerun computed only the 5 missing points and left the finished ones untouched")
    check(same_maps(os.path.join(ref, "rate_map.h5"), os.path.join(out, "rate_map.h5")), "completed map equals the uninterrupted one")
    # 2. Killed by a signal in the middle, rerun: only the missing ones.
    out = os.path.join(tmp, "killed")
    p = subprocess.Popen([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", out])
    deadline = time.time() + 300
    while time.time() < deadline and (not os.path.isdir(os.path.join(out, "points")) or len(point_mtimes(out)) < 2):
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    done_at_kill = len(point_mtimes(out))
    run([BIN, "-q", "sweep", "turing", "--config", cfg, "--out", out])
    s = json.load(open(os.path.join(out, "summary.json")))
    check(done_at_kill < 9 and s["computed_now"] == 9 - done_at_kill and s["points_done"] == 9,
          f"killed after {done_at_kill} points: the rerun computed the other {9 - done_at_kill}")
    check(same_maps(os.path.join(ref, "rate_map.h5"), os.path.join(out, "rate_map.h5")), "killed + rerun map equals the uninterrupted one")
    # 3. DEM points stopped mid-run resume from their own checkpoints.
    cfg = dem_cfg(tmp)
    dref = os.path.join(tmp, "dem_ref")
    run([BIN, "-q", "sweep", "dem", "--config", cfg, "--out", dref])
    out = os.path.join(tmp, "dem_stopped")
    run([BIN, "-q", "sweep", "dem", "--config", cfg, "--out", out, "--point-max-steps", "1500"])
    s = json.load(open(os.path.join(out, "summary.json")))
    ck = all(os.path.exists(os.path.join(out, "points", f"p{i:05d}", "checkpoint.h5")) for i in range(4))
    check(s["points_done"] == 0 and ck, "DEM points stopped mid-run: none done, each has its checkpoint")
    run([BIN, "-q", "sweep", "dem", "--config", cfg, "--out", out])
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["points_done"] == 4 and final_grains(out, 4) == final_grains(dref, 4),
          "resumed DEM points end bit-identical to uninterrupted ones")
    # A different config in the same DIR is refused without --force.
    other = os.path.join(tmp, "other.toml")
    open(other, "w").write(open(cfg).read().replace("grains = 8", "grains = 6"))
    run([BIN, "-q", "sweep", "dem", "--config", other, "--out", out], expect=2)
    print("ok  a different config in the same DIR is refused without --force")


def group_sweep_takes_committed_points(tmp):
    # A map made in pieces: two finished points of a whole sweep are kept the
    # way a repository keeps them (sweep.json and points/pXXXXX/summary.json,
    # nothing else); a new sweep with --points-from takes them without a run,
    # runs the other two, and its map equals the whole sweep's. The map's
    # record beyond the rate (touch decomposition, R_cg, stop reason, coarse
    # log10 q-bar) equals each point's summary.json.
    cfg = dem_cfg(tmp)
    whole = os.path.join(tmp, "whole")
    run([BIN, "-q", "sweep", "dem", "--config", cfg, "--out", whole])
    kept = os.path.join(tmp, "kept")
    os.makedirs(os.path.join(kept, "points"))
    shutil.copy(os.path.join(whole, "sweep.json"), kept)
    for p in ("p00000", "p00003"):
        os.makedirs(os.path.join(kept, "points", p))
        shutil.copy(os.path.join(whole, "points", p, "summary.json"), os.path.join(kept, "points", p))
    out = os.path.join(tmp, "pieces")
    r = run([BIN, "sweep", "dem", "--config", cfg, "--out", out, "--points-from", kept])
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["computed_now"] == 2, f"two points run, two taken ({s['computed_now']} run)")
    check("2 finished points taken from" in r.stderr, "the log says which points were taken")
    check(not os.path.exists(os.path.join(out, "points", "p00000", "dem.h5")) and
          os.path.exists(os.path.join(out, "points", "p00001", "dem.h5")), "taken points were not run")
    check(same_maps(os.path.join(whole, "rate_map.h5"), os.path.join(out, "rate_map.h5")),
          "the map from pieces equals the whole sweep's, every dataset")
    with h5py.File(os.path.join(whole, "rate_map.h5")) as m:
        meanings = m["stop_reason"].attrs["flag_meanings"].split()
        chi, eta = m["chi_e"][()], m["eta"][()]
        for i in range(4):
            ps = json.load(open(os.path.join(whole, "points", f"p{i:05d}", "summary.json")))
            iy, ix = divmod(i, len(chi))
            check(ps["charging"]["chi_e"] == chi[ix] and ps["charging"]["eta"] == eta[iy], f"p{i:05d} at its (chi_e, eta)")
            check(m["touches_per_grain_per_s"][iy, ix] == ps["touches_per_grain_per_s"] and
                  m["r_cg_bed_final"][iy, ix] == ps["r_cg"]["bed_final"] and
                  m["q_bar_final_C"][iy, ix] == ps["q_bar_final_C"], f"p{i:05d}: the record equals its summary")
            check(meanings[m["stop_reason"][iy, ix]] == ps["stopped_because"].replace(": ", "_").replace(" ", "_"),
                  f"p{i:05d}: stop reason {meanings[m['stop_reason'][iy, ix]]}")
            c = ps["q_bar_coarse"]
            q = m["log10_q_bar_C"][iy, ix, :]
            k = np.rint(np.array(c["t_from_first_kick_s"]) / c["interval_s"]).astype(int)
            check(np.array_equal(q[k], np.array(c["log10_q_bar_C"], dtype=float), equal_nan=True) and
                  np.isnan(np.delete(q, k)).all(), f"p{i:05d}: its coarse log10 q-bar ({len(k)} rows) and only it")
        t = m["time_from_first_kick_s"][()]
        check(np.allclose(np.diff(t), c["interval_s"]), "the coarse clock is the points' interval")
    # Bad sources: another config's points, a directory without sweep.json, a file.
    other = os.path.join(tmp, "other.toml")
    open(other, "w").write(open(cfg).read().replace("t_end_s = 0.01", "t_end_s = 0.011"))
    for src, what in ((kept, "another sweep config"), (os.path.join(kept, "points"), "no sweep.json"),
                      (cfg, "not a directory")):
        r = run([BIN, "sweep", "dem", "--config", other if what == "another sweep config" else cfg, "--out",
                 os.path.join(tmp, "bad_" + what.replace(" ", "_")), "--points-from", src], expect=2)
        line = r.stderr.strip()
        check(len(line.splitlines()) == 1 and what in line and "--points-from" in line, f"--points-from {what}: {line}")


def group_compare_without_sim_uses_the_shipped_map(tmp):
    # No --sim: compare takes the DEM map shipped with selfcharge, from
    # $SELFCHARGE_DATA_DIR/maps/, else from PREFIX/share/selfcharge/sample_data/maps/
    # beside an installed program; the report and summary name it, and the
    # judgement equals the same map given with --sim. None found: exit 2.
    chi = np.linspace(0, 1, 3)
    eta = np.linspace(0, 1, 3)
    rate = 0.6 * np.outer(eta, chi)
    se = np.full_like(rate, 0.005)
    data = os.path.join(tmp, "data")
    os.makedirs(os.path.join(data, "maps"))
    shipped = os.path.join(data, "maps", "dem_paper_map.h5")
    write_dem_map(shipped, chi, eta, rate, se)
    meas = os.path.join(tmp, "meas")
    fake_analyze(meas, 1.31, 1.25, 1.37, 0.03)
    run([BIN, "-q", "compare", "--measured", meas, "--out", os.path.join(tmp, "implicit")],
        env={"SELFCHARGE_DATA_DIR": data})
    run([BIN, "-q", "compare", "--measured", meas, "--sim", shipped, "--out", os.path.join(tmp, "explicit")])
    si = json.load(open(os.path.join(tmp, "implicit", "summary.json")))
    se_ = json.load(open(os.path.join(tmp, "explicit", "summary.json")))
    m = si["maps"][0]
    check(len(si["maps"]) == 1 and m["file"] == shipped and m["shipped_with_selfcharge"] is True,
          f"the shipped map is the one map, named ({m['file']})")
    check(se_["maps"][0]["shipped_with_selfcharge"] is False, "a map given with --sim is not called shipped")
    run([BIN, "-q", "compare", "--measured", meas, "--sim", shipped, "--out", os.path.join(tmp, "given")],
        env={"SELFCHARGE_DATA_DIR": data})
    sg = json.load(open(os.path.join(tmp, "given", "summary.json")))["maps"][0]
    rg = open(os.path.join(tmp, "given", "report.md")).read()
    check(sg["shipped_with_selfcharge"] is True and "This is the paper-size DEM map shipped with selfcharge" in rg,
          "the shipped map given with --sim is called shipped too")
    check(m["consistent"] == se_["maps"][0]["consistent"], "the same judgement as with --sim")
    rep = open(os.path.join(tmp, "implicit", "report.md")).read()
    check("No map was given (--sim), so this is the paper-size DEM map shipped with selfcharge: " + shipped in rep,
          "report.md says the shipped map was used and names it")
    os.makedirs(os.path.join(tmp, "empty"))
    r = run([BIN, "compare", "--measured", meas, "--out", os.path.join(tmp, "none")], expect=2,
            env={"SELFCHARGE_DATA_DIR": os.path.join(tmp, "empty")})
    line = r.stderr.strip()
    check(len(line.splitlines()) == 1 and "--sim" in line and "dem_paper_map.h5" in line, f"none shipped: {line}")
    check(not os.path.exists(os.path.join(tmp, "none")), "nothing written")
    # Installed: the map beside the program in PREFIX/share.
    build = os.path.dirname(os.path.dirname(BIN))
    prefix = os.path.join(tmp, "prefix")
    subprocess.run(["cmake", "--install", build, "--prefix", prefix], check=True, capture_output=True)
    there = os.path.join(prefix, "share", "selfcharge", "sample_data", "maps", "dem_paper_map.h5")
    os.makedirs(os.path.dirname(there), exist_ok=True)
    write_dem_map(there, chi, eta, rate, se)
    env = {k: v for k, v in os.environ.items() if k != "SELFCHARGE_DATA_DIR"}
    p = subprocess.run([os.path.join(prefix, "bin", "selfcharge"), "-q", "compare", "--measured", meas, "--out",
                        os.path.join(tmp, "installed")], capture_output=True, text=True, env=env)
    check(p.returncode == 0, f"the installed program runs compare without --sim ({p.stderr.strip()[-200:]})")
    if p.returncode == 0:
        f = json.load(open(os.path.join(tmp, "installed", "summary.json")))["maps"][0]["file"]
        check(os.path.realpath(f) == os.path.realpath(there), f"it takes the map installed beside it ({f})")


def group_report_in_chromium(tmp):
    chromium = shutil.which("chromium")
    if not chromium:
        sys.exit("FAIL chromium is not installed (scripts/setup-deps.sh installs it)")
    dem = os.path.join(tmp, "dem_map.h5")
    chi = np.linspace(0, 1, 4)
    eta = np.linspace(0, 1, 3)
    write_dem_map(dem, chi, eta, 0.6 * np.outer(eta, chi), np.full((3, 4), 0.01))
    meas = os.path.join(tmp, "analyze")
    fake_analyze(meas, 1.31, 1.25, 1.37, 0.03,
                 {"levels": [100, 110], "a_per_s": [1.3, 1.35], "a_stderr": [0.03, 0.03], "consistent": True})
    out = os.path.join(tmp, "cmp")
    run([BIN, "-q", "compare", "--measured", meas, "--sim", dem, "--out", out])
    html = open(os.path.join(out, "report.html")).read()
    n_img = html.count("<img ")
    probe = os.path.join(tmp, "probe.html")
    script = ("<script>window.addEventListener('load', function () {"
              "var r = Array.from(document.images).map(function (i) { return i.complete ? i.naturalWidth : -1; });"
              "var p = document.createElement('pre'); p.id = 'img-probe'; p.textContent = JSON.stringify(r);"
              "document.body.appendChild(p); });</script>")
    open(probe, "w").write(html.replace("</body>", script + "</body>"))
    profile = tempfile.mkdtemp(prefix="chromium-profile-", dir=tmp)
    p = run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--user-data-dir=" + profile, "--virtual-time-budget=10000", "--dump-dom", "file://" + probe])
    import re
    m = re.search(r'<pre id="img-probe">(.*?)</pre>', p.stdout)
    check(m is not None, "chromium ran the probe script")
    widths = json.loads(m.group(1))
    check(len(widths) == n_img and n_img >= 3 and all(w > 0 for w in widths),
          f"chromium loaded every image of report.html ({len(widths)} images, widths {widths})")


def main():
    group = sys.argv[1]
    tmp = tempfile.mkdtemp(prefix="selfcharge-compare-" + group + "-")
    try:
        globals()["group_" + group](tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("PASS", group)


if __name__ == "__main__":
    main()
