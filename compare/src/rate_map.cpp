// Rate maps from HDF5: a sweep's rate_map.h5 (`selfcharge sweep`, docs/sweep.md)
// or the dispersion map of `selfcharge turing --map` (docs/turing.md).
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "selfcharge/compare/compare.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"

namespace selfcharge::compare {

namespace {

std::string attr_or(const io::H5Reader& r, const std::string& key, const std::string& fallback) {
  try {
    return r.attr_string("/", key);
  } catch (const InputError&) {
    return fallback;
  }
}

std::vector<double> read_1d(const io::H5Reader& r, const std::filesystem::path& p, const std::string& name) {
  io::Dataset d = r.read(name);
  if (d.dims.size() != 1 || d.data.empty())
    throw InputError("{sim} " + p.string() + ": axis dataset /" + name + " is not a non-empty 1-D array");
  for (std::size_t i = 0; i < d.data.size(); ++i)
    if (!std::isfinite(d.data[i]))
      throw InputError("{sim} " + p.string() + ": axis /" + name + "[" + std::to_string(i) +
                       "] is not finite; fix the map");
  return d.data;
}

// A rate dataset that states its units must state the convention compare
// reads it in (decades of the mean charge per second or per model time unit):
// a map in 1/s (natural log) would be judged wrong by ln 10 without a word.
// Maps without a units attribute (written by hand) are taken as stated.
void check_units(const io::H5Reader& r, const std::filesystem::path& p, const std::string& name,
                 const std::string& expected) {
  std::string units;
  try {
    units = r.attr_string(name, "units");
  } catch (const InputError&) {
    return;
  }
  if (units != expected)
    throw InputError("{sim} " + p.string() + ": /" + name + " has units '" + units + "', compare reads it as '" +
                     expected + "' (log10 rates); convert the map or give the dataset its true name");
}

std::vector<double> read_2d(const io::H5Reader& r, const std::filesystem::path& p, const std::string& name,
                            std::size_t ny, std::size_t nx) {
  io::Dataset d = r.read(name);
  if (d.dims.size() != 2 || d.dims[0] != ny || d.dims[1] != nx)
    throw InputError("{sim} " + p.string() + ": /" + name + " is not a [" + std::to_string(ny) + "][" +
                     std::to_string(nx) + "] array over the axes");
  return d.data;
}

}  // namespace

RateMap read_rate_map(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(path)) throw InputError("{sim} " + path.string() + " does not exist (give a rate_map.h5)");
  std::unique_ptr<io::H5Reader> rp;
  try {
    rp = std::make_unique<io::H5Reader>(path);
  } catch (const InputError&) {
    throw InputError("{sim} " + path.string() + " is not an HDF5 file (give a rate_map.h5 of selfcharge sweep or turing --map)");
  }
  const io::H5Reader& r = *rp;
  RateMap m;
  m.source = path;
  const bool sweep_file = r.exists("done");
  if (r.exists("chi_e") && r.exists("eta")) {
    m.simulator = "dem";
    m.x_name = "chi_e";
    m.y_name = "eta";
    m.x_label = "polarizability chi_e";
    m.y_label = "neutralization efficiency eta";
  } else if (r.exists("A") && r.exists("A_minus_B")) {
    m.simulator = "turing";
    m.x_name = "A";
    m.y_name = "A_minus_B";
    m.x_label = "A [1/model time]";
    m.y_label = "A - B [1/model time]";
  } else {
    throw InputError("{sim} " + path.string() +
                     " has neither the DEM axes (/chi_e, /eta) nor the Turing axes (/A, /A_minus_B); not a rate map");
  }
  m.x = read_1d(r, path, m.x_name);
  m.y = read_1d(r, path, m.y_name);
  const std::size_t nx = m.x.size(), ny = m.y.size();
  auto pick = [&](std::initializer_list<const char*> names) -> std::string {
    for (const char* n : names)
      if (r.exists(n)) return n;
    return "";
  };
  if (m.simulator == "dem") {
    m.rate_source = pick({"rate_log10_per_s"});
    m.time_unit = "s";
    if (m.rate_source.empty())
      throw InputError("{sim} " + path.string() + ": a DEM map needs /rate_log10_per_s");
    check_units(r, path, m.rate_source, "decades/s");
    m.rate_log10 = read_2d(r, path, m.rate_source, ny, nx);
    if (r.exists("rate_log10_stderr_per_s")) m.rate_log10_stderr = read_2d(r, path, "rate_log10_stderr_per_s", ny, nx);
  } else {
    m.time_unit = "model time unit";
    // The model's prediction is the dispersion rate (exact, independent of
    // how long a run was); a map without it (written by hand) may give the
    // fitted rates with their errors.
    if (r.exists("rate_dispersion_log10_per_unit")) {
      m.rate_source = "rate_dispersion_log10_per_unit";
      m.rate_log10 = read_2d(r, path, m.rate_source, ny, nx);
      m.notes.push_back("rates are the dispersion relation's (the model's prediction); the map's fitted rates, when "
                        "present, are its check");
    } else if (r.exists("rate_fit_log10_per_unit")) {
      m.rate_source = "rate_fit_log10_per_unit";
      m.rate_log10 = read_2d(r, path, m.rate_source, ny, nx);
      if (r.exists("rate_fit_log10_stderr_per_unit"))
        m.rate_log10_stderr = read_2d(r, path, "rate_fit_log10_stderr_per_unit", ny, nx);
    } else {
      throw InputError("{sim} " + path.string() +
                       ": a Turing map needs /rate_dispersion_log10_per_unit or /rate_fit_log10_per_unit");
    }
    if (r.exists("onset")) {
      auto o = read_2d(r, path, "onset", ny, nx);
      m.onset.assign(o.begin(), o.end());
    }
  }
  if (m.simulator == "turing") check_units(r, path, m.rate_source, "decades/model time unit");
  if (m.rate_log10_stderr.empty()) m.rate_log10_stderr.assign(nx * ny, std::nan(""));
  if (sweep_file) {
    auto d = read_2d(r, path, "done", ny, nx);
    m.done.assign(d.begin(), d.end());
  } else {
    m.done.assign(nx * ny, 1);
  }
  m.bed = attr_or(r, "bed", m.simulator == "turing" ? "the linear reaction-diffusion model (paper Eq. 4)" : "unknown bed");
  m.config_text = attr_or(r, "sweep_config", "");
  const std::string dem_config = attr_or(r, "dem_config", "");
  if (!dem_config.empty())
    m.config_text += "\n# ---- the DEM config of every point (" + attr_or(r, "dem_config_source", "") + ") ----\n" + dem_config;
  if (m.simulator == "turing" && !sweep_file) {
    try {
      m.bed += ", Dp = " + std::to_string(r.attr_double("/", "Dp")) + ", Dc = " + std::to_string(r.attr_double("/", "Dc"));
    } catch (const InputError&) {
    }
  }
  return m;
}

}  // namespace selfcharge::compare
