// Row profiles, plate detection, crossing heights and the automatic gray
// level (docs/design.md §3). Plain C++: no OpenCV needed past decoding.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "crossings.hpp"
#include "parallel.hpp"

namespace selfcharge::imaging {

Roi parse_roi(const std::string& s) {
  Roi r;
  char c1 = 0, c2 = 0, c3 = 0;
  std::istringstream is(s);
  if (!(is >> r.x >> c1 >> r.y >> c2 >> r.w >> c3 >> r.h) || c1 != ',' || c2 != ',' || c3 != ',' ||
      !is.eof())
    throw InputError("{roi} must be x,y,w,h in pixels (got '" + s + "')");
  if (r.x < 0 || r.y < 0 || r.w <= 0 || r.h <= 0)
    throw InputError("{roi} needs x,y >= 0 and w,h > 0 (got '" + s + "')");
  return r;
}

Roi resolve_roi(const Roi& roi, int width, int height) {
  if (roi.w == 0 || roi.h == 0) return Roi{0, 0, width, height};
  if (roi.x + roi.w > width || roi.y + roi.h > height)
    throw InputError("{roi} " + std::to_string(roi.x) + "," + std::to_string(roi.y) + "," +
                     std::to_string(roi.w) + "," + std::to_string(roi.h) +
                     " reaches outside the " + std::to_string(width) + "x" +
                     std::to_string(height) + " frame");
  return roi;
}

namespace {
std::vector<double> row_means(const Image& img, const Roi& r) {
  std::vector<double> m(static_cast<std::size_t>(r.h));
  for (int y = 0; y < r.h; ++y) {
    const float* row = &img.pixels[static_cast<std::size_t>(r.y + y) * img.width + r.x];
    double s = 0;
    for (int x = 0; x < r.w; ++x) s += row[x];
    m[static_cast<std::size_t>(y)] = s / r.w;
  }
  return m;
}
double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}
}  // namespace

double detect_plate_row(const Image& img, const Roi& roi) {
  Roi r = resolve_roi(roi, img.width, img.height);
  auto m = row_means(img, r);
  if (m.size() < 8) throw InputError("ROI too small to find the plate (needs >= 8 rows)");
  // Search the lower 60% of the ROI: the plate lies under the bed.
  std::size_t lo = static_cast<std::size_t>(0.4 * static_cast<double>(m.size()));
  std::size_t best = lo;
  double gbest = -1;
  for (std::size_t y = lo; y + 1 < m.size(); ++y) {
    double g = std::abs(m[y] - m[y + 1]);
    if (g > gbest) {
      gbest = g;
      best = y;
    }
  }
  if (!(gbest > 0)) throw InputError("no horizontal edge found for the plate inside the ROI; give the plate row explicitly");
  // Sub-pixel: parabola through |g| at best-1, best, best+1.
  double delta = 0;
  if (best > lo && best + 2 < m.size()) {
    double gm = std::abs(m[best - 1] - m[best]), gp = std::abs(m[best + 1] - m[best + 2]);
    double den = gm - 2 * gbest + gp;
    if (den < 0) delta = 0.5 * (gm - gp) / den;
    delta = std::clamp(delta, -0.5, 0.5);
  }
  // The edge between rows best and best+1 lies at best + 0.5 (row centres at integers).
  return r.y + static_cast<double>(best) + 0.5 + delta;
}

