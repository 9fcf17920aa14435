#include "viewer/figures/training_curves.h"

#include <cairo.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "sim/error.h"
#include "sim/io.h"
#include "viewer/figures/figure_canvas.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using figure::Align;
using figure::Rgb;

const Rgb kInk{0.08, 0.08, 0.08};
const Rgb kMutedInk{0.4, 0.4, 0.4};
const Rgb kGrid{0.88, 0.88, 0.88};
// Tableau 10 without its grey, in its own order: the first two (blue, red) are the pair a
// comparison of two trainings gets.
const Rgb kCurveColors[] = {{0.122, 0.467, 0.706}, {0.839, 0.153, 0.157}, {0.173, 0.627, 0.173},
                            {0.580, 0.404, 0.741}, {1.000, 0.498, 0.055}, {0.549, 0.337, 0.294},
                            {0.890, 0.467, 0.761}, {0.090, 0.745, 0.812}};
constexpr int kMaxCurves = sizeof kCurveColors / sizeof kCurveColors[0];

// The page, in points: two panels side by side, the legend below them across the page.
constexpr double kMargin = 8, kPanelGap = 14, kAxisLeft = 36, kPlotTop = 22, kPlotHeight = 150;
constexpr double kBelowPlot = 30;  // tick labels and the axis label
constexpr double kLegendRow = 11, kTickSize = 6.5, kLabelSize = 7, kTitleSize = 8;

[[noreturn]] void fail(const std::string& where, const std::string& problem) {
  throw Error(where + ": " + problem);
}

double finite_number(const json& line, const std::string& key, const std::string& where) {
  const auto it = line.find(key);
  if (it == line.end()) fail(where, "missing field '" + key + "'");
  if (!it->is_number() || !std::isfinite(it->get<double>()))
    fail(where, "field '" + key + "' must be a finite number");
  return it->get<double>();
}

std::string metric_name(const std::string& metric) {
  return metric == "spl" ? "SPL" : metric == "success" ? "Success" : "Reward";
}

std::string metric_axis(const std::string& metric) {
  if (metric == "spl") return "SPL (latest training episodes)";
  if (metric == "success") return "success rate (latest training episodes)";
  return "mean reward per step";
}

std::string fixed(double value, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  const std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos) return s.substr(s[0] == '-');  // no "-0"
  return s[0] == '-' ? "\u2212" + s.substr(1) : s;  // a minus sign, not a hyphen
}

// A value axis: its range and ticks at a round step (1, 2 or 5 times a power of ten).
struct Axis {
  double lo = 0, hi = 1, step = 0.2;

  static double round_step(double span, int ticks) {
    const double raw = span / ticks, magnitude = std::pow(10, std::floor(std::log10(raw)));
    const double f = raw / magnitude;
    return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * magnitude;
  }
  // From 0 to the data's end, ticks inside.
  static Axis from_zero(double max) {
    Axis a;
    a.hi = max > 0 ? max : 1;
    a.step = round_step(a.hi, 5);
    return a;
  }
  // Widened to whole steps around the data.
  static Axis around(double min, double max) {
    if (max - min < 1e-9) {
      const double pad = std::max(0.05, std::abs(max) * 0.1);
      min -= pad, max += pad;
    }
    Axis a;
    a.step = round_step(max - min, 5);
    a.lo = std::floor(min / a.step + 1e-9) * a.step;
    a.hi = std::ceil(max / a.step - 1e-9) * a.step;
    return a;
  }
  std::vector<double> ticks() const {
    std::vector<double> t;
    for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; ++k)
      t.push_back(k * step);
    return t;
  }
  int digits() const { return std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9))); }
};

struct Panel {
  std::string title, x_label, y_label;
  Axis x, y;
  double x_unit = 1;  // log units (frames, seconds) per axis unit
  bool by_frames = true;
  double left = 0, top = 0, width = 0, height = 0;  // the plot area

  double px(double v) const { return left + (v / x_unit - x.lo) / (x.hi - x.lo) * width; }
  double py(double v) const { return top + height - (v - y.lo) / (y.hi - y.lo) * height; }
  double px(const TrainingPoint& p) const {
    return px(by_frames ? static_cast<double>(p.frames) : p.seconds);
  }
};

