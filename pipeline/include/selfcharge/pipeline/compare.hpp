#pragma once
// The compare job (docs/design.md §7, docs/contract.md `selfcharge compare`): measured
// decay rates (analyze directories or fit JSONs) against simulated rate maps
// (sweep or turing --map rate_map.h5), with the conventions stated and
// applied (compare/compare.hpp). Writes DIR/report.html (self-contained:
// figures as data URIs), DIR/report.md (figures beside it), the PNGs and
// DIR/summary.json.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "selfcharge/compare/calibrate.hpp"
#include "selfcharge/compare/compare.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/job.hpp"

namespace selfcharge::pipeline {

struct MeasuredInput {
  std::string label;           // empty: the directory or file name
  std::filesystem::path path;  // analyze DIR or fit JSON
};

struct CompareOptions {
  // One or more measurements; the first is the one summary.json "measured"
  // and each map's "consistent" refer to (all are in "measurements").
  std::vector<MeasuredInput> measured;
  // One or more rate_map.h5. None: the paper-size DEM map shipped with
  // selfcharge (shipped_dem_map()), and the report says so.
  std::vector<std::filesystem::path> maps;
  OutputOptions output;
  // Exponent n of a_h = n·a_q, Turing time scale, z of the intervals.
  compare::Conventions conventions;
  // Where the Turing time scale comes from, in words (shown in the report);
  // required when a time scale is given.
  std::string time_scale_source;
  // Calibrate the Turing time scale on DEM rates (compare/calibrate.hpp):
  // DEM rate maps or dem run directories, against the first Turing map of
  // `maps`. The calibrated τ is then used for the Turing maps (its source
  // named in the report) and written to DIR/calibration.json.
  std::vector<std::filesystem::path> calibrate_on;
  compare::CorrespondenceMode correspondence = compare::CorrespondenceMode::kPaper;
  // A calibration.json of an earlier compare run: use its τ and source.
  std::filesystem::path time_scale_from;
  bool IsValid(std::string* error) const;
};

struct CompareResult {
  std::filesystem::path shipped_map;  // shipped_dem_map() (empty: none installed)
  bool shipped_map_implicit = false;  // it was taken because no map was given
  // The map is the shipped file (given or taken).
  bool is_shipped(const compare::RateMap& m) const {
    std::error_code ec;
    return !shipped_map.empty() && std::filesystem::equivalent(m.source, shipped_map, ec);
  }
  std::vector<compare::Measurement> measurements;
  std::vector<compare::RateMap> maps;
  // [map][measurement]
  std::vector<std::vector<compare::Consistency>> consistency;
  std::optional<compare::Calibration> calibration;
  std::string calibration_map;  // the Turing map it was calibrated against
  io::Json summary;
};

// The paper-size DEM rate map shipped with selfcharge (maps/dem_paper_map.h5):
// under $SELFCHARGE_DATA_DIR if set, else beside the installed program
// (PREFIX/share/selfcharge/sample_data/maps/), else in the source tree the
// program was built from. Empty when none exists.
std::filesystem::path shipped_dem_map();

// Reads every input first (InputError, nothing written, on a bad one), then
// writes the report. Throws RuntimeError when an output cannot be written.
CompareResult run_compare(const CompareOptions& options, const JobContext& context);

}  // namespace selfcharge::pipeline