RowProfiles row_profiles(const SuperpositionSet& s, const Roi& roi, double plate_row) {
  if (s.images.empty()) throw InputError("no superpositions");
  const Image& first = s.images.front();
  Roi r = resolve_roi(roi, first.width, first.height);
  if (!(plate_row > r.y) || plate_row > r.y + r.h + 0.5)
    throw InputError("plate row " + std::to_string(plate_row) + " is outside the ROI rows " +
                     std::to_string(r.y) + ".." + std::to_string(r.y + r.h));
  RowProfiles p;
  // Rows whose centre lies above the plate, nearest first.
  int last = static_cast<int>(std::ceil(plate_row)) - 1;
  last = std::min(last, r.y + r.h - 1);
  for (int row = last; row >= r.y; --row) p.height_px.push_back(plate_row - row);
  if (p.height_px.size() < 8) throw InputError("fewer than 8 rows above the plate inside the ROI");
  for (const auto& img : s.images) {
    auto m = row_means(img, r);
    std::vector<double> prof;
    prof.reserve(p.height_px.size());
    for (int row = last; row >= r.y; --row) prof.push_back(m[static_cast<std::size_t>(row - r.y)]);
    p.profile.push_back(std::move(prof));
  }
  for (const auto& se : s.row_stderr) {
    std::vector<double> e;
    for (int row = last; row >= r.y; --row) e.push_back(se[static_cast<std::size_t>(row)]);
    p.stderr_.push_back(std::move(e));
  }
  const std::size_t H = static_cast<std::size_t>(first.height);
  for (const auto& fr : s.frame_rows) {
    std::size_t nf = fr.size() / H;
    std::vector<float> e;
    e.reserve(nf * p.height_px.size());
    for (std::size_t i = 0; i < nf; ++i)
      for (int row = last; row >= r.y; --row) e.push_back(fr[i * H + static_cast<std::size_t>(row)]);
    p.frames.push_back(std::move(e));
  }
  return p;
}

std::size_t bed_peak_index(std::span<const double> profile) {
  // The dense bed sits on the plate: its peak is in the lowest third of the rows.
  std::size_t n = std::max<std::size_t>(1, profile.size() / 3);
  return static_cast<std::size_t>(
      std::max_element(profile.begin(), profile.begin() + static_cast<long>(n)) - profile.begin());
}

CrossingHeight crossing_height(std::span<const double> h, std::span<const double> p, double level,
                               std::size_t start, std::span<const double> perr,
                               const CrossingOptions& o) {
  CrossingHeight c;
  const std::size_t n = p.size();
  std::size_t j = start + 1;
  for (; j < n; ++j)
    if (p[j - 1] >= level && p[j] < level) break;
  if (j >= n) return c;

  // Per-row noise: given, or from second differences in a +-6 row window
  // (then the same for every row). Read in place when given: this runs for
  // every frame of every window at every candidate level.
  std::vector<double> own;
  std::span<const double> sig = perr;
  if (perr.size() != n) {
    std::size_t a = j >= 7 ? j - 6 : 1, b = std::min(n - 1, j + 6);
    double s2 = 0;
    int m = 0;
    for (std::size_t i = a; i < b; ++i) {
      double d2 = p[i + 1] - 2 * p[i] + p[i - 1];
      s2 += d2 * d2;
      ++m;
    }
    own.assign(n, m > 0 ? std::sqrt(s2 / (6.0 * m)) : 0.0);
    sig = own;
  }

  double f = (p[j - 1] - level) / (p[j - 1] - p[j]);
  double h_lin = h[j - 1] + f * (h[j] - h[j - 1]);
  double slope = (p[j] - p[j - 1]) / (h[j] - h[j - 1]);
  double var_h = ((1 - f) * (1 - f) * sig[j - 1] * sig[j - 1] + f * f * sig[j] * sig[j]) /
                 (slope * slope);
  double height = h_lin;

  if (o.fit_rows > 0) {
    // Weighted line p = b0 + b1 (h - h_lin) over rows j-m .. j+m-1.
    std::size_t m = static_cast<std::size_t>(o.fit_rows);
    std::size_t a = j >= m ? j - m : 0, b = std::min(n, j + m);
    double S = 0, Sx = 0, Sxx = 0, Sy = 0, Sxy = 0;
    for (std::size_t i = a; i < b; ++i) {
      double w = sig[i] > 0 ? 1.0 / (sig[i] * sig[i]) : 1.0;
      double x = h[i] - h_lin;
      S += w;
      Sx += w * x;
      Sxx += w * x * x;
      Sy += w * p[i];
      Sxy += w * x * p[i];
    }
    double det = S * Sxx - Sx * Sx;
    if (det > 0) {
      double b1 = (S * Sxy - Sx * Sy) / det, b0 = (Sxx * Sy - Sx * Sxy) / det;
      if (b1 < 0) {
        double x = (level - b0) / b1;
        // Only accept a solution inside the fitted rows (else keep the interpolation).
        if (std::abs(x) <= static_cast<double>(m)) {
          bool weighted = sig[j] > 0;
          double scale = 1.0;
          if (!weighted) {
            // Unknown noise: scale the covariance by the residual variance.
            double rss = 0;
            for (std::size_t i = a; i < b; ++i) {
              double r = p[i] - b0 - b1 * (h[i] - h_lin);
              rss += r * r;
            }
            scale = (b - a) > 2 ? rss / static_cast<double>(b - a - 2) : 0.0;
          }
          double v00 = scale * Sxx / det, v11 = scale * S / det, v01 = -scale * Sx / det;
          // x = (L - b0) / b1: delta method.
          double dx0 = -1.0 / b1, dx1 = -x / b1;
          var_h = dx0 * dx0 * v00 + dx1 * dx1 * v11 + 2 * dx0 * dx1 * v01;
          height = h_lin + x;
          slope = b1;
        }
      }
    }
  }

  // Repeated crossings just above the first one: the noisy profile wanders
  // back over the level; their spread is an uncertainty of its own.
  double last = h_lin;
  std::size_t lim = std::min(n, j + static_cast<std::size_t>(std::max(0, o.ambiguity_rows)));
  for (std::size_t i = j + 1; i < lim; ++i)
    if (p[i - 1] >= level && p[i] < level) {
      double g = (p[i - 1] - level) / (p[i - 1] - p[i]);
      last = h[i - 1] + g * (h[i] - h[i - 1]);
    }
  c.ambiguity_px = last - h_lin;
  c.found = true;
  c.height_px = height + o.crossing_position * c.ambiguity_px;
  c.slope_per_px = slope;
  c.stderr_px = std::sqrt(std::max(0.0, var_h) + c.ambiguity_px * c.ambiguity_px / 12.0);
  return c;
}

