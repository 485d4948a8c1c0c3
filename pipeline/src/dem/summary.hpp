#pragma once
// summary.json of a dem job: the run's own keys (dem_summary) and, for a
// charging run, the keys of its analysis (charging_summary; docs/contract.md).
#include "selfcharge/analysis/charging.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"

namespace selfcharge::pipeline {

io::Json dem_summary(const dem::DemRun& run);

struct ChargingSummary {
  io::Json summary;    // merged into summary.json
  io::Json bed_state;  // "bed_state" (generated beds); null without frames in the charging window
};
ChargingSummary charging_summary(const dem::DemRun& run, const analysis::ChargingAnalysis& a);

}  // namespace selfcharge::pipeline
