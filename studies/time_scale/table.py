#!/usr/bin/python3
"""The time-scale study's table: one row per run directory.

    /usr/bin/python3 studies/time_scale/table.py RUN_DIR [RUN_DIR ...] [--json OUT.json] [--export DIR]

Per run (a `selfcharge dem` charging run's --out directory): the reading
(chi_e, eta, first-touch rule and its parameter, contact stiffness), the rate
of log10 q_bar with its stderr and fit window, the decomposition over the fit
window (first touches per grain per second, re-touch share, decades of q_bar
per grain-touch), the growth in decades, the time from the first kick to
within 0.1 decades of the largest q_bar and q_bar there (when it grew by at
least half a decade), R_cg of the bed and of the fastest-charging
layers in the last frame, the most-charged layer and the wall time. Runs
written before the time series held re-touches take the re-touch share over
the whole run from summary.json (marked "whole run"). --export DIR keeps, per
run, its summary.json and log10 q_bar(t) every 10 ms (NAME_summary.json,
NAME_q_bar.csv): the small part of a run that goes into the repository.
"""
import json
import math
import os
import sys

import h5py
import numpy as np


def row(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as fh:
        s = json.load(fh)
    cfg_text = ""
    with h5py.File(os.path.join(run_dir, "dem.h5"), "r") as f:
        ts = f["/timeseries"]
        t = ts["time_s"][()]
        q = ts["q_bar_C"][()]
        ph = ts["phase"][()]
        ft = ts["first_touches"][()]
        rt = ts["retouches"][()] if "retouches" in ts else None
    ch = s["charging"]
    r = {"run": os.path.basename(os.path.normpath(run_dir)), "chi_e": ch["chi_e"], "eta": ch["eta"],
         "first_touch": ch.get("first_touch"), "rate": s.get("rate_log10_per_s"),
         "rate_stderr": s.get("rate_log10_stderr_per_s"), "fit_window_s": s.get("fit_window_s"),
         "wall_s": s.get("wall_s"), "agitation_s": s.get("agitation_s"), "grains": s.get("grains")}
    n = s.get("grains") or 1
    ag = ph == 1
    kick_t = t[ag][0] if np.any(ag) else math.nan
    win = s.get("fit_window_s")
    if win:
        sel = ag & (t >= win[0]) & (t <= win[1])
        if np.count_nonzero(sel) >= 2:
            tw, fw = t[sel], ft[sel]
            dt = tw[-1] - tw[0]
            r["touches_per_grain_per_s"] = 2.0 * (fw[-1] - fw[0]) / (n * dt)
            if rt is not None:
                rw = rt[sel]
                tot = (fw[-1] - fw[0]) + (rw[-1] - rw[0])
                r["retouch_fraction"] = (rw[-1] - rw[0]) / tot if tot > 0 else math.nan
                r["retouch_basis"] = "fit window"
            r["log10_gain_per_touch"] = (r["rate"] / r["touches_per_grain_per_s"]
                                         if r["touches_per_grain_per_s"] > 0 else math.nan)
    if "retouch_fraction" not in r:
        f1, f2 = s.get("first_touches", 0), s.get("retouches", 0)
        r["retouch_fraction"] = f2 / (f1 + f2) if f1 + f2 > 0 else math.nan
        r["retouch_basis"] = "whole run"
    pos = ag & (q > 0)
    if np.count_nonzero(pos) >= 3:
        la = np.log10(q[pos])
        r["growth_decades"] = float(la.max() - la[0])
        if r["growth_decades"] >= 0.5:  # a saturation needs a growth to end
            top = np.nonzero(la >= la.max() - 0.1)[0][0]
            r["time_to_saturation_s"] = float(t[pos][top] - kick_t)
            r["q_bar_saturation_pC"] = float(10 ** la[top] * 1e12)
        r["q_bar_start_pC"] = float(q[pos][0] * 1e12)
        r["q_bar_final_pC"] = float(q[pos][-1] * 1e12)
    rcg = s.get("r_cg") or {}
    r["r_cg_bed_final"] = rcg.get("bed_final")
    r["r_cg_layers_final"] = rcg.get("fastest_layers_final")
    bed = s.get("bed_state") or {}
    r["most_charged_layer_D"] = bed.get("most_charged_layer_D")
    r["fastest_charging_layer_D"] = bed.get("fastest_charging_layer_D")
    return r


def fmt(v, p=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, float):
        return f"{v:.{p}g}"
    return str(v)


def main():
    args = sys.argv[1:]
    out_json = None
    export = None
    if "--export" in args:
        i = args.index("--export")
        export = args[i + 1]
        del args[i:i + 2]
    if "--json" in args:
        i = args.index("--json")
        out_json = args[i + 1]
        del args[i:i + 2]
    rows = []
    for d in args:
        try:
            rows.append(row(d))
        except (OSError, KeyError, ValueError) as e:
            print(f"table: error: {d}: {e}", file=sys.stderr)
            return 2
    print("| run | χe | first touch | rate (decades/s) | fit window (s) | first touches / grain / s | re-touch share | decades / grain-touch | growth (decades) | to saturation (s) | q̄ start → saturation (pC) | R_cg bed, layers (final) | most-charged layer (D̄) | agitation, wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        win = r.get("fit_window_s")
        print(f"| {r['run']} | {fmt(r['chi_e'])} | {r['first_touch']} | {fmt(r['rate'])} ± {fmt(r['rate_stderr'], 2)} | "
              f"{fmt(win[0], 3) + '–' + fmt(win[1], 3) if win else '—'} | {fmt(r.get('touches_per_grain_per_s'))} | "
              f"{fmt(r.get('retouch_fraction'), 2)} ({r.get('retouch_basis')}) | {fmt(r.get('log10_gain_per_touch'))} | "
              f"{fmt(r.get('growth_decades'), 2)} | {fmt(r.get('time_to_saturation_s'))} | {fmt(r.get('q_bar_start_pC'))} → {fmt(r.get('q_bar_saturation_pC'))} | "
              f"{fmt(r.get('r_cg_bed_final'), 2)}, {fmt(r.get('r_cg_layers_final'), 2)} | {fmt(r.get('most_charged_layer_D'))} | "
              f"{fmt(r.get('agitation_s'), 3)}, {fmt(r.get('wall_s'), 4)} |")
    if out_json:
        with open(out_json, "w") as fh:
            json.dump(rows, fh, indent=1)
    if export:
        os.makedirs(export, exist_ok=True)
        for d in args:
            name = os.path.basename(os.path.normpath(d))
            with open(os.path.join(d, "summary.json")) as fh:
                s = fh.read()
            with open(os.path.join(export, name + "_summary.json"), "w") as fh:
                fh.write(s)
            with h5py.File(os.path.join(d, "dem.h5"), "r") as f:
                t = f["/timeseries/time_s"][()]
                q = f["/timeseries/q_bar_C"][()]
                ph = f["/timeseries/phase"][()]
            keep = np.nonzero(np.diff(np.floor(t / 0.01), prepend=-1) > 0)[0]
            with open(os.path.join(export, name + "_q_bar.csv"), "w") as fh:
                fh.write("# time_s,phase,log10_q_bar_C (every 10 ms; phase 1: kicked)\n")
                for k in keep:
                    fh.write(f"{t[k]:.6g},{int(ph[k])},{math.log10(q[k]) if q[k] > 0 else float('nan'):.6g}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