namespace {
// Gaussian smoothing with the kernel renormalised at the ends.
void smooth(std::span<const double> in, double sigma, std::vector<double>& out) {
  out.assign(in.begin(), in.end());
  if (!(sigma > 0)) return;
  const long n = static_cast<long>(in.size()), R = static_cast<long>(std::ceil(3 * sigma));
  std::vector<double> w(static_cast<std::size_t>(2 * R + 1));
  for (long k = -R; k <= R; ++k)
    w[static_cast<std::size_t>(k + R)] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
  for (long i = 0; i < n; ++i) {
    double s = 0, ws = 0;
    for (long k = std::max(-R, -i); k <= std::min(R, n - 1 - i); ++k) {
      double wk = w[static_cast<std::size_t>(k + R)];
      s += wk * in[static_cast<std::size_t>(i + k)];
      ws += wk;
    }
    out[static_cast<std::size_t>(i)] = s / ws;
  }
}
}  // namespace

namespace {
// Residuals of v about its least-squares line in the index.
void detrend(std::vector<double>& v) {
  const double n = static_cast<double>(v.size()), ic = (n - 1) / 2;
  double my = 0, sxy = 0, sxx = 0;
  for (double x : v) my += x;
  my /= n;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double di = static_cast<double>(i) - ic;
    sxy += di * (v[i] - my);
    sxx += di * di;
  }
  const double b = sxx > 0 ? sxy / sxx : 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) v[i] -= my + b * (static_cast<double>(i) - ic);
}

// Integrated autocorrelation time tau = 1 + 2 sum rho_k (lags summed while
// rho_k > 0, at most 30) of the per-frame profile at each window's crossing,
// the windows joined into one series in time order. Each window's values are
// taken relative to their own linear trend (s(t) decays within the window:
// signal, not noise). Centring a series of n values biases every rho_k by
// about -tau/n, which on 22-frame windows swallowed most of a correlation of
// 8-frame arcs (tau from the jackknife pseudo-values of each window alone:
// chi2/dof 1.9, measured); on the joined series the correlations are summed
// across window boundaries, where the bias is that of the whole series.
double pooled_correlation_time(std::vector<std::vector<double>> series) {
  std::vector<double> all;
  for (auto& v : series) {
    detrend(v);
    all.insert(all.end(), v.begin(), v.end());
  }
  series.assign(1, std::move(all));
  double c0 = 0;
  std::size_t longest = 0;
  for (const auto& v : series) {
    double m = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) c0 += (x - m) * (x - m);
    longest = std::max(longest, v.size());
  }
  if (!(c0 > 0)) return 1.0;
  double tau = 1.0;
  for (std::size_t k = 1; k < std::min<std::size_t>(31, longest / 3); ++k) {
    double ck = 0;
    for (const auto& v : series) {
      if (v.size() <= k) continue;
      double m = 0;
      for (double x : v) m += x;
      m /= static_cast<double>(v.size());
      for (std::size_t i = 0; i + k < v.size(); ++i) ck += (v[i] - m) * (v[i + k] - m);
    }
    const double rho = ck / c0;
    if (!(rho > 0)) break;
    tau += 2 * rho;
  }
  return std::max(1.0, tau);
}
}  // namespace

