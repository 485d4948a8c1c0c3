#include "selfcharge/turing/model.hpp"

#include <cmath>
#include <sstream>

#include "selfcharge/core/enum_names.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/random.hpp"

namespace selfcharge::turing {

namespace {
constexpr EnumName<ZBoundary> kZBoundaryNames[] = {{ZBoundary::kCellMirror, "cell"},
                                                   {ZBoundary::kNodeMirror, "node"}};
}  // namespace

const char* to_string(ZBoundary b) { return enum_name(kZBoundaryNames, b); }

ZBoundary z_boundary_from_string(const std::string& s) {
  return enum_from_name(kZBoundaryNames, s, "z_boundary");
}

namespace {
bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}
std::string num(double v) { return format_number(v); }
}  // namespace

bool Grid::IsValid(std::string* error) const {
  if (nx < 1 || ny < 1 || nz < 1)
    return fail(error, "grid must have at least one cell in each direction (got nx=" +
                           std::to_string(nx) + ", ny=" + std::to_string(ny) +
                           ", nz=" + std::to_string(nz) + ")");
  if (z_boundary == ZBoundary::kNodeMirror && nz < 2)
    return fail(error, "{z_boundary} node needs {nz} >= 2 (got nz=" + std::to_string(nz) + ")");
  // 2^26 cells = 1 GiB for P and C; beyond that a typo is more likely than intent.
  if (static_cast<double>(nx) * ny * nz > 67108864.0)
    return fail(error, "grid of " + num(static_cast<double>(nx) * ny * nz) +
                           " cells is too large (limit 2^26)");
  if (!std::isfinite(dx) || !(dx > 0))
    return fail(error, "{dx} must be a finite number > 0 (got " + num(dx) + ")");
  return true;
}

double Grid::layer_weight(int iz) const {
  if (z_boundary == ZBoundary::kNodeMirror && (iz == 0 || iz == nz - 1)) return 0.5;
  return 1.0;
}

bool Parameters::IsValid(std::string* error) const {
  const std::pair<const char*, double> items[] = {{"A", A}, {"B", B}, {"Dp", Dp}, {"Dc", Dc}};
  for (const auto& [name, v] : items) {
    if (!std::isfinite(v))
      return fail(error, "{" + std::string(name) + "} must be a finite number (got " + num(v) + ")");
    if (v < 0)
      return fail(error, "{" + std::string(name) + "} must be >= 0 (got " + num(v) + "): " +
                             (name[0] == 'D' ? "a diffusivity cannot be negative"
                                             : "the paper's growth and neutralisation rates are non-negative"));
  }
  return true;
}

namespace {
double uniform_pm(std::uint64_t seed, std::uint64_t stream, std::uint64_t i, double amp) {
  std::uint64_t h = splitmix64(splitmix64(splitmix64(seed) ^ stream) ^ i);
  // 53 random bits -> [0, 1), then to [−amp, amp).
  double u = static_cast<double>(h >> 11) * 0x1.0p-53;
  return amp * (2.0 * u - 1.0);
}
}  // namespace

Fields random_initial_fields(const Grid& grid, std::uint64_t seed, double amplitude) {
  Fields f;
  const std::size_t n = grid.cells();
  f.P.resize(n);
  f.C.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    f.P[i] = uniform_pm(seed, 0x50ull /* 'P' */, i, amplitude);
    f.C[i] = uniform_pm(seed, 0x43ull /* 'C' */, i, amplitude);
  }
  return f;
}

double mean_abs(const std::vector<double>& u) {
  double s = 0;
  for (double v : u) s += std::fabs(v);
  return u.empty() ? 0.0 : s / static_cast<double>(u.size());
}

double conserved_mean(const Parameters& p, const Grid& g, const Fields& f) {
  double s = 0, w = 0;
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy)
      for (int iz = 0; iz < g.nz; ++iz) {
        const std::size_t i = g.index(ix, iy, iz);
        const double lw = g.layer_weight(iz);
        s += lw * (p.B * f.P[i] + p.A * f.C[i]);
        w += lw;
      }
  return s / w;
}

}  // namespace selfcharge::turing
