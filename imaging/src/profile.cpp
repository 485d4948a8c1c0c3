// Row profiles, plate detection, crossing heights and the automatic gray
// level (DESIGN.md §3). Plain C++: no OpenCV needed past decoding.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging {

Roi parse_roi(const std::string& s) {
  Roi r;
  char c1 = 0, c2 = 0, c3 = 0;
  std::istringstream is(s);
  if (!(is >> r.x >> c1 >> r.y >> c2 >> r.w >> c3 >> r.h) || c1 != ',' || c2 != ',' || c3 != ',' ||
      !is.eof())
    throw InputError("--roi must be x,y,w,h in pixels (got '" + s + "')");
  if (r.x < 0 || r.y < 0 || r.w <= 0 || r.h <= 0)
    throw InputError("--roi needs x,y >= 0 and w,h > 0 (got '" + s + "')");
  return r;
}

Roi resolve_roi(const Roi& roi, int width, int height) {
  if (roi.w == 0 || roi.h == 0) return Roi{0, 0, width, height};
  if (roi.x + roi.w > width || roi.y + roi.h > height)
    throw InputError("--roi " + std::to_string(roi.x) + "," + std::to_string(roi.y) + "," +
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
  if (!(gbest > 0)) throw InputError("no horizontal edge found for the plate; pass --plate-row");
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
  return p;
}

std::size_t bed_peak_index(std::span<const double> profile) {
  // The dense bed sits on the plate: its peak is in the lowest third of the rows.
  std::size_t n = std::max<std::size_t>(1, profile.size() / 3);
  return static_cast<std::size_t>(
      std::max_element(profile.begin(), profile.begin() + static_cast<long>(n)) - profile.begin());
}

CrossingHeight crossing_height(std::span<const double> h, std::span<const double> p, double level,
                               std::size_t start) {
  CrossingHeight c;
  for (std::size_t j = start + 1; j < p.size(); ++j) {
    if (p[j - 1] >= level && p[j] < level) {
      double f = (p[j - 1] - level) / (p[j - 1] - p[j]);
      c.found = true;
      c.height_px = h[j - 1] + f * (h[j] - h[j - 1]);
      c.slope_per_px = (p[j] - p[j - 1]) / (h[j] - h[j - 1]);
      // Local profile noise from second differences in a +-6 row window.
      std::size_t a = j >= 7 ? j - 6 : 1, b = std::min(p.size() - 1, j + 6);
      double s2 = 0;
      int n = 0;
      for (std::size_t i = a; i < b; ++i) {
        double d2 = p[i + 1] - 2 * p[i] + p[i - 1];
        s2 += d2 * d2;
        ++n;
      }
      double sigma_p = n > 0 ? std::sqrt(s2 / (6.0 * n)) : 0.0;
      // h = h[j-1] + f (h[j]-h[j-1]) with independent noise on p[j-1] and p[j]:
      // var(h) = sigma_p^2 ((1-f)^2 + f^2) / slope^2 (first-order propagation).
      c.stderr_px = sigma_p * std::sqrt((1 - f) * (1 - f) + f * f) / std::abs(c.slope_per_px);
      return c;
    }
  }
  return c;
}

std::vector<CrossingHeight> crossing_heights(const RowProfiles& p, double level) {
  std::vector<CrossingHeight> out;
  for (const auto& prof : p.profile)
    out.push_back(crossing_height(p.height_px, prof, level, bed_peak_index(prof)));
  return out;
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
  double peak_min = INFINITY;
  for (const auto& prof : p.profile) peak_min = std::min(peak_min, prof[bed_peak_index(prof)]);
  return {b, b + noise_k * sd, b + 0.9 * (peak_min - b)};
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
                     "): the bed is not brighter than the background; check --roi/--plate-row or pass --level");
  double best = -1;
  for (int i = 0; i < o.candidates; ++i) {
    double L = lb.floor + (lb.upper - lb.floor) * (i + 0.5) / o.candidates;
    auto hs = crossing_heights(p, L);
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
    if (score > best) {
      best = score;
      c.value = L;
      c.score = score;
    }
  }
  if (!(best > 0))
    throw InputError("no gray level is crossed by every superposition; pass --level VALUE");
  return c;
}

LevelChoice manual_level(const RowProfiles& p, double value) {
  if (!std::isfinite(value)) throw InputError("--level must be 'auto' or a finite gray value");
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
