#include "selfcharge/core/error.hpp"

namespace selfcharge {
const char* project_version() { return SELFCHARGE_VERSION; }
}  // namespace selfcharge
