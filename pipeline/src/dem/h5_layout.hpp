#pragma once
// Names and packings the dem job's HDF5 files share: the stream's temporary
// name, the checkpoint format tag, and Vec3 arrays as flat (n, 3) data.
#include <vector>

#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::pipeline {

inline constexpr const char* kCheckpointFormat = "selfcharge-dem-checkpoint-2";
inline constexpr const char* kStreamName = ".dem.h5.partial";
// The stream as it stood at the last checkpoint, copied right after a flush:
// an HDF5 file being appended is not crash-consistent (a kill -9 while the
// library writes metadata can leave it unopenable), so a resume starts from
// this copy, never from the stream itself.
inline constexpr const char* kStreamAtCheckpointName = ".dem.h5.checkpointed";

inline std::vector<double> flat3(const std::vector<dem::Vec3>& v) {
  std::vector<double> o;
  o.reserve(3 * v.size());
  for (const auto& a : v) o.insert(o.end(), {a.x, a.y, a.z});
  return o;
}
inline std::vector<dem::Vec3> unflat3(const std::vector<double>& d) {
  std::vector<dem::Vec3> o(d.size() / 3);
  for (std::size_t i = 0; i < o.size(); ++i) o[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  return o;
}

}  // namespace selfcharge::pipeline
