// The frame sources of `selfcharge analyze INPUT`: a video file and a
// directory of frames.
#include <cmath>

#include "harness_util.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::fuzz {

Outcome run_video(Bytes data) {
  const auto path = scratch_dir() / "input.avi";
  write_file(path, data);
  imaging::SuperpositionOptions o;
  o.allow_truncated = true;
  try {
    (void)imaging::superpose(path.string(), o);
    return Outcome::kAccepted;
  } catch (const InputError& e) {
    return rejected(e);
  }
}

namespace {
// The frame file's extension from its first bytes (the directory reader
// lists files by extension; OpenCV decodes by content).
const char* extension_for(std::string_view b) {
  if (b.starts_with("\x89PNG")) return ".png";
  if (b.starts_with("BM")) return ".bmp";
  if (b.starts_with("II*") || b.starts_with("MM\0*")) return ".tif";
  if (b.starts_with("\xff\xd8")) return ".jpg";
  if (b.starts_with("P6") || b.starts_with("P3")) return ".ppm";
  return ".pgm";
}
}  // namespace

Outcome run_frames(Bytes data) {
  const auto dir = scratch_dir() / "frames";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::string_view rest = as_text(data);
  for (std::size_t i = 0; i < kMaxFrames; ++i) {
    const std::size_t cut = i + 1 < kMaxFrames ? rest.find(kFrameSeparator) : std::string_view::npos;
    const std::string_view piece = rest.substr(0, cut);
    const auto name = "frame_" + std::to_string(i) + extension_for(piece);
    write_file(dir / name, {reinterpret_cast<const std::uint8_t*>(piece.data()), piece.size()});
    if (cut == std::string_view::npos) break;
    rest.remove_prefix(cut + kFrameSeparator.size());
  }
  imaging::SuperpositionOptions o;
  o.fps = 100;
  o.window_s = 0.02;  // two frames a window
  try {
    const imaging::SuperpositionSet set = imaging::superpose(dir.string(), o);
    // What analyze does next (pipeline/src/analyze.cpp, stages 1-4).
    const auto& first = set.images.front();
    const imaging::Roi roi = imaging::resolve_roi({}, first.width, first.height);
    const double plate = imaging::detect_plate_row(imaging::mean_image(set), roi);
    const imaging::RowProfiles p = imaging::row_profiles(set, roi, plate);
    // The automatic level, or (as with `analyze --level`) a manual one when
    // the frames hold no bed brighter than their background.
    imaging::LevelChoice level;
    try {
      level = imaging::choose_level(p);
    } catch (const InputError&) {
      level = imaging::manual_level(p, set.gray_max / 4);
    }
    (void)imaging::crossing_heights(p, level.value);
    return Outcome::kAccepted;
  } catch (const InputError& e) {
    return rejected(e);
  }
}

}  // namespace selfcharge::fuzz