struct LegendEntry {
  std::string text;
  int curve = -1;  // -1: the phase-switch mark
  double width = 0;
};
constexpr double kSampleWidth = 16, kSampleGap = 3, kEntryGap = 14;

// Legend entries wrapped into rows that fit the page.
std::vector<std::vector<LegendEntry>> legend_rows(std::vector<LegendEntry> entries) {
  struct SurfaceDeleter {
    void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
  };
  struct ContextDeleter {
    void operator()(cairo_t* cr) const { cairo_destroy(cr); }
  };
  const std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1));
  const std::unique_ptr<cairo_t, ContextDeleter> cr(cairo_create(surface.get()));
  std::vector<std::vector<LegendEntry>> rows(1);
  double used = 0;
  const double room = figure::kPageWidth - 2 * kMargin;
  for (LegendEntry& e : entries) {
    e.width = kSampleWidth + kSampleGap + figure::text_width(cr.get(), e.text, kLabelSize);
    const double needed = (rows.back().empty() ? 0 : kEntryGap) + e.width;
    if (!rows.back().empty() && used + needed > room) rows.emplace_back(), used = 0;
    used += (rows.back().empty() ? 0 : kEntryGap) + e.width;
    rows.back().push_back(e);
  }
  return rows;
}

void switch_mark(cairo_t* cr, double x, double top, double bottom, const Rgb& color) {
  const double dash[] = {2.5, 2};
  cairo_save(cr);
  cairo_set_dash(cr, dash, 2, 0);
  cairo_set_line_width(cr, 0.7);
  figure::set_source(cr, color, 0.85);
  cairo_move_to(cr, x, top);
  cairo_line_to(cr, x, bottom);
  cairo_stroke(cr);
  cairo_restore(cr);
}

void draw_panel(cairo_t* cr, const Panel& p, const std::vector<TrainingCurve>& curves) {
  const double bottom = p.top + p.height, right = p.left + p.width;
  cairo_set_line_width(cr, 0.4);
  figure::set_source(cr, kGrid);
  for (double t : p.y.ticks()) {
    cairo_move_to(cr, p.left, p.py(t));
    cairo_line_to(cr, right, p.py(t));
  }
  for (double t : p.x.ticks()) {
    cairo_move_to(cr, p.px(t * p.x_unit), p.top);
    cairo_line_to(cr, p.px(t * p.x_unit), bottom);
  }
  cairo_stroke(cr);

  // The axes, outward ticks and their labels.
  figure::set_source(cr, kInk);
  cairo_set_line_width(cr, 0.6);
  cairo_move_to(cr, p.left, p.top);
  cairo_line_to(cr, p.left, bottom);
  cairo_line_to(cr, right, bottom);
  for (double t : p.y.ticks()) {
    cairo_move_to(cr, p.left - 3, p.py(t));
    cairo_line_to(cr, p.left, p.py(t));
  }
  for (double t : p.x.ticks()) {
    cairo_move_to(cr, p.px(t * p.x_unit), bottom);
    cairo_line_to(cr, p.px(t * p.x_unit), bottom + 3);
  }
  cairo_stroke(cr);
  for (double t : p.y.ticks())
    figure::text(cr, p.left - 5, p.py(t) + kTickSize * 0.35, fixed(t, p.y.digits()), kTickSize,
                 Align::right);
  for (double t : p.x.ticks())
    figure::text(cr, p.px(t * p.x_unit), bottom + 3 + kTickSize + 1.5, fixed(t, p.x.digits()),
                 kTickSize, Align::centre);
  figure::text(cr, p.left + p.width / 2, bottom + 22, p.x_label, kLabelSize, Align::centre);
  cairo_save(cr);
  cairo_translate(cr, p.left - kAxisLeft + 8, p.top + p.height / 2);
  cairo_rotate(cr, -M_PI / 2);
  figure::text(cr, 0, 0, p.y_label, kLabelSize, Align::centre);
  cairo_restore(cr);
  figure::text(cr, p.left, p.top - 7, p.title, kTitleSize, Align::left, true);

  cairo_save(cr);
  cairo_rectangle(cr, p.left, p.top - 1, p.width + 1, p.height + 1);
  cairo_clip(cr);
  for (size_t c = 0; c < curves.size(); ++c)
    if (curves[c].switch_index >= 0)
      switch_mark(cr, p.px(curves[c].points[curves[c].switch_index]), p.top, bottom,
                  kCurveColors[c]);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (size_t c = 0; c < curves.size(); ++c) {
    const auto& points = curves[c].points;
    if (points.size() == 1) {
      figure::dot(cr, p.px(points[0]), p.py(points[0].value), 1.8, kCurveColors[c]);
      continue;
    }
    cairo_move_to(cr, p.px(points[0]), p.py(points[0].value));
    for (size_t i = 1; i < points.size(); ++i)
      cairo_line_to(cr, p.px(points[i]), p.py(points[i].value));
    figure::set_source(cr, kCurveColors[c]);
    cairo_set_line_width(cr, 1.3);
    cairo_stroke(cr);
  }
  for (size_t c = 0; c < curves.size(); ++c)
    if (curves[c].switch_index >= 0) {
      const TrainingPoint& s = curves[c].points[curves[c].switch_index];
      figure::dot(cr, p.px(s), p.py(s.value), 2.2, kCurveColors[c], true);
    }
  cairo_restore(cr);
}

