#pragma once
// The compare report as a small document (headings, paragraphs, tables,
// figures, preformatted text) rendered twice: report.md (figures as files
// beside it) and report.html (self-contained, figures as data URIs).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "selfcharge/pipeline/compare.hpp"

namespace selfcharge::pipeline {

struct ReportData {
  const CompareOptions* options = nullptr;
  const CompareResult* result = nullptr;
  const io::Json* summary = nullptr;
  std::map<std::string, std::string> figures;  // "fit", "levels", "measurements" -> PNG name
  std::vector<std::string> map_figures;        // per map ("" when not drawn)
  std::vector<std::string> flip_sentences;     // per map
  std::vector<compare::Difference> differences;
};

std::string report_markdown(const ReportData& d);
// Figures are read from `dir` and embedded.
std::string report_html(const ReportData& d, const std::filesystem::path& dir);

}  // namespace selfcharge::pipeline
