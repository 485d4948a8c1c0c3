#pragma once
// Writers of the dem job: they observe a dem::DemRun and never change it.
//  - DemOutput streams the time series (/timeseries) and the H5MD particle
//    frames (/particles/all) into DIR/.dem.h5.partial as the run produces
//    them, and at a checkpoint flushes that file and writes checkpoint.h5;
//    finish() adds the static datasets, renames the file to dem.h5 and writes
//    dem.xdmf, the plots and summary.json.
#include <filesystem>
#include <memory>
#include <vector>

#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/analysis/bed_frame.hpp"
#include "selfcharge/pipeline/dem.hpp"
#include "selfcharge/pipeline/job.hpp"

namespace selfcharge::io {
class H5Writer;
}

namespace selfcharge::pipeline {

class DemOutput : public dem::RunObserver {
 public:
  // Fresh: creates the stream. Resume (`counts` non-null): reopens it and
  // drops what was written after the checkpoint.
  DemOutput(const std::filesystem::path& dir, const dem::DemConfig& cfg, std::size_t grains,
            const StreamCounts* resume_counts);
  ~DemOutput() override;

  void on_sample(const dem::DemRun& run, const dem::Sample& row) override;
  void on_frame(const dem::DemRun& run) override;
  void on_checkpoint(const dem::DemRun& run) override;

  // Completes dem.h5, writes dem.xdmf and dem_xdmf2.xmf, the plots and summary.json.
  io::Json finish(const dem::DemRun& run, const JobContext& ctx);

  const std::vector<dem::Sample>& samples() const { return samples_; }
  // summary.json "stopped_because": why the run ended (default "t_end_s").
  void set_stopped_because(std::string why) { stopped_because_ = std::move(why); }

 private:
  void create_stream();
  void flush_samples();
  void copy_stream_at_checkpoint();
  std::filesystem::path dir_;
  const dem::DemConfig& cfg_;
  std::size_t n_;
  std::unique_ptr<io::H5Writer> h5_;
  std::vector<dem::Sample> samples_;  // all rows (small: the series, not the frames)
  std::size_t samples_written_ = 0;
  std::vector<double> frame_t_s_;     // frame times, for the XDMF index
  std::size_t slices_ = 0;
  std::vector<analysis::FrameObservables> frame_obs_;
  std::string stopped_because_ = "t_end_s";  // per-frame observables (small: per slice, not per grain)
};


}  // namespace selfcharge::pipeline
