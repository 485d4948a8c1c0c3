#include "selfcharge/core/error.hpp"

namespace selfcharge {
const char* project_version() { return SELFCHARGE_VERSION; }
const char* git_revision() { return SELFCHARGE_GIT_REV; }
}  // namespace selfcharge