void draw_legend(cairo_t* cr, const std::vector<std::vector<LegendEntry>>& rows, double top) {
  for (size_t r = 0; r < rows.size(); ++r) {
    double width = 0;
    for (const LegendEntry& e : rows[r]) width += e.width;
    width += kEntryGap * (rows[r].size() - 1);
    double x = (figure::kPageWidth - width) / 2;
    const double mid = top + r * kLegendRow + kLegendRow / 2;
    for (const LegendEntry& e : rows[r]) {
      if (e.curve >= 0) {
        figure::set_source(cr, kCurveColors[e.curve]);
        cairo_set_line_width(cr, 1.6);
        cairo_move_to(cr, x, mid);
        cairo_line_to(cr, x + kSampleWidth, mid);
        cairo_stroke(cr);
      } else {
        switch_mark(cr, x + kSampleWidth / 2, mid - 4.5, mid + 4.5, kMutedInk);
        figure::dot(cr, x + kSampleWidth / 2, mid, 1.8, kMutedInk, true);
      }
      figure::set_source(cr, kInk);
      figure::text(cr, x + kSampleWidth + kSampleGap, mid + kLabelSize * 0.35, e.text, kLabelSize);
      x += e.width + kEntryGap;
    }
  }
}

}  // namespace

TrainingCurve read_training_curve(const std::string& path, const std::string& label,
                                  const std::string& metric) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail(path, "is a directory, not a training log");
  TrainingCurve curve;
  curve.label = label;
  curve.path = path;
  std::istringstream lines(read_file(path));
  const bool unit_range = metric != "reward";
  int number = 0;
  for (std::string line; std::getline(lines, line);) {
    const std::string where = path + ":" + std::to_string(++number);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      const std::string what = e.what();
      fail(where, "not valid JSON: " + what.substr(what.find("] ") + 2));
    }
    if (!j.is_object()) fail(where, "expected a JSON object");
    TrainingPoint p;
    const double frames = finite_number(j, "frames", where);
    if (!(frames >= 0 && frames <= 1e15))
      fail(where, "field 'frames' must be a count in [0, 1e15]");
    p.frames = static_cast<int64_t>(frames);
    p.seconds = finite_number(j, "seconds", where);
    if (p.seconds < 0) fail(where, "field 'seconds' must not be negative");
    p.value = finite_number(j, metric, where);
    if (unit_range && !(p.value >= 0 && p.value <= 1))
      fail(where, "field '" + metric + "' = " + j[metric].dump() + " is outside [0, 1]");
    if (j.contains("phase")) {
      const json& phase = j["phase"];
      if (!phase.is_string() || (phase != "imitation" && phase != "ppo"))
        fail(where, "field 'phase' must be \"imitation\" or \"ppo\"");
      p.imitation = phase == "imitation";
      curve.has_phase = true;
      if (!p.imitation && curve.switch_index < 0 && !curve.points.empty() &&
          curve.points.back().imitation)
        curve.switch_index = static_cast<int>(curve.points.size()) - 1;
    }
    // Success and SPL mean nothing before the policy has driven an episode to its end (while
    // cloning, the expert drives every one).
    const bool measured = !j.contains("window_episodes") || !j["window_episodes"].is_number() ||
                          j["window_episodes"].get<double>() > 0;
    if (unit_range && !measured) continue;
    curve.points.push_back(p);
  }
  if (curve.points.empty()) fail(path, "no updates logged");
  return curve;
}

