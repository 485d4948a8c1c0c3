#pragma once
// The superpositions as a multi-page TIFF stack that ImageJ/Fiji opens as a
// time series (the tool the paper's height method comes from): 32-bit float
// pages in the input's gray units, with ImageJ's metadata in the first
// page's ImageDescription ("ImageJ=…\nimages=K\nframes=K\nfinterval=W\n…",
// the format ImageJ's own TIFF writer uses) and, when calibrated, the pixel
// size as X/YResolution in pixels per mm with unit=mm.
#include <string>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging {

struct TiffStackOptions {
  double frame_interval_s = 0.2;  // the superposition window
  double px_per_mm = 0;           // 0: uncalibrated (ImageJ shows pixels)
};

// Written atomically (temporary + rename). Throws RuntimeError on failure.
void write_tiff_stack(const SuperpositionSet& s, const std::string& path,
                      const TiffStackOptions& options);
// Writes the stack to `file`'s temporary and leaves committing (the rename)
// to the caller, who commits it with the run's other outputs.
void write_tiff_stack(const SuperpositionSet& s, AtomicFile& file, const TiffStackOptions& options);

}  // namespace selfcharge::imaging
