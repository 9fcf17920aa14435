#include "viewer/figures/tables.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sim/io.h"
#include "sim/random.h"

namespace unscene {

Estimate bootstrap_mean(const std::vector<double>& values, uint64_t seed, int resamples) {
  Estimate e;
  e.n = static_cast<int>(values.size());
  if (values.empty()) return e;
  double sum = 0;
  for (double v : values) sum += v;
  e.mean = sum / e.n;
  Rng rng(seed);
  std::vector<double> means(resamples);
  for (double& m : means) {
    double s = 0;
    for (int i = 0; i < e.n; ++i) s += values[rng.uniform_int(0, e.n - 1)];
    m = s / e.n;
  }
  std::sort(means.begin(), means.end());
  auto at = [&](double q) {
    const double x = q * (resamples - 1);
    const int i = static_cast<int>(std::floor(x));
    const double f = x - i;
    return i + 1 < resamples ? means[i] * (1 - f) + means[i + 1] * f : means[i];
  };
  e.lo = at(0.025);
  e.hi = at(0.975);
  return e;
}

std::string format_estimate(const Estimate& e, int digits) {
  if (e.n == 0) return "–";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.*f [%.*f, %.*f]", digits, e.mean, digits, e.lo, digits, e.hi);
  return buf;
}

std::string latex_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': case '%': case '$': case '#': case '_': case '{': case '}':
        out += '\\';
        out += c;
        break;
      case '~': out += "\\textasciitilde{}"; break;
      case '^': out += "\\textasciicircum{}"; break;
      case '\\': out += "\\textbackslash{}"; break;
      default: out += c;
    }
  }
  // The en dash of an empty cell.
  std::string::size_type at;
  while ((at = out.find("–")) != std::string::npos) out.replace(at, std::string("–").size(), "--");
  return out;
}

std::string Table::markdown() const {
  std::string out;
  if (!caption.empty()) out += caption + "\n\n";
  auto line = [&](const std::vector<std::string>& cells) {
    out += "|";
    for (const auto& c : cells) out += " " + c + " |";
    out += "\n";
  };
  line(header);
  out += "|";
  for (size_t i = 0; i < header.size(); ++i) out += i == 0 ? "---|" : "---:|";
  out += "\n";
  for (const auto& row : rows) line(row);
  return out;
}

std::string Table::csv() const {
  auto quote = [](const std::string& c) {
    if (c.find_first_of(",\"\n") == std::string::npos) return c;
    std::string q = "\"";
    for (char ch : c) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  std::string out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + quote(cells[i]);
    out += "\n";
  };
  line(header);
  for (const auto& row : rows) line(row);
  return out;
}

std::string Table::latex() const {
  std::string out = "% Written by unscene eval; needs \\usepackage{booktabs}.\n";
  out += "\\begin{tabular}{l" + std::string(header.size() - 1, 'c') + "}\n\\toprule\n";
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t i = 0; i < cells.size(); ++i) out += (i ? " & " : "") + latex_escape(cells[i]);
    out += " \\\\\n";
  };
  line(header);
  out += "\\midrule\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    line(rows[r]);
    if (std::find(rules_after.begin(), rules_after.end(), static_cast<int>(r)) != rules_after.end() &&
        r + 1 < rows.size())
      out += "\\midrule\n";
  }
  out += "\\bottomrule\n\\end{tabular}\n";
  return out;
}

void write_table(const Table& table, const std::string& dir, const std::string& name) {
  make_directories(dir);
  const std::filesystem::path base = std::filesystem::path(dir) / name;
  write_file_atomic(base.string() + ".md", table.markdown());
  write_file_atomic(base.string() + ".csv", table.csv());
  write_file_atomic(base.string() + ".tex", table.latex());
}

}  // namespace unscene