fs::path draw_training_curves_figure(const TrainingCurvesFigure& o) {
  if (o.metric != "spl" && o.metric != "success" && o.metric != "reward")
    throw UsageError("--metric must be spl, success or reward, not '" + o.metric + "'");
  if (o.logs.empty()) throw UsageError("--log LABEL=PATH is required");
  if (static_cast<int>(o.logs.size()) > kMaxCurves)
    throw UsageError("at most " + std::to_string(kMaxCurves) + " --log curves");
  std::vector<std::pair<std::string, std::string>> named;
  for (const std::string& log : o.logs) {
    const size_t eq = log.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == log.size())
      throw UsageError("--log '" + log + "': expected LABEL=PATH");
    named.emplace_back(log.substr(0, eq), log.substr(eq + 1));
  }
  std::vector<TrainingCurve> curves;
  for (const auto& [label, path] : named)
    curves.push_back(read_training_curve(path, label, o.metric));

  int64_t max_frames = 0;
  double max_seconds = 0, lo = INFINITY, hi = -INFINITY;
  for (const TrainingCurve& c : curves)
    for (const TrainingPoint& p : c.points) {
      max_frames = std::max(max_frames, p.frames);
      max_seconds = std::max(max_seconds, p.seconds);
      lo = std::min(lo, p.value), hi = std::max(hi, p.value);
    }
  // A rate's axis runs a little past 0 and 1, so that a curve at either end stays off the axes.
  const Axis y = o.metric == "reward" ? Axis::around(lo, hi) : Axis{-0.03, 1.03, 0.2};
  const bool millions = max_frames >= 1000000;
  const std::string name = metric_name(o.metric);
  const double panel_width = (figure::kPageWidth - 2 * kMargin - kPanelGap) / 2;
  Panel by_frames;
  by_frames.title = name + " against frames";
  by_frames.x_label = millions ? "frames (millions)" : "frames (thousands)";
  by_frames.y_label = metric_axis(o.metric);
  by_frames.x_unit = millions ? 1e6 : 1e3;
  by_frames.x = Axis::from_zero(max_frames / by_frames.x_unit);
  by_frames.y = y;
  by_frames.left = kMargin + kAxisLeft;
  by_frames.top = kPlotTop;
  by_frames.width = panel_width - kAxisLeft - 4;
  by_frames.height = kPlotHeight;
  Panel by_time = by_frames;
  by_time.title = name + " against wall-clock time";
  by_time.x_label = "wall-clock time (minutes)";
  by_time.x_unit = 60;
  by_time.x = Axis::from_zero(max_seconds / 60);
  by_time.by_frames = false;
  by_time.left += panel_width + kPanelGap;

  std::vector<LegendEntry> entries;
  bool any_switch = false;
  for (size_t c = 0; c < curves.size(); ++c) {
    const TrainingCurve& curve = curves[c];
    const bool only_imitation =
        curve.has_phase && std::all_of(curve.points.begin(), curve.points.end(),
                                       [](const TrainingPoint& p) { return p.imitation; });
    entries.push_back(
        {curve.label + (only_imitation ? " (imitation only)" : ""), static_cast<int>(c)});
    any_switch = any_switch || curve.switch_index >= 0;
  }
  if (any_switch) entries.push_back({"imitation (BC + DAgger) ends, PPO begins", -1});
  const auto rows = legend_rows(entries);
  const double legend_top = kPlotTop + kPlotHeight + kBelowPlot;
  const double height = legend_top + rows.size() * kLegendRow + kMargin;

  auto draw = [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    draw_panel(cr, by_frames, curves);
    draw_panel(cr, by_time, curves);
    draw_legend(cr, rows, legend_top);
  };
  // write_figure creates the base's directory, which a bare name lacks.
  fs::path base = o.out;
  if (base.parent_path().empty()) base = fs::path(".") / base;
  figure::write_figure(base, figure::kPageWidth, height, figure::kPrintDpi, draw);
  std::printf("wrote %s.{pdf,svg,png} from %zu log(s)\n", base.c_str(), curves.size());
  return base;
}

}  // namespace unscene
