// Charge domains, initial charges and neutralisation (see charge.hpp).
#include "selfcharge/dem/charge.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"

namespace selfcharge::dem {

namespace {
constexpr Vec3 kAxes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

std::string num(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

Quat conjugate(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }

}  // namespace

Vec3 domain_axis_body(int k) { return kAxes[k]; }

int nearest_domain(const Quat& q, const Vec3& dir) {
  const Vec3 b = rotate(conjugate(q), dir);  // direction in the body frame
  const double c[6] = {b.x, -b.x, b.y, -b.y, b.z, -b.z};
  int best = 0;
  for (int k = 1; k < 6; ++k)
    if (c[k] > c[best]) best = k;
  return best;
}

std::vector<double> domain_radii_m(const GrainState& s, const ChargingOptions& o,
                                   double radius_mean_m) {
  std::vector<double> rd(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (o.domain_radius == DomainRadius::kScaledPerGrain) {
      rd[i] = o.domain_radius_rel * s.radius_m[i];
      continue;
    }
    rd[i] = o.domain_radius_rel * radius_mean_m;
    if (s.radius_m[i] <= rd[i])
      throw InputError("grain #" + std::to_string(i + 1) + " has radius " + num(s.radius_m[i]) +
                       " m, not larger than its domain radius R_d = " + num(rd[i]) +
                       " m (charging.domain_radius = mean_truncated puts domains at " +
                       num(o.domain_radius_rel) + " of the mean radius); use larger grains or "
                       "charging.domain_radius = scaled_per_grain");
  }
  return rd;
}

void assign_initial_charges(GrainState& s, const ChargingOptions& o, std::uint64_t seed) {
  const double a = o.initial_charge_pC * constants::pC_to_C;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 6; ++k)
      s.charges_C[i][k] = (2.0 * uniform_random(seed, 7, i, static_cast<std::uint64_t>(k)) - 1.0) * a;
}

void assign_initial_charges(Simulation& sim) {
  const auto& o = sim.config().charging;
  assign_initial_charges(sim.mutable_state(), o, o.initial_charge_seed != 0 ? o.initial_charge_seed : sim.config().run.seed);
  sim.reinitialise();
}

double neutralise(GrainState& s, const DomainTouch& t, double eta) {
  auto& qi = s.charges_C[t.i];
  auto& qj = s.charges_C[t.j];
  const double h = 0.5 * eta;
  const double d = h * ((qj[t.l] + t.delta_l_C) - (qi[t.k] + t.delta_k_C));
  const double share = h * (t.delta_l_C - t.delta_k_C);
  qi[t.k] += d;
  qj[t.l] -= d;
  qi[opposite_domain(t.k)] -= share;
  qj[opposite_domain(t.l)] += share;
  return d;
}

// ---------------------------------------------------------------- hook
NeutralisationHook::NeutralisationHook(const DemConfig& cfg, std::vector<double> rd_m, double dt_s,
                                       const ElectrostaticsTerm* induced, double mean_diameter_m)
    : opt_(cfg.charging),
      mean_diameter_m_(mean_diameter_m),
      lx_(cfg.box.lx_m),
      ly_(cfg.box.ly_m),
      dt_(dt_s),
      seed_(cfg.run.seed),
      rd_m_(std::move(rd_m)),
      induced_(induced) {}

bool NeutralisationHook::disarmed(std::uint32_t i, std::uint32_t j, std::size_t& at) const {
  const auto key = std::make_pair(static_cast<std::int64_t>(i), static_cast<std::int64_t>(j));
  std::size_t lo = 0, hi = st_.pair_i.size();
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (std::make_pair(st_.pair_i[mid], st_.pair_j[mid]) < key) lo = mid + 1;
    else hi = mid;
  }
  at = lo;
  return lo < st_.pair_i.size() && st_.pair_i[lo] == key.first && st_.pair_j[lo] == key.second;
}

void NeutralisationHook::rearm(const GrainState& s, std::uint64_t step) {
  // Keep a pair disarmed while it touches or is still close (kGap), was
  // apart for less than separation_time_s (kTimeApart), or is still a
  // neighbour (kEncounter).
  const auto time_steps = static_cast<std::uint64_t>(std::ceil(opt_.separation_time_s / dt_));
  std::size_t w = 0;
  for (std::size_t e = 0; e < st_.pair_i.size(); ++e) {
    const auto i = static_cast<std::size_t>(st_.pair_i[e]), j = static_cast<std::size_t>(st_.pair_j[e]);
    const double ri = s.radius_m[i], rj = s.radius_m[j];
    const double gap = norm(min_image(s.position_m[j] - s.position_m[i], lx_, ly_)) - ri - rj;
    if (gap < 0.0) st_.last_touch_step[e] = step;
    bool keep = false;
    switch (opt_.first_touch) {
      case FirstTouchRule::kGap: keep = gap <= opt_.separation_gap_rel * std::min(ri, rj); break;
      case FirstTouchRule::kTimeApart: keep = step - st_.last_touch_step[e] < time_steps; break;
      case FirstTouchRule::kEncounter: keep = gap <= opt_.encounter_gap_D * mean_diameter_m_; break;
    }
    if (!keep) continue;
    st_.pair_i[w] = st_.pair_i[e];
    st_.pair_j[w] = st_.pair_j[e];
    st_.last_touch_step[w] = st_.last_touch_step[e];
    ++w;
  }
  st_.pair_i.resize(w);
  st_.pair_j.resize(w);
  st_.last_touch_step.resize(w);
}

