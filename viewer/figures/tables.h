// Paper tables from run directories (`unscene eval`): bootstrap confidence intervals over
// episodes, and one table written as Markdown, CSV and a LaTeX booktabs fragment ready for
// \input (docs/eval.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace unscene {

struct Estimate {
  double mean = 0;
  double lo = 0;  // 95% percentile bootstrap interval
  double hi = 0;
  int n = 0;
};

// The mean of `values` and its 95% percentile-bootstrap interval over `resamples`
// resamples with replacement, seeded: the same values and seed give the same interval.
Estimate bootstrap_mean(const std::vector<double>& values, uint64_t seed = 1,
                        int resamples = 2000);

// A table of text cells: a header row, then rows. Cells are written as given; LaTeX
// output escapes the characters LaTeX treats specially.
struct Table {
  std::string caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> rules_after;  // a \midrule after these row indices

  std::string markdown() const;
  std::string csv() const;
  std::string latex() const;
};

std::string latex_escape(const std::string& text);
// "0.62" style, with the interval as "0.62 [0.55, 0.69]".
std::string format_estimate(const Estimate& e, int digits = 2);

// Writes DIR/NAME.md, NAME.csv and NAME.tex atomically.
void write_table(const Table& table, const std::string& dir, const std::string& name);

}  // namespace unscene
