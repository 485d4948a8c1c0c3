#include "selfcharge/io/json.hpp"

#include <fstream>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"

namespace selfcharge::io {

void write_json(const std::filesystem::path& path, const Json& j) {
  write_text_atomic(path, j.dump(2) + "\n");
}

Json read_json(const std::filesystem::path& path) {
  const std::string text = read_input_file(path, "JSON file");
  try {
    return Json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(path.string() + " is not valid JSON: " + e.what());
  }
}

}  // namespace selfcharge::io
