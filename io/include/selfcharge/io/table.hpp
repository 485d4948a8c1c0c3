#pragma once
// CSV tables with a header row: reading (`selfcharge fit CSV`) and writing.
#include <filesystem>
#include <string>
#include <vector>

namespace selfcharge::io {

struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[i] belongs to names[i]
  // Column by name; throws InputError naming the available columns.
  const std::vector<double>& column(const std::string& name) const;
  bool has(const std::string& name) const;
};

// Comma-separated (whitespace around cells ignored, '#' lines skipped, "nan"/"inf"
// parsed). Throws InputError with file and line on anything else.
Table read_csv(const std::filesystem::path& path);
// Atomic write; all columns must have the same length.
void write_csv(const std::filesystem::path& path, const Table& t);

}  // namespace selfcharge::io
