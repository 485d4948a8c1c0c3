"""Writes the demo report (markdown) from the summary.json files of a demo run."""
import json
import os
import sys

out = sys.argv[1]


def load(sub):
    p = os.path.join(out, sub, "summary.json")
    return json.load(open(p)) if os.path.exists(p) else None


a = load("analyze")
t = load("turing")
d = load("dem")
truth = json.load(open("sample_data/drop_tower_synth.mp4.truth.json"))
print("# selfcharge demo report\n")
if a:
    f = a["fit"]
    print("## Measurement (analyze)\n")
    print(f"- input: sample_data/drop_tower_synth.mp4 ({a['frames']} frames, {a['fps']:.1f} fps, "
          f"clock: {a.get('time_source')}), {len(a['heights']['h'])} superpositions of {a['window_s']} s")
    print(f"- plate row {a['plate_row']:.2f} px ({a.get('plate_mode')}), gray level {a['level']['value']:.2f} "
          f"({a['level']['mode']}; noisy region below {a['level'].get('noise_floor', float('nan')):.2f})")
    print(f"- **a = {f['a_per_s']:.4f} ± {f['a_stderr']:.4f} s⁻¹** (natural log), 95% interval "
          f"[{f['a_ci95'][0]:.4f}, {f['a_ci95'][1]:.4f}], r² = {f['r2']:.4f}, Durbin–Watson {f['durbin_watson']:.2f}")
    print(f"- truth of this synthetic video: a = {truth['a_per_s']} s⁻¹ "
          f"({'inside' if f['a_ci95'][0] <= truth['a_per_s'] <= f['a_ci95'][1] else 'OUTSIDE'} the interval)")
    print(f"- h0 = {f['h0']:.3f} ± {f['h0_stderr']:.3f} {a['heights']['unit']}, "
          f"h1 = {f['h1']:.3f} ± {f['h1_stderr']:.3f} {a['heights']['unit']}")
    if f.get("warnings"):
        print(f"- fit warnings: {'; '.join(f['warnings'])}")
    print("- plots: analyze/superpositions.png (Fig. 7a), analyze/profiles.png (7b), analyze/height_fit.png (7c)\n")
if t:
    print("## Turing model\n")
    keys = ["solver", "rate_log10", "rate_dispersion", "onset"]
    print("- " + ", ".join(f"{k} = {t.get(k)}" for k in keys if k in t))
    print("- rate_log10 is decades per model time unit; rate_dispersion is natural-log per model time unit")
    print("- plots: turing/mean_abs_C.png, turing/pattern.png, turing/transient.png, turing/rate_map.png\n")
if d:
    print("## DEM\n")
    keys = ["steps", "wall_s", "particle_steps_per_s", "rate_log10_per_s"]
    print("- " + ", ".join(f"{k} = {d.get(k)}" for k in keys if k in d))
    if d.get("notes"):
        print(f"- note: {str(d['notes']).split(';')[0]}")
    print("- open dem/dem.xdmf in ParaView (see docs/dem.md)\n")
print("## Conventions\n")
print("- Experiment: a is the natural-log rate of h(t) = h0 + h1 e^(−a t), in s⁻¹.")
print("- Simulations: the paper's rates are slopes of log10 q̄ (decades per time unit); "
      "rate_ln = rate_log10 · ln 10.")
print("- The link a_h = n · a_q between the height and charge rates (n = 2 if F ∝ q²) is not applied here; "
      "no comparison of measured and simulated rates is made yet.")