namespace detail {

SmoothedProfiles smooth_profiles(const RowProfiles& p, double smooth_rows) {
  SmoothedProfiles s;
  s.smooth_rows = smooth_rows;
  const std::size_t K = p.profile.size(), nh = p.height_px.size();
  s.mean.resize(K);
  s.start.resize(K);
  s.loo.resize(K);
  // Each window on its own: the same numbers for any thread count.
  parallel_for(static_cast<int>(K), [&](int kk) {
    const auto k = static_cast<std::size_t>(kk);
    s.start[k] = bed_peak_index(p.profile[k]);
    smooth(p.profile[k], smooth_rows, s.mean[k]);
    const std::size_t nf = k < p.frames.size() ? p.frames[k].size() / nh : 0;
    if (nf < 3) return;
    const auto& fr = p.frames[k];
    const auto& mean = p.profile[k];
    const double n = static_cast<double>(nf);
    std::vector<double> loo(nh), sm(nh);
    s.loo[k].resize(nf * nh);
    for (std::size_t i = 0; i < nf; ++i) {
      for (std::size_t j = 0; j < nh; ++j) loo[j] = (n * mean[j] - fr[i * nh + j]) / (n - 1);
      smooth(loo, smooth_rows, sm);
      std::copy(sm.begin(), sm.end(), s.loo[k].begin() + static_cast<std::ptrdiff_t>(i * nh));
    }
  });
  return s;
}

std::vector<CrossingHeight> crossing_heights(const RowProfiles& p, const SmoothedProfiles& sp,
                                             double level, const CrossingOptions& o) {
  if (sp.smooth_rows != o.smooth_rows || sp.mean.size() != p.profile.size())
    throw std::logic_error("crossing_heights: smoothed profiles of other options or profiles");
  std::vector<CrossingHeight> out;
  std::vector<std::vector<double>> pseudo;  // jackknife pseudo-values per window
  std::vector<std::size_t> jackknifed;      // windows whose stderr is a jackknife
  const std::size_t nh = p.height_px.size();
  for (std::size_t k = 0; k < p.profile.size(); ++k) {
    std::span<const double> e;
    if (k < p.stderr_.size()) {
      // Smoothing averages ~2.5 sigma rows of correlated noise; the per-row
      // stderr is kept as it is (it only weights the line fit; the jackknife
      // below gives the reported uncertainty).
      e = p.stderr_[k];
    }
    const std::size_t start = sp.start[k];
    auto c = crossing_height(p.height_px, sp.mean[k], level, start, e, o);
    std::size_t nf = k < p.frames.size() ? p.frames[k].size() / nh : 0;
    if (c.found && nf >= 3) {
      const auto& fr = p.frames[k];
      double n = static_cast<double>(nf), s1 = 0, s2 = 0;
      std::size_t ok = 0;
      std::vector<double> hi(nf);
      for (std::size_t i = 0; i < nf; ++i) {
        // The leave-one-frame-out profile, smoothed (smooth_profiles).
        const std::span<const double> sm(sp.loo[k].data() + i * nh, nh);
        auto ci = crossing_height(p.height_px, sm, level, start, e, o);
        if (!ci.found) continue;
        hi[i] = ci.height_px;
        s1 += ci.height_px;
        s2 += ci.height_px * ci.height_px;
        ++ok;
      }
      if (ok == nf) {
        double m = s1 / n;
        c.stderr_px = std::sqrt(std::max(0.0, (n - 1) / n * (s2 - n * m * m)));
        if (nf >= 4) {
          // Pseudo-values n h - (n-1) h_(i) (their mean's variance is the
          // jackknife's) less their linear trend in the frame index: within
          // a window s(t) still decays, so the frames are not identically
          // distributed and the trend — signal, not noise — would inflate the
          // variance (chi2/dof ~0.6 at a = 0.5 on synthetic videos, measured)
          // and look like frame correlation (tau = 2 for independent frames).
          for (double& v : hi) v = n * c.height_px - (n - 1) * v;
          detrend(hi);
          double rss = 0;
          for (double v : hi) rss += v * v;
          c.stderr_px = std::sqrt(rss / ((n - 2) * n));
          jackknifed.push_back(k);
          // Each frame's profile averaged over the rows the crossing is
          // computed from (the line fit's +-fit_rows, widened by the
          // smoothing): the series the correlation time is estimated from.
          // A single row misses it: grains cross a row quickly, while the
          // slow part — the number of grains in the air, renewed once per
          // flight — moves all rows together (tau 1.04 from one row on a
          // video with 8-frame arcs, measured).
          const auto jc = std::min(nh - 1, static_cast<std::size_t>(
              std::lower_bound(p.height_px.begin(), p.height_px.end(), c.height_px) - p.height_px.begin()));
          const std::size_t half = static_cast<std::size_t>(std::max(1, o.fit_rows)) +
                                   static_cast<std::size_t>(std::ceil(2 * o.smooth_rows));
          const std::size_t r0 = jc > half ? jc - half : 0, r1 = std::min(nh, jc + half + 1);
          std::vector<double> at_crossing(nf);
          for (std::size_t i = 0; i < nf; ++i) {
            double sum = 0;
            for (std::size_t r = r0; r < r1; ++r) sum += fr[i * nh + r];
            at_crossing[i] = sum / static_cast<double>(r1 - r0);
          }
          pseudo.push_back(std::move(at_crossing));
        }
      }
    }
    out.push_back(c);
  }
  if (o.correlated_frames && !pseudo.empty()) {
    const double tau = pooled_correlation_time(pseudo);
    for (std::size_t k : jackknifed) {
      out[k].stderr_px *= std::sqrt(tau);
      out[k].frame_correlation_time = tau;
    }
  }
  return out;
}

}  // namespace detail

