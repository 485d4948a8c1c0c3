#!/usr/bin/python3
"""The docs/dem.md bed-state table rows from bed_state's JSON output(s).

    /usr/bin/python3 studies/bed_state/bed_state_table.py OUT.json [OUT2.json ...]

One markdown row per variant: reading, kick factor, k_l/k_u, settled p99,
dense top, p99 top, highest grain (all in D̄), granular temperature and
collisions per grain and second in the bottom slice (0-1 D̄), the middle
slice (half the highest occupied slice) and the highest occupied slice, wall
collisions per second, collisional to 1.5x (a run the overlap guard stopped
is not), largest overlap (fraction of the smaller radius), guard, CPU seconds.
When the JSON records the contact's dissipation (bed_state's friction,
restitution and tangential damping, written since the mu=/e=/td= variant
keys), three columns follow k_l/k_u: friction μ, restitution e = sqrt(k_l/k_u)
and the tangential damping ratio. When it records the window's halves, one
more column follows the largest overlap: the mean p99 top over the first /
second half of the window (D̄) and the ratio of the kinetic energy per grain
second / first half — a stationary bed has both near equal.
"""
import json
import sys


def fmt(x, digits=2):
    if x is None:
        return "-"
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-2:
        return f"{x:.2g}"
    return f"{x:.{digits}g}" if abs(x) < 10 else f"{x:.0f}"


def row(r, contact, halves):
    kf = r.get("kick_factor")
    kl, ku = r.get("k_load_N_m"), r.get("k_unload_N_m")
    tripped = r.get("overlap_guard_tripped", False)
    guard = (f"**tripped** at {r['overlap_guard_t_s']:.3f} s" if tripped else "no")
    cells = [r["reading"], f"{kf:g}", f"{kl:g}/{ku:g}"]
    if contact:
        cells += [f"{r.get('friction', 0.4):g}", f"{(kl / ku) ** 0.5:.3f}",
                  f"{r.get('tangential_damping_ratio', 0.0):g}"]
    cells.append(f"{r['settled_p99_D']:.2f}")
    if "by_height" not in r:
        cells += ["-"] * 9
    else:
        h = r["by_height"]
        g, T, c = h["grains"], h["granular_temperature_m2_s2"], h["collisions_per_grain_per_s"]
        occupied = [k for k, n in enumerate(g) if n > 0]
        top = occupied[-1] if occupied else 0
        mid = top // 2
        cells += [f"{r['dense_top_D']:.2f}", f"{r['p99_top_D']:.2f}", f"{r['max_top_D']:.1f}",
                  f"{fmt(T[0])} / {fmt(T[mid])} / {fmt(T[top])}",
                  f"{fmt(c[0], 3)} / {fmt(c[mid], 3)} / {fmt(c[top], 3)}",
                  fmt(r.get("wall_collisions_per_s"), 3)]
        coll = r.get("reaches_1_5_settled_with_collisions", False) and not tripped
        cells.append("**yes**" if coll else "no")
    cells.append(f"{100 * r['max_overlap_rel']:.1f}%")
    if halves:
        h, ke = r.get("p99_top_halves_D"), r.get("kinetic_energy_halves_J_per_grain")
        cells.append(f"{h[0]:.2f} / {h[1]:.2f}, KE ×{ke[1] / ke[0]:.2f}" if h and ke and ke[0] > 0 else "-")
    cells += [guard, f"{r['cpu_s']:.0f}"]
    return "| " + " | ".join(cells) + " |"


def main(paths):
    docs = []
    for p in paths:
        with open(p) as f:
            docs.append(json.load(f))
    contact = any("friction" in r for d in docs for r in d["readings"])
    halves = any("p99_top_halves_D" in r for d in docs for r in d["readings"])
    print("| reading | kick factor | k_l/k_u (N/m) | " + ("μ | e | td | " if contact else "") + "settled p99 | dense top | p99 top | highest grain "
          "| granular T (m²/s²) bottom / middle / top slice | collisions per grain·s bottom / middle / top "
          "| wall collisions /s | collisional to 1.5× | largest overlap | "
          + ("p99 top 1st / 2nd half, KE 2nd/1st | " if halves else "") + "overlap guard | CPU (s) |")
    print("|" + "---|" * (15 + 3 * contact + halves))
    for d in docs:
        for r in d["readings"]:
            print(row(r, contact, halves))
    for p, d in zip(paths, docs):
        for s in d.get("settles", []):
            print(f"settle k x{s['k_scale']:g} ({s['k_load_N_m']:g}/{s['k_unload_N_m']:g} N/m): {s['end_s']:.3f} s ({s['reason']}), max speed "
                  f"{s['max_speed_m_s']:.2g} m/s, phi {s['packing_fraction']:.3f}, p99 {s['p99_top_D']:.2f} D, "
                  f"dt {s['dt_s']:.3g} s, CPU {s['cpu_s']:.0f} s  [{p}]", file=sys.stderr)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print("usage: bed_state_table.py OUT.json [...]", file=sys.stderr)
        sys.exit(2)
    try:
        main(sys.argv[1:])
    except (OSError, KeyError, json.JSONDecodeError) as e:
        print(f"bed_state_table.py: error: {e}", file=sys.stderr)
        sys.exit(2)
