// Report writers for the comparison harness: results.csv, results.json, report.md (tables),
// SVG charts (transmitted bytes against surface error per model; bars of transmitted bytes
// per model and contender), index.html showing them, and the docs/benchmarks.md page.
// A value that could not be measured is written as "n/a" (CSV/Markdown) or null (JSON).
#pragma once

#include <string>

#include "compare/harness.h"

namespace mepack::compare {

nlohmann::json reportToJson(const HarnessReport& report);
std::string reportToCsv(const HarnessReport& report);
// Markdown: command, machine, versions, summary of the best contender at <= 1 mm per model,
// the paper's headline results beside ours, and one table per model. Charts are linked from
// image_dir (relative to the Markdown file).
std::string reportToMarkdown(const HarnessReport& report, const std::string& image_dir);
std::string scatterSvg(const ModelResult& model);
std::string barsSvg(const ModelResult& model);

// Writes everything into report.output_dir-like `dir`: results.{csv,json}, report.md,
// charts/*.svg, index.html.
Status writeReport(const HarnessReport& report, const std::string& dir);
// Writes <docs_dir>/benchmarks.md and its charts into <docs_dir>/benchmarks/.
Status writeBenchmarksDoc(const HarnessReport& report, const std::string& docs_dir);

// The contender with the fewest bytes after gzip among those with Hausdorff <= limit_mm and no
// validator errors; -1 when none qualifies.
int bestWithinError(const ModelResult& model, double limit_mm, bool mepack_only = false);

}  // namespace mepack::compare
