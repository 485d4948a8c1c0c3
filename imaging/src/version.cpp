#include "selfcharge/imaging/version.hpp"

#include <opencv2/core/version.hpp>

namespace selfcharge::imaging {
std::string opencv_version() { return CV_VERSION; }
}  // namespace selfcharge::imaging