std::vector<CrossingHeight> crossing_heights(const RowProfiles& p, double level,
                                             const CrossingOptions& o) {
  return detail::crossing_heights(p, detail::smooth_profiles(p, o.smooth_rows), level, o);
}

namespace {
struct LevelBounds {
  double background, floor, upper;
};
LevelBounds level_bounds(const RowProfiles& p, double noise_k) {
  std::size_t n = p.height_px.size();
  std::size_t top0 = n - std::max<std::size_t>(3, n * 15 / 100);
  std::vector<double> tail;
  for (const auto& prof : p.profile)
    for (std::size_t j = top0; j < n; ++j) tail.push_back(prof[j]);
  double b = median(tail);
  double var = 0;
  for (double v : tail) var += (v - b) * (v - b);
  double sd = std::sqrt(var / static_cast<double>(tail.size()));
  // Upper limit: levels must be crossed above the dense bed, not on its edge.
  // The bed's top is the steepest drop above the peak; take the profile two
  // rows above it, the weakest over all superpositions.
  double above_bed_min = INFINITY;
  for (const auto& prof : p.profile) {
    std::size_t pk = bed_peak_index(prof), edge = pk;
    double steep = 0;
    for (std::size_t j = pk + 1; j < std::min(n, pk + n / 3); ++j)
      if (prof[j - 1] - prof[j] > steep) {
        steep = prof[j - 1] - prof[j];
        edge = j;
      }
    above_bed_min = std::min(above_bed_min, prof[std::min(n - 1, edge + 2)]);
  }
  return {b, b + noise_k * sd, b + 0.9 * (above_bed_min - b)};
}
}  // namespace

