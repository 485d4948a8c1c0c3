"""Writes out/demo/demo.md: what each demo step produced, its wall time, and
the compare verdicts (the report itself is out/demo/report.html)."""
import json
import os
import sys

out, times_file = sys.argv[1], sys.argv[2]


def load(*parts):
    p = os.path.join(out, *parts)
    return json.load(open(p)) if os.path.exists(p) else None


times, prev = [], 0.0
for line in open(times_file):
    name, t = line.split()
    times.append((name, float(t) - prev))
    prev = float(t)

a = load("analyze", "summary.json")
st = load("sweep_turing", "summary.json")
sd = load("sweep_dem", "summary.json")
dc = load("dem_charging", "summary.json")
c = load("summary.json")
truth = json.load(open("sample_data/drop_tower_synth.mp4.truth.json"))
print("# selfcharge demo\n")
print("The comparison is in report.html (self-contained) and report.md; summary.json is the compare summary.\n")
print("| step | output | wall time [s] |\n|---|---|---|")
where = {"analyze": "analyze/", "sweep_turing": "sweep_turing/rate_map.h5", "sweep_dem": "sweep_dem/rate_map.h5",
         "dem_charging": "dem_charging/", "compare": "report.html"}
for name, dt in times:
    print(f"| {name} | {where.get(name, '')} | {dt:.1f} |")
print(f"| total | | {sum(t for _, t in times):.1f} |\n")
if a:
    f = a["fit"]
    inside = f["a_ci95"][0] <= truth["a_per_s"] <= f["a_ci95"][1]
    print(f"- measured (synthetic video): a = {f['a_per_s']:.4f} ± {f['a_stderr']:.4f} 1/s, 95% interval "
          f"[{f['a_ci95'][0]:.4f}, {f['a_ci95'][1]:.4f}]; the video's truth {truth['a_per_s']} 1/s is "
          f"{'inside' if inside else 'OUTSIDE'} it")
for label, s in (("Turing map", st), ("DEM map", sd)):
    if s:
        print(f"- {label}: {s['points_done']} of {s['points']} points over {' x '.join(s['parameters'])}, "
              f"{s['points_with_rate']} with a rate, {s.get('ranks', 1)} rank(s), {s['wall_s']:.1f} s")
if dc:
    w = dc["fit_window_s"]
    bs = dc["bed_state"]
    print(f"- DEM charging bed ({dc['grains']} grains): rate of log10 q-bar {dc['rate_log10_per_s']:.3g} ± "
          f"{dc['rate_log10_stderr_per_s']:.2g} decades/s over {w[0]:.3f}-{w[1]:.3f} s, "
          f"{dc['first_touches']} first touches, most-charged layer {bs['most_charged_layer_D']} D, "
          f"electrostatics {dc['electrostatics']['method']} (measured force error "
          f"{dc['electrostatics']['measured_rel_force_error']:.2g})")
if c:
    for m in c["maps"]:
        print(f"- {m['simulator']}: {m['sentence']}")
    cal = c.get("calibration")
    if cal:
        print(f"- Turing time scale calibrated on the DEM map: {cal['sentence']}")
    conv = c["conventions"]
    print(f"- conventions: exponent n = {conv['exponent_n']}, Turing time scale: {conv['time_scale']['source']}")
