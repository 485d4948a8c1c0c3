#include "selfcharge/io/table.hpp"

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"

namespace selfcharge::io {

namespace {
std::string trim(const std::string& s) {
  auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}
}  // namespace

bool Table::has(const std::string& name) const {
  for (auto& n : names)
    if (n == name) return true;
  return false;
}

const std::vector<double>& Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return columns[i];
  std::string avail;
  for (auto& n : names) avail += (avail.empty() ? "" : ", ") + n;
  if (avail.size() > 120) avail = avail.substr(0, 120) + "...";  // one line, even for a non-CSV file
  throw InputError("no column '" + one_line(name) + "' (columns: " + one_line(avail) + ")");
}

namespace {
// A header names every column once: an unnamed column (",," or a trailing
// comma) or a repeated name would make column(name) pick one silently.
void check_header(const std::filesystem::path& path, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty())
      throw InputError(path.string() + ": column " + std::to_string(i + 1) +
                       " of the header has no name (an empty column or a trailing comma?); name it or remove it");
    for (std::size_t j = 0; j < i; ++j)
      if (names[j] == names[i])
        throw InputError(path.string() + ": column '" + names[i] + "' appears twice in the header (columns " +
                         std::to_string(j + 1) + " and " + std::to_string(i + 1) + "); rename one");
  }
}
}  // namespace

Table read_csv(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path.string() + " is a directory, not a CSV file");
  std::ifstream in(path);
  if (!in) throw InputError("cannot open " + path.string() + ": no such file or unreadable");
  Table t;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::string s = trim(line);
    if (s.empty() || s[0] == '#') continue;
    auto cells = split(s);
    if (t.names.empty()) {
      check_header(path, cells);
      t.names = cells;
      t.columns.resize(cells.size());
      continue;
    }
    if (cells.size() != t.names.size())
      throw InputError(path.string() + ":" + std::to_string(lineno) + ": expected " +
                       std::to_string(t.names.size()) + " cells, found " +
                       std::to_string(cells.size()));
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const char* c = cells[i].c_str();
      char* end = nullptr;
      errno = 0;
      double v = std::strtod(c, &end);
      if (cells[i].empty() || end == c || *end != '\0')
        throw InputError(path.string() + ":" + std::to_string(lineno) + ": '" + one_line(cells[i]) +
                         "' in column '" + one_line(t.names[i]) + "' is not a number");
      t.columns[i].push_back(v);
    }
  }
  if (t.names.empty()) throw InputError(path.string() + " is empty (expected a CSV header)");
  return t;
}

void write_csv(const std::filesystem::path& path, const Table& t) {
  std::ostringstream os;
  os.precision(17);
  for (std::size_t i = 0; i < t.names.size(); ++i) os << (i ? "," : "") << t.names[i];
  os << '\n';
  std::size_t n = t.columns.empty() ? 0 : t.columns[0].size();
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t i = 0; i < t.columns.size(); ++i) os << (i ? "," : "") << t.columns[i][r];
    os << '\n';
  }
  write_text_atomic(path, os.str());
}

}  // namespace selfcharge::io
