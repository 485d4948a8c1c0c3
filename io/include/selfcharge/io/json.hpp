#pragma once
// summary.json writing. nlohmann::json is the one JSON type of the project
// (Debian's nlohmann-json3-dev): a mature header-only library, used instead of
// hand-written serialisation. NaN/Inf serialise as null.
#include <filesystem>
#include <nlohmann/json.hpp>

namespace selfcharge::io {
using Json = nlohmann::ordered_json;
// Pretty-printed, atomic (temporary + rename). Throws RuntimeError on failure.
void write_json(const std::filesystem::path& path, const Json& j);
// Throws InputError with the path when missing or malformed.
Json read_json(const std::filesystem::path& path);
}  // namespace selfcharge::io
