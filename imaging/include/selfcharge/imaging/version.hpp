#pragma once
#include <string>
namespace selfcharge::imaging {
std::string opencv_version();
}
