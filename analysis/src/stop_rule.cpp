// When a charging run has measured its rate (stop_rule.hpp).
#include "selfcharge/analysis/stop_rule.hpp"

#include <cmath>
#include <vector>

#include "selfcharge/analysis/charging.hpp"

namespace selfcharge::analysis {

namespace {

// Least-squares line of y over t for t >= t_from: its slope (NaN with < 3
// points) and the RMS scatter of y about it.
struct Line {
  double slope = std::nan(""), scatter = std::nan("");
};
Line line_from(const std::vector<double>& t, const std::vector<double>& y, double t_from) {
  double st = 0, sy = 0, n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t_from) {
      st += t[i];
      sy += y[i];
      n += 1;
    }
  Line l;
  if (n < 3) return l;
  const double mt = st / n, my = sy / n;
  double stt = 0, sty = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t_from) {
      stt += (t[i] - mt) * (t[i] - mt);
      sty += (t[i] - mt) * (y[i] - my);
    }
  if (!(stt > 0)) return l;
  l.slope = sty / stt;
  double ss = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t_from) {
      const double r = y[i] - (my + l.slope * (t[i] - mt));
      ss += r * r;
    }
  l.scatter = std::sqrt(ss / n);
  return l;
}
double slope_from(const std::vector<double>& t, const std::vector<double>& y, double t_from) {
  return line_from(t, y, t_from).slope;
}

// The last `span` of y(t) is rising: its least-squares line climbs by more
// than three times the scatter about it over the span. A dip that turns into
// growth (the paper's transient; measured at chi_e = 0.4 on the paper's bed,
// where growth starts 0.3-0.5 s after the first kick) is then neither flat
// nor a decay, whatever the rest of the series says.
bool rising_tail(const std::vector<double>& t, const std::vector<double>& y, double span) {
  const Line l = line_from(t, y, t.back() - span);
  return std::isfinite(l.slope) && l.slope > 0 && l.slope * span > 3.0 * l.scatter;
}

}  // namespace

StopDecision rate_known(std::span<const dem::Sample> samples, const RateKnownRule& rule) {
  StopDecision d;
  std::vector<double> t, ly;
  for (const auto& r : samples)
    if (r.phase == 1 && r.q_bar_C > 0) {
      t.push_back(r.t_s);
      ly.push_back(std::log10(r.q_bar_C));
    }
  if (t.size() < 5) return d;
  const double t_last = t.back(), span = t_last - t.front();
  // The last flat_s: its line changes log10 q̄ by at most flat_decades.
  const double tail_slope = slope_from(t, ly, t_last - rule.flat_s);
  const bool flat_tail = span >= rule.flat_s && std::isfinite(tail_slope) &&
                         std::abs(tail_slope) * rule.flat_s <= rule.flat_decades;
  const ChargeGrowth g = fit_charge_growth(t, ly);
  const fit::GrowthRate& r = g.rate;
  const double half = r.found ? 0.5 * (r.rate_log10_ci95[1] - r.rate_log10_ci95[0]) : std::nan("");
  const bool precise = r.found && std::isfinite(half) && half <= rule.rate_rel * std::abs(r.rate_log10);
  if (!g.fallback && r.found && r.rate_log10 > 0) {
    // Growth: stop once it is measured and followed by flat_s of saturation.
    if (precise && t_last - r.t_end >= rule.flat_s && flat_tail) {
      d.stop = true;
      d.reason = "growth then saturation";
    }
    return d;
  }
  if (rising_tail(t, ly, rule.flat_s)) return d;  // growth may be starting: neither decay nor flat
  if (r.found && r.rate_log10 < 0) {
    double top = ly.front();
    for (double v : ly) top = std::max(top, v);
    if ((precise && span >= rule.flat_s) || top - ly.back() >= rule.decay_decades) {
      d.stop = true;
      d.reason = "decay";
      return d;
    }
  }
  // No growth region: flat within the rule over twice flat_s.
  if (g.fallback && span >= 2 * rule.flat_s && flat_tail) {
    const double whole_slope = slope_from(t, ly, t_last - 2 * rule.flat_s);
    if (std::isfinite(whole_slope) && std::abs(whole_slope) * 2 * rule.flat_s <= rule.flat_decades) {
      d.stop = true;
      d.reason = "flat";
    }
  }
  return d;
}

}  // namespace selfcharge::analysis