LevelChoice choose_level(const RowProfiles& p, const LevelOptions& o) {
  LevelChoice c;
  c.mode = "auto";
  auto lb = level_bounds(p, o.noise_k);
  c.background = lb.background;
  c.noise_floor = lb.floor;
  c.upper_limit = lb.upper;
  if (!(lb.upper > lb.floor))
    throw InputError("no gray level lies between the noisy region (" + std::to_string(lb.floor) +
                     ") and the bed (" + std::to_string(lb.upper) +
                     "): the bed is not brighter than the background; check the ROI and plate row, or use a manual level");
  double best = -1;
  // Scored without the frame-correlation factor: tau is estimated per level
  // and noisy, and scoring by it favoured levels where it came out low (the
  // noise floor's edge, where a is biased: +6% on a synthetic video, measured).
  CrossingOptions scoring = o.crossing;
  scoring.correlated_frames = false;
  // The candidates' crossings (a jackknife over every frame each) are
  // independent: computed on every core, scored in order below.
  // The smoothing of every window's profiles and leave-one-frame-out
  // profiles does not depend on the level: done once, not per candidate
  // (it was ~90 % of this function's CPU).
  const detail::SmoothedProfiles sp = detail::smooth_profiles(p, scoring.smooth_rows);
  std::vector<std::vector<CrossingHeight>> all(static_cast<std::size_t>(std::max(0, o.candidates)));
  detail::parallel_for(o.candidates, [&](int i) {
    const double L = lb.floor + (lb.upper - lb.floor) * (i + 0.5) / o.candidates;
    all[static_cast<std::size_t>(i)] = detail::crossing_heights(p, sp, L, scoring);
  });
  for (int i = 0; i < o.candidates; ++i) {
    double L = lb.floor + (lb.upper - lb.floor) * (i + 0.5) / o.candidates;
    const auto& hs = all[static_cast<std::size_t>(i)];
    double mean = 0, var = 0, err2 = 0;
    bool ok = true;
    for (auto& h : hs) {
      if (!h.found) ok = false;
      mean += h.height_px;
    }
    double score = 0;
    if (ok) {
      mean /= static_cast<double>(hs.size());
      for (auto& h : hs) {
        var += (h.height_px - mean) * (h.height_px - mean);
        err2 += h.stderr_px * h.stderr_px;
      }
      double sd = std::sqrt(var / static_cast<double>(hs.size()));
      double rms = std::sqrt(err2 / static_cast<double>(hs.size()));
      score = sd / std::max(rms, 1e-3);  // 1e-3 px: noiseless synthetic profiles stay finite
    }
    c.candidates.push_back(L);
    c.scores.push_back(score);
    best = std::max(best, score);
  }
  // The maximum of the smoothed score curve (running mean over
  // score_smooth_frac of the candidates; a level whose neighbours were not
  // crossed everywhere scores 0 and pulls its neighbours down). The raw
  // curve is noisy from level to level, and its argmax selects the level
  // where this realisation's noise happens to spread the heights most: that
  // selection biased a by -2.6% at a = 0.5 (6 synthetic videos, fixed levels
  // -0.7%), measured in docs/imaging.md.
  const int nc = static_cast<int>(c.scores.size());
  const int half = std::max(0, static_cast<int>(std::lround(o.score_smooth_frac * nc / 2)));
  double best_smooth = -1;
  for (int i = 0; i < nc; ++i) {
    double sum = 0;
    int m = 0;
    for (int k = std::max(0, i - half); k <= std::min(nc - 1, i + half); ++k, ++m) sum += c.scores[static_cast<std::size_t>(k)];
    const double sm = sum / m;
    if (c.scores[static_cast<std::size_t>(i)] > 0 && sm > best_smooth) {
      best_smooth = sm;
      c.value = c.candidates[static_cast<std::size_t>(i)];
      c.score = c.scores[static_cast<std::size_t>(i)];
    }
  }
  if (!(best > 0))
    throw InputError("no gray level is crossed by every superposition; use a manual level");
  return c;
}

LevelChoice manual_level(const RowProfiles& p, double value) {
  if (!std::isfinite(value)) throw InputError("manual gray level must be finite (got " + std::to_string(value) + ")");
  LevelChoice c;
  c.mode = "manual";
  c.value = value;
  auto lb = level_bounds(p, LevelOptions{}.noise_k);
  c.background = lb.background;
  c.noise_floor = lb.floor;
  c.upper_limit = lb.upper;
  return c;
}

}  // namespace selfcharge::imaging
