#!/usr/bin/python3
"""The paper's measurable statements beside what our DEM runs measure.

    /usr/bin/python3 scripts/paper_reference.py RUN_DIR [RUN_DIR ...] [--markdown] [--reference FILE]

RUN_DIR: the --out directory of a `selfcharge dem` charging run (its
summary.json and dem.h5), or a summary.json alone (the quantities read from
the time series are then not measured for it). For each statement of docs/paper_reference.toml,
every run whose chi_e and eta are those the statement speaks of is measured;
the verdict is "match" when every such run falls in the statement's range,
"no match" when none does, "partly" otherwise, and "not measured" without a
run of those parameters. Exit 0 (the table is a report, not a test);
exit 2 on a missing or unreadable run.
"""
import json
import math
import os
import sys
import tomllib

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_REFERENCE = os.path.join(os.path.dirname(HERE), "docs", "paper_reference.toml")


def fail(msg):
    print(f"paper_reference: error: {msg}", file=sys.stderr)
    sys.exit(2)


def series(run_dir):
    with h5py.File(os.path.join(run_dir, "dem.h5"), "r") as f:
        t = f["/timeseries/time_s"][()]
        q = f["/timeseries/q_bar_C"][()]
        ph = f["/timeseries/phase"][()]
    return t, q, ph


def measure(run_dir):
    """Every quantity the reference file can name, for one run (a run
    directory, or a summary.json alone: then the time-series quantities are
    not measured)."""
    if run_dir.endswith(".json"):
        path, run_dir = run_dir, None
    else:
        path = os.path.join(run_dir, "summary.json")
    try:
        with open(path) as fh:
            s = json.load(fh)
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    name = os.path.basename(os.path.normpath(run_dir)) if run_dir else os.path.basename(path)
    m = {"chi_e": s["charging"]["chi_e"], "eta": s["charging"]["eta"], "run": name}
    m["rate_log10_per_s"] = s.get("rate_log10_per_s")
    m["rate_log10_stderr_per_s"] = s.get("rate_log10_stderr_per_s")
    rcg = s.get("r_cg") or {}
    m["r_cg_fastest_layers_final"] = rcg.get("fastest_layers_final")
    m["r_cg_bed_final"] = rcg.get("bed_final")
    br = s.get("breathing") or {}
    m["breathing_detected"] = 1 if br.get("detected") else 0
    bed = s.get("bed_state") or {}
    m["most_charged_layer_D"] = bed.get("most_charged_layer_D")
    if run_dir is None:
        return m
    try:
        t, q, ph = series(run_dir)
    except (OSError, KeyError) as e:
        fail(f"{run_dir}/dem.h5: {e}")
    ag = (ph == 1) & (q > 0)
    if np.count_nonzero(ag) >= 3:
        ta, la = t[ag], np.log10(q[ag])
        t0, l0 = ta[0], la[0]
        m["growth_decades"] = float(la.max() - l0)
        if m["growth_decades"] >= 0.5:  # a saturation needs a growth to end
            near_top = np.nonzero(la >= la.max() - 0.1)[0]
            m["time_to_saturation_s"] = float(ta[near_top[0]] - t0)
        early = ta - t0 <= 0.3
        m["initial_dip_decades"] = float(max(0.0, l0 - la[early].min()))
        m["agitation_s"] = float(ta[-1] - t0)
    return m


def fmt(v):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, int):
        return str(v)
    return f"{v:.3g}"


def main():
    args = sys.argv[1:]
    markdown = "--markdown" in args
    ref = DEFAULT_REFERENCE
    if "--reference" in args:
        i = args.index("--reference")
        ref = args[i + 1]
        del args[i:i + 2]
    runs = [a for a in args if not a.startswith("--")]
    if not runs:
        fail("give one or more run directories (selfcharge dem --out DIR)")
    try:
        with open(ref, "rb") as fh:
            statements = tomllib.load(fh)["statement"]
    except (OSError, tomllib.TOMLDecodeError, KeyError) as e:
        fail(f"{ref}: {e}")
    measured = [measure(r) for r in runs]
    rows = []
    for st in statements:
        when = st.get("when", {})
        hits = [m for m in measured if all(abs(m.get(k, math.nan) - v) < 1e-9 for k, v in when.items())]
        vals = [(m["run"], m.get(st["quantity"])) for m in hits]
        vals = [(r, v) for r, v in vals if v is not None]
        lo, hi = st["expect"]["min"], st["expect"]["max"]
        if not vals:
            verdict = "not measured"
        else:
            inside = [lo <= v <= hi for _, v in vals]
            verdict = "match" if all(inside) else ("no match" if not any(inside) else "partly")
        expect = f"[{fmt(lo)}, {fmt(hi)}]" if hi < 1e8 and lo > -1e8 else (f">= {fmt(lo)}" if hi >= 1e8 else f"<= {fmt(hi)}")
        cond = ", ".join(f"{k} = {v}" for k, v in when.items()) or "any"
        rows.append((st["id"], st["says"], st["where"], cond, st["quantity"], expect,
                     "; ".join(f"{fmt(v)} ({r})" for r, v in vals) or "—", verdict))
    if markdown:
        print("| statement | paper (where) | when | quantity | paper's range | measured (run) | verdict |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r[1]} | {r[2]} | {r[3]} | `{r[4]}` | {r[5]} | {r[6]} | **{r[7]}** |")
    else:
        for r in rows:
            print(f"{r[0]:<18} {r[7]:<13} {r[4]} = {r[6]}  (paper: {r[5]}; {r[3]}; {r[2]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