void NeutralisationHook::on_first_touch(std::span<const ContactEvent> events, GrainState& state,
                                        std::uint64_t step) {
  rearm(state, step);
  struct Pending {
    double key;
    ContactEvent ev;
  };
  std::vector<Pending> pending;
  const auto n = static_cast<std::uint64_t>(state.size());
  for (const ContactEvent& ev : events) {
    if (ev.j == kWall) {
      ++st_.wall_touches;
      continue;
    }
    std::size_t at = 0;
    if (disarmed(ev.i, ev.j, at)) {
      ++st_.retouches;
      st_.last_touch_step[at] = step;
      continue;
    }
    st_.pair_i.insert(st_.pair_i.begin() + static_cast<long>(at), ev.i);
    st_.pair_j.insert(st_.pair_j.begin() + static_cast<long>(at), ev.j);
    st_.last_touch_step.insert(st_.last_touch_step.begin() + static_cast<long>(at), step);
    ++st_.first_touches;
    pending.push_back({uniform_random(seed_, 11, step, ev.i * n + ev.j), ev});
  }
  if (pending.empty() || opt_.eta == 0.0) return;
  std::sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) {
    if (a.key != b.key) return a.key < b.key;
    return a.ev.i != b.ev.i ? a.ev.i < b.ev.i : a.ev.j < b.ev.j;
  });
  const std::vector<Vec3>* p = induced_ ? &induced_->induced_dipoles_Cm() : nullptr;
  for (const Pending& t : pending) {
    DomainTouch d;
    d.i = t.ev.i;
    d.j = t.ev.j;
    d.k = nearest_domain(state.orientation[d.i], t.ev.normal);
    d.l = nearest_domain(state.orientation[d.j], -t.ev.normal);
    if (p && p->size() == state.size()) {
      const Vec3 ak = rotate(state.orientation[d.i], domain_axis_body(d.k));
      const Vec3 al = rotate(state.orientation[d.j], domain_axis_body(d.l));
      d.delta_k_C = dot((*p)[d.i], ak) / (2.0 * rd_m_[d.i]);
      d.delta_l_C = dot((*p)[d.j], al) / (2.0 * rd_m_[d.j]);
    }
    neutralise(state, d, opt_.eta);
  }
}

void NeutralisationHook::import_state(const NeutralisationState& st) {
  if (st.pair_i.size() != st.pair_j.size() || st.pair_i.size() != st.last_touch_step.size())
    throw InputError("neutralisation checkpoint state has arrays of different lengths");
  st_ = st;
}

// ---------------------------------------------------------------- install
Charging install_charging(Simulation& sim) {
  const DemConfig& cfg = sim.config();
  ElectrostaticsModel model = make_electrostatics_model(cfg, sim.state(), sim.radius_mean_m());
  std::vector<double> rd = model.rd_m;
  auto term = std::make_unique<ElectrostaticsTerm>(cfg, std::move(model), sim.radius_mean_m(), sim.dt_s());
  Charging c;
  c.electrostatics = term.get();
  auto hook = std::make_unique<NeutralisationHook>(cfg, std::move(rd), sim.dt_s(), c.electrostatics,
                                                   2 * sim.radius_mean_m());
  c.neutralisation = hook.get();
  sim.set_contact_hook(std::move(hook));
  sim.add_force_term(std::move(term));
  return c;
}

ChargingCheckpoint export_charging(const Charging& c) {
  ChargingCheckpoint cp;
  if (c.electrostatics) cp.electrostatics = c.electrostatics->export_state();
  if (c.neutralisation) cp.neutralisation = c.neutralisation->export_state();
  return cp;
}

void import_charging(const Charging& c, const ChargingCheckpoint& cp) {
  if (c.electrostatics) c.electrostatics->import_state(cp.electrostatics);
  if (c.neutralisation) c.neutralisation->import_state(cp.neutralisation);
}

double mean_abs_grain_charge_C(const GrainState& s) {
  double acc = 0;
  for (const auto& q : s.charges_C) {
    double net = 0;
    for (double v : q) net += v;
    acc += std::abs(net);
  }
  return s.size() ? acc / static_cast<double>(s.size()) : 0.0;
}

double total_charge_C(const GrainState& s) {
  double acc = 0;
  for (const auto& q : s.charges_C)
    for (double v : q) acc += v;
  return acc;
}

}  // namespace selfcharge::dem
