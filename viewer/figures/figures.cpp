#include "viewer/figures/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "agent/presets.h"
#include "render/room_palette.h"
#include "sim/distance_field.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "viewer/cli/pose_option.h"
#include "viewer/figures/figure_canvas.h"
#include "viewer/figures/room_priors.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/composer.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using figure::Align;
using figure::MapPanel;
using figure::Rgb;

const Rgb kInk{0.08, 0.08, 0.08};
const Rgb kMutedInk{0.4, 0.4, 0.4};
const Rgb kGoalStar{1.0, 0.82, 0.1};
const Rgb kAgentOrange{1.0, 0.55, 0.0};  // the frame's agent colour
// Paths of several runs: Tableau 10 without its grey, distinct from the room tints.
const Rgb kRunColors[] = {{0.122, 0.467, 0.706}, {0.839, 0.153, 0.157}, {0.173, 0.627, 0.173},
                          {0.580, 0.404, 0.741}, {1.000, 0.498, 0.055}, {0.549, 0.337, 0.294},
                          {0.890, 0.467, 0.761}, {0.090, 0.745, 0.812}};
constexpr int kMaxRuns = sizeof kRunColors / sizeof kRunColors[0];

std::string words(RoomType type) {
  std::string name(name_of(type));
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

Rgb room_rgb(RoomType type) {
  const Rgb8 c = room_color(type);
  return {c.r / 255.0, c.g / 255.0, c.b / 255.0};
}

bool is_target_type(RoomType type) { return static_cast<int>(type) < kNumTargetTypes; }

std::string fixed(double value, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

void frame_box(cairo_t* cr, double x, double y, double width, double height) {
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  cairo_set_line_width(cr, 0.5);
  cairo_rectangle(cr, x, y, width, height);
  cairo_stroke(cr);
}

// The largest size up to `size` at which `s` fits in `width`.
double fitted(cairo_t* cr, const std::string& s, double width, double size, bool bold = false) {
  const double w = figure::text_width(cr, s, size, bold);
  return w <= width ? size : size * width / w;
}

// A figure's title line: `main` in bold on the left, `aside` on the right where it fits.
void title_line(cairo_t* cr, double left, double right, double y, const std::string& main,
                const std::string& aside) {
  const double size = fitted(cr, main, right - left, 7, true);
  figure::set_source(cr, kInk);
  figure::text(cr, left, y, main, size, Align::left, true);
  const double used = figure::text_width(cr, main, size, true);
  if (used + 8 + figure::text_width(cr, aside, 6) > right - left) return;
  figure::set_source(cr, kMutedInk);
  figure::text(cr, right, y, aside, 6, Align::right);
}

void square(cairo_t* cr, double x, double y, double half, const Rgb& fill) {
  cairo_rectangle(cr, x - half, y - half, 2 * half, 2 * half);
  figure::set_source(cr, fill);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_set_line_width(cr, std::max(0.3, half * 0.35));
  cairo_stroke(cr);
}

// Strokes the current path in `color` over a wider white casing, which keeps a line
// readable over any map and apart from the lines it crosses.
void cased_stroke(cairo_t* cr, const Rgb& color, double width, double casing) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_set_line_width(cr, casing);
  cairo_stroke_preserve(cr);
  figure::set_source(cr, color);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

// The page both episode figures share: a title line, then the house across a column.
struct EpisodeMapPage {
  static constexpr double margin = 6, title = 12;
  double width = figure::kColumnWidth, map_width = 0, map_height = 0, top = margin + title;

  explicit EpisodeMapPage(const MapGrid& g)
      : map_width(figure::kColumnWidth - 2 * margin),
        map_height(std::min(map_width * 1.1, map_width * g.rows / g.cols)) {}
  double map_bottom() const { return top + map_height; }

  // Paints the page white, writes the title and clips to the map: returns the map's panel.
  // Close with end_map.
  MapPanel begin_map(cairo_t* cr, const Episode& e, const MapGrid& g) const {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    title_line(cr, margin, width - margin, margin + 7,
               "episode " + e.episode_id + ": to the nearest " + words(e.target) +
                   ", l = " + fixed(e.geodesic_distance, 2) + " m",
               "house " + e.scene_id);
    cairo_save(cr);
    cairo_rectangle(cr, margin, top, map_width, map_height);
    cairo_clip(cr);
    return MapPanel::fit(g, margin, top, map_width, map_height);
  }
  void end_map(cairo_t* cr) const {
    cairo_restore(cr);
    frame_box(cr, margin, top, map_width, map_height);
  }
};

// Each room's type written where the room is widest (the cell farthest from its walls).
void room_names(cairo_t* cr, const MapPanel& panel, const House& house, double size) {
  const TopDownMaps& maps = house.topdown;
  const MapGrid& g = maps.grid;
  const auto& rooms = house.plan().rooms;
  std::vector<double> best(rooms.size(), 0);
  std::vector<Vec2> where(rooms.size(), Vec2::Zero());
  for (int row = 1; row < g.rows; row += 3)
    for (int col = 1; col < g.cols; col += 3) {
      const int room = maps.room[g.index({row, col})];
      if (room < 0) continue;
      const Vec2 p = g.cell_to_world({row, col});
      const double d = distance_to_boundary(rooms[room].polygon, p);
      if (d > best[room]) best[room] = d, where[room] = p;
    }
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
  for (size_t r = 0; r < rooms.size(); ++r) {
    const std::string name = words(rooms[r].type);
    // Only where the name fits across the room's widest part.
    if (figure::text_width(cr, name, size) > 2 * best[r] * panel.points_per_metre()) continue;
    figure::text(cr, panel.to_x(where[r].x()), panel.to_y(where[r].y()) + size * 0.35, name, size,
                 Align::centre);
  }
}

// Adds to the current path the cell edges between cells of different labels, merged into
// runs along rows and columns; a negative label with `skip_negative` draws no edge.
void cell_boundaries(cairo_t* cr, const MapPanel& panel, const std::vector<int>& label,
                     bool skip_negative) {
  const MapGrid& g = panel.grid;
  auto differs = [&](int a, int b) {
    if (skip_negative && (label[a] < 0 || label[b] < 0)) return false;
    return label[a] != label[b];
  };
  const double m = g.metres_per_cell;
  for (int row = 1; row < g.rows; ++row) {  // horizontal edges above each row
    int run = -1;
    for (int col = 0; col <= g.cols; ++col) {
      const bool edge = col < g.cols && differs(g.index({row - 1, col}), g.index({row, col}));
      if (edge && run < 0) run = col;
      if (!edge && run >= 0) {
        const double z = g.origin_z + row * m;
        cairo_move_to(cr, panel.to_x(g.origin_x + run * m), panel.to_y(z));
        cairo_line_to(cr, panel.to_x(g.origin_x + col * m), panel.to_y(z));
        run = -1;
      }
    }
  }
  for (int col = 1; col < g.cols; ++col) {  // vertical edges left of each column
    int run = -1;
    for (int row = 0; row <= g.rows; ++row) {
      const bool edge = row < g.rows && differs(g.index({row, col - 1}), g.index({row, col}));
      if (edge && run < 0) run = row;
      if (!edge && run >= 0) {
        const double x = g.origin_x + col * m;
        cairo_move_to(cr, panel.to_x(x), panel.to_y(g.origin_z + run * m));
        cairo_line_to(cr, panel.to_x(x), panel.to_y(g.origin_z + row * m));
        run = -1;
      }
    }
  }
}

void polyline(cairo_t* cr, const MapPanel& panel, const std::vector<Vec3>& points) {
  for (size_t i = 0; i < points.size(); ++i) {
    const double x = panel.to_x(points[i].x()), y = panel.to_y(points[i].z());
    if (i == 0)
      cairo_move_to(cr, x, y);
    else
      cairo_line_to(cr, x, y);
  }
}

// A legend entry: a symbol drawn by `symbol` at (x, y), then its words; returns the x after.
double legend_entry(cairo_t* cr, double x, double y, double size, const std::string& words,
                    const std::function<void(double, double)>& symbol) {
  symbol(x + size * 0.6, y - size * 0.33);
  figure::set_source(cr, kInk);
  figure::text(cr, x + size * 1.5, y, words, size);
  return x + size * 1.5 + figure::text_width(cr, words, size) + size * 1.4;
}

double viridis_bar(cairo_t* cr, double x, double y, double width, double height) {
  for (int i = 0; i < 100; ++i) {
    figure::set_source(cr, figure::viridis(i / 99.0));
    cairo_rectangle(cr, x + i * width / 100, y, width / 100 + 0.05, height);
    cairo_fill(cr);
  }
  return x + width;
}

const Episode& find_episode(const std::vector<Episode>& episodes, const std::string& id,
                            const std::string& source) {
  for (const Episode& e : episodes)
    if (e.episode_id == id) return e;
  throw Error(source + ": no episode '" + id + "' (the file has " +
              std::to_string(episodes.size()) + " episodes" +
              (episodes.empty()
                   ? ""
                   : ", ids " + episodes.front().episode_id + " .. " + episodes.back().episode_id) +
              ")");
}

void print_written(const fs::path& base, const std::string& what) {
  std::printf("wrote %s.{pdf,svg,png}%s\n", base.c_str(), what.c_str());
}

}  // namespace

fs::path draw_priors_figure(const PriorsFigure& o) {
  if (o.cells < 4 || o.cells > 512) throw UsageError("--cells must be in [4, 512]");
  const HouseSet set(o.houses);
  std::vector<HousePlan> plans;
  for (const std::string& id : set.ids())
    plans.push_back(load_house_plan(set.dir() / (id + ".house.json")));
  if (plans.empty()) throw Error(o.houses + ": no *.house.json plans");
  const RoomPriors priors = room_priors(plans, o.cells);
  if (priors.houses == 0) throw Error(o.houses + ": no house has a kitchen");

  const double margin = 10, gap = 8, title = 14, legend = 26;
  const double panel = (figure::kPageWidth - 2 * margin - 4 * gap) / kNumTargetTypes;
  const double height = margin + title + panel + legend + margin;
  float top = 0;
  for (const auto& d : priors.density)
    for (float v : d) top = std::max(top, v);
  std::array<Image, kNumTargetTypes> maps;
  for (int t = 0; t < kNumTargetTypes; ++t) {
    const int n = priors.cells;
    maps[t].width = maps[t].height = n;
    maps[t].rgb.resize(static_cast<size_t>(n) * n * 3);
    for (int i = 0; i < n * n; ++i) {
      const Rgb c = figure::viridis(priors.density[t][i] / top);
      maps[t].rgb[3 * i] = static_cast<uint8_t>(std::lround(c.r * 255));
      maps[t].rgb[3 * i + 1] = static_cast<uint8_t>(std::lround(c.g * 255));
      maps[t].rgb[3 * i + 2] = static_cast<uint8_t>(std::lround(c.b * 255));
    }
  }
  auto draw = [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    for (int t = 0; t < kNumTargetTypes; ++t) {
      const double x0 = margin + t * (panel + gap), y0 = margin + title;
      figure::paint_image(cr, maps[t], x0, y0, panel, panel);
      frame_box(cr, x0, y0, panel, panel);
      figure::set_source(cr, kInk);
      figure::text(cr, x0 + panel / 2, margin + 9, words(static_cast<RoomType>(t)), 8,
                   Align::centre);
    }
    const double bx = margin, by = margin + title + panel + 8, bh = 6;
    viridis_bar(cr, bx, by, 120, bh);
    figure::set_source(cr, kInk);
    figure::text(cr, bx, by + bh + 9, "0", 6.5);
    figure::text(cr, bx + 60, by + bh + 9, "share of houses", 6.5, Align::centre);
    figure::text(cr, bx + 120, by + bh + 9, fixed(top, 2), 6.5, Align::right);
    figure::text(cr, figure::kPageWidth - margin, by + bh + 9,
                 std::to_string(priors.houses) +
                     " houses, scaled and mirrored so that the kitchen lies bottom-left",
                 6.5, Align::right);
  };
  const fs::path base = fs::path(o.out) / "priors";
  figure::write_figure(base, figure::kPageWidth, height, figure::kPrintDpi, draw);
  print_written(base, " from " + std::to_string(priors.houses) + " houses");
  return base;
}

fs::path draw_crops_figure(const CropsFigure& o) {
  const auto house = House::build(load_house_plan(o.house));
  const Pose pose = chosen_pose(*house, o.house, o.position, o.yaw_deg, o.seed);
  const EgoCropSettings settings;
  const auto crops = ego_crops(house->topdown, pose, settings);
  const Image plan = figure::plan_image(house->topdown, is_target_type);

  const double margin = 8, gap = 6, title = 12, legend = 24;
  const double panel =
      (figure::kPageWidth - 2 * margin - kNumTargetTypes * gap) / (kNumTargetTypes + 1);
  const double top = margin + title, height = top + panel + legend + margin;
  const auto room = house->scene.room_at(pose.position);
  auto draw = [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    // The house from above with the agent and its field of view.
    cairo_save(cr);
    cairo_rectangle(cr, margin, top, panel, panel);
    cairo_clip(cr);
    const MapGrid& g = house->topdown.grid;
    const MapPanel map = MapPanel::fit(g, margin, top, panel, panel);
    map.paint(cr, plan, g);
    const Vec3 f = pose.forward();
    const double ax = map.to_x(pose.position.x()), ay = map.to_y(pose.position.z());
    const double heading = std::atan2(f.z(), f.x()), reach = 2.5 * map.points_per_metre();
    cairo_move_to(cr, ax + reach * std::cos(heading - M_PI / 4),
                  ay + reach * std::sin(heading - M_PI / 4));
    cairo_line_to(cr, ax, ay);
    cairo_line_to(cr, ax + reach * std::cos(heading + M_PI / 4),
                  ay + reach * std::sin(heading + M_PI / 4));
    figure::set_source(cr, kInk);
    cairo_set_line_width(cr, 0.4);
    cairo_stroke(cr);
    figure::agent_arrow(cr, ax, ay, heading, panel * 0.035, kAgentOrange);
    cairo_restore(cr);
    frame_box(cr, margin, top, panel, panel);
    figure::set_source(cr, kInk);
    figure::text(cr, margin + panel / 2, margin + 8, "house " + house->plan().id, 7, Align::centre);
    // The crops, agent at the centre facing up.
    for (int t = 0; t < kNumTargetTypes; ++t) {
      const double x0 = margin + (t + 1) * (panel + gap);
      const RoomType type = static_cast<RoomType>(t);
      figure::paint_image(cr, crop_image(crops[t], settings.cells, type), x0, top, panel, panel);
      frame_box(cr, x0, top, panel, panel);
      figure::agent_arrow(cr, x0 + panel / 2, top + panel / 2, -M_PI / 2, panel * 0.04,
                          kAgentOrange);
      figure::set_source(cr, kInk);
      figure::text(cr, x0 + panel / 2, margin + 8, words(type), 7, Align::centre);
    }
    // The class legend.
    const double size = 6.5, y = top + panel + 12;
    auto swatch = [&](const Rgb& c) {
      return [&, c](double x, double sy) {
        cairo_rectangle(cr, x - 3, sy - 3, 6, 6);
        figure::set_source(cr, c);
        cairo_fill(cr);
        frame_box(cr, x - 3, sy - 3, 6, 6);
      };
    };
    double x = margin;
    x = legend_entry(cr, x, y, size, "outside the house",
                     swatch({250 / 255.0, 250 / 255.0, 250 / 255.0}));
    x = legend_entry(cr, x, y, size, "inside the house, another type",
                     swatch({150 / 255.0, 150 / 255.0, 150 / 255.0}));
    x = legend_entry(cr, x, y, size, "inside a room of the column's type",
                     [&](double sx, double sy) {
                       for (int t = 0; t < kNumTargetTypes; ++t) {
                         figure::set_source(cr, room_rgb(static_cast<RoomType>(t)));
                         cairo_rectangle(cr, sx - 3 + t * 1.2, sy - 3, 1.25, 6);
                         cairo_fill(cr);
                       }
                       frame_box(cr, sx - 3, sy - 3, 6, 6);
                     });
    legend_entry(cr, x, y, size, "agent, and its 90\xc2\xb0 field of view on the house",
                 [&](double sx, double sy) {
                   figure::agent_arrow(cr, sx, sy, -M_PI / 2, 2.6, kAgentOrange);
                 });
    figure::set_source(cr, kMutedInk);
    char note[96];
    std::snprintf(note, sizeof note,
                  "egocentric crops: %.0f m \xc3\x97 %.0f m, %d \xc3\x97 %d cells", settings.size_m,
                  settings.size_m, settings.cells, settings.cells);
    figure::text(cr, figure::kPageWidth - margin, y + 9, note, size, Align::right);
  };
  const fs::path base = fs::path(o.out) / "crops";
  figure::write_figure(base, figure::kPageWidth, height, figure::kPrintDpi, draw);
  char pose_text[160];
  std::snprintf(pose_text, sizeof pose_text, " at (%.3f, %.3f, %.3f) yaw %.1f deg in %s",
                pose.position.x(), pose.position.y(), pose.position.z(), pose.yaw * 180 / M_PI,
                room ? words(house->plan().rooms[*room].type).c_str() : "no room");
  print_written(base, pose_text);
  return base;
}

std::vector<std::string> default_run_labels(const std::vector<std::string>& runs,
                                            const std::vector<std::string>& preset_labels) {
  std::vector<std::string> names;  // EVAL of EVAL/runs/PRESET-HASH, else the directory
  for (const std::string& run : runs) {
    const fs::path dir = fs::path(run).lexically_normal();
    const fs::path path = dir.has_filename() ? dir : dir.parent_path();
    const fs::path parent = path.parent_path();
    const bool in_eval = parent.filename() == "runs" && parent.has_parent_path();
    names.push_back((in_eval ? parent.parent_path() : path).filename().string());
  }
  std::vector<std::string> labels = preset_labels;
  for (size_t i = 0; i < runs.size(); ++i) {
    // The other runs of this preset, and whether one of them has this run's name.
    bool shared_preset = false, shared_name = false;
    for (size_t j = 0; j < runs.size(); ++j) {
      if (j == i || preset_labels[j] != preset_labels[i]) continue;
      shared_preset = true;
      shared_name = shared_name || names[j] == names[i];
    }
    if (shared_preset) labels[i] += " (" + (shared_name ? runs[i] : names[i]) + ")";
  }
  return labels;
}

fs::path draw_trajectories_figure(const TrajectoriesFigure& o) {
  if (o.runs.empty()) throw UsageError("--runs needs at least one run directory");
  if (static_cast<int>(o.runs.size()) > kMaxRuns)
    throw UsageError("--runs takes at most " + std::to_string(kMaxRuns) + " runs");
  if (!o.labels.empty() && o.labels.size() != o.runs.size())
    throw UsageError("--labels needs one label per run (" + std::to_string(o.runs.size()) +
                     " runs, " + std::to_string(o.labels.size()) + " labels)");
  std::vector<EpisodeRecord> records;
  std::vector<std::string> labels = o.labels;
  for (size_t i = 0; i < o.runs.size(); ++i) {
    records.push_back(load_run_record(o.runs[i], o.episode));
    if (o.labels.empty()) labels.push_back(paper_label(run_preset(o.runs[i])));
    const Episode& a = records.front().episode;
    const Episode& b = records.back().episode;
    if (a.scene_id != b.scene_id || (a.start_position - b.start_position).norm() > 1e-6 ||
        a.target != b.target)
      throw Error(o.runs[i] + ": episode '" + o.episode + "' is not the episode of " + o.runs[0] +
                  " (house " + b.scene_id + ", target " + std::string(name_of(b.target)) +
                  " against house " + a.scene_id + ", target " + std::string(name_of(a.target)) +
                  ")");
  }
  if (o.labels.empty()) labels = default_run_labels(o.runs, labels);
  const Episode& e = records.front().episode;
  const HouseSet set(o.houses.empty() ? run_houses_dir(o.runs.front()) : o.houses);
  const House& house = set.get(e.scene_id);
  const MapGrid& g = house.topdown.grid;
  const Image plan =
      figure::plan_image(house.topdown, [&](RoomType type) { return type == e.target; });

  const EpisodeMapPage page(g);
  const double margin = page.margin, width = page.width, size = 6, row = 9;
  const double legend_top = page.map_bottom() + 10;
  const double height = legend_top + row * (records.size() + 1) + margin;
  auto draw = [&](cairo_t* cr) {
    const MapPanel map = page.begin_map(cr, e, g);
    map.paint(cr, plan, g);
    room_names(cr, map, house, 4.5);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (size_t i = 0; i < records.size(); ++i) {
      std::vector<Vec3> path;
      for (const StepRecord& s : records[i].steps) path.push_back(s.pose.position);
      cairo_new_path(cr);
      polyline(cr, map, path);
      cased_stroke(cr, kRunColors[i], 1.1, 2.0);
    }
    for (size_t i = 0; i < records.size(); ++i) {
      // Each point once: the agent keeps one for k steps.
      std::vector<Vec3> points;
      for (const StepRecord& s : records[i].steps)
        if (s.predicted_point &&
            (points.empty() || (points.back() - *s.predicted_point).norm() > 1e-6))
          points.push_back(*s.predicted_point);
      for (const Vec3& p : points)
        figure::dot(cr, map.to_x(p.x()), map.to_y(p.z()), 1.3, kRunColors[i], true);
      const Vec3& end = records[i].steps.back().pose.position;
      figure::dot(cr, map.to_x(end.x()), map.to_y(end.z()), 2.0, kRunColors[i]);
    }
    square(cr, map.to_x(e.start_position.x()), map.to_y(e.start_position.z()), 2.2, kInk);
    figure::star(cr, map.to_x(e.goal_position().x()), map.to_y(e.goal_position().z()), 4.2,
                 kGoalStar);
    page.end_map(cr);

    // One row a run: its line and label, and on the right how the episode ended.
    for (size_t i = 0; i < records.size(); ++i) {
      const EpisodeMetrics& m = records[i].metrics;
      const double y = legend_top + row * i + size;
      std::string ending(name_of(m.outcome));
      std::replace(ending.begin(), ending.end(), '_', ' ');
      ending = m.success ? "\xe2\x9c\x93 SPL " + fixed(m.spl, 2) : "\xe2\x9c\x97 " + ending;
      figure::set_source(cr, kRunColors[i]);
      cairo_set_line_width(cr, 1.1);
      cairo_move_to(cr, margin, y - size * 0.33);
      cairo_line_to(cr, margin + size * 1.2, y - size * 0.33);
      cairo_stroke(cr);
      const double right = width - margin, status = figure::text_width(cr, ending, size);
      figure::set_source(cr, kInk);
      figure::text(cr, right, y, ending, size, Align::right);
      const double left = margin + size * 1.6, room = right - status - 6 - left;
      figure::text(cr, left, y, labels[i], fitted(cr, labels[i], room, size));
    }
    double x = margin;
    const double y = legend_top + row * records.size() + size;
    x = legend_entry(cr, x, y, size, "start",
                     [&](double sx, double sy) { square(cr, sx, sy, 2.2, kInk); });
    x = legend_entry(cr, x, y, size, "P_GT",
                     [&](double sx, double sy) { figure::star(cr, sx, sy, 3.4, kGoalStar); });
    x = legend_entry(cr, x, y, size, "predicted points",
                     [&](double sx, double sy) { figure::dot(cr, sx, sy, 1.3, kMutedInk, true); });
    x = legend_entry(cr, x, y, size, "end",
                     [&](double sx, double sy) { figure::dot(cr, sx, sy, 2.0, kMutedInk); });
    legend_entry(cr, x, y, size, "target rooms", [&](double sx, double sy) {
      const Rgb8 c = room_color(e.target);
      cairo_rectangle(cr, sx - 3, sy - 3, 6, 6);
      cairo_set_source_rgb(cr, (c.r + 510) / 765.0, (c.g + 510) / 765.0, (c.b + 510) / 765.0);
      cairo_fill(cr);
      frame_box(cr, sx - 3, sy - 3, 6, 6);
    });
  };
  const fs::path base = fs::path(o.out) / ("trajectories_" + o.episode);
  figure::write_figure(base, width, height, figure::kPrintDpi, draw);
  print_written(base,
                " (" + std::to_string(records.size()) + " runs of episode " + o.episode + ")");
  return base;
}

fs::path draw_frame_figure(const FrameFigure& o) {
  if (o.scale < 1 || o.scale > 8) throw UsageError("--scale must lie in [1, 8]");
  const EpisodeRecord record = load_run_record(o.run, o.episode);
  const int last = static_cast<int>(record.steps.size());
  if (o.step < 0 || o.step > last)
    throw Error(o.run + ": episode '" + o.episode + "' has frames 0 .. " + std::to_string(last) +
                " (" + std::to_string(last) + " is the final frame), not " +
                std::to_string(o.step));
  const HouseSet set(o.houses.empty() ? run_houses_dir(o.run) : o.houses);
  ComposerSettings settings;
  settings.scale = o.scale;
  Composer composer(set.get(record.episode.scene_id), record, settings);
  const FrameDescription frame = composer.describe(o.step);
  const double k = figure::kPageWidth / frame.width;
  const fs::path base = fs::path(o.out) / ("frame_" + o.episode + "_" + std::to_string(o.step));
  // The PNG keeps the frame's own pixels: one frame pixel to one PNG pixel.
  figure::write_figure(base, figure::kPageWidth, frame.height * k, 72 / k, [&](cairo_t* cr) {
    cairo_scale(cr, k, k);
    figure::draw_frame(cr, frame);
  });
  print_written(base, " (" + std::to_string(frame.width) + " x " + std::to_string(frame.height) +
                          " px, " + fixed(frame.width / (figure::kPageWidth / 72), 0) +
                          " dpi at 7 in)");
  return base;
}

fs::path draw_target_point_figure(const TargetPointFigure& o) {
  if (o.episodes.empty() == o.run.empty())
    throw UsageError("give the episode's source: --episodes FILE or --run DIR (one of them)");
  const auto house = House::build(load_house_plan(o.house));
  const Episode e = o.run.empty() ? find_episode(load_episodes(o.episodes), o.episode, o.episodes)
                                  : load_run_record(o.run, o.episode).episode;
  if (e.scene_id != house->plan().id)
    throw Error(o.house + ": is house '" + house->plan().id + "', but episode '" + o.episode +
                "' is in house '" + e.scene_id + "'");

  const TopDownMaps& maps = house->topdown;
  const MapGrid& g = maps.grid;
  const DistanceField field = DistanceField::from_point(house->grid, e.start_position);
  constexpr float kNone = std::numeric_limits<float>::infinity();
  std::vector<float> distance(g.size(), kNone);
  std::vector<int> room_mask(g.size(), 0), region_mask(g.size(), 0), band(g.size(), -1);
  double farthest = 0;
  for (int row = 0; row < g.rows; ++row)
    for (int col = 0; col < g.cols; ++col) {
      const int i = g.index({row, col});
      if (maps.room[i] < 0) continue;
      const Vec2 w = g.cell_to_world({row, col});
      const Vec3 p(w.x(), house->grid.height(), w.y());
      if (maps.room_types[maps.room[i]] == e.target) {
        room_mask[i] = 1;
        region_mask[i] = house->scene.in_room_of_type(p, e.target, kSuccessMargin);
      }
      if (!maps.navigable[i]) continue;
      const double d = field.at(p);
      if (!std::isfinite(d)) continue;
      distance[i] = static_cast<float>(d);
      farthest = std::max(farthest, d);
    }
  const double range = std::max(1.0, std::ceil(farthest));
  const double contour = range > 16 ? 2 : 1;  // metres between iso-distance lines
  Image field_image = figure::plan_image(maps, [](RoomType) { return false; });
  for (int i = 0; i < g.size(); ++i) {
    if (!std::isfinite(distance[i])) continue;
    band[i] = static_cast<int>(distance[i] / contour);
    const Rgb c = figure::viridis(distance[i] / range);
    field_image.rgb[3 * i] = static_cast<uint8_t>(std::lround(c.r * 255));
    field_image.rgb[3 * i + 1] = static_cast<uint8_t>(std::lround(c.g * 255));
    field_image.rgb[3 * i + 2] = static_cast<uint8_t>(std::lround(c.b * 255));
  }
  const ShortestPath path = house->navmesh.shortest_path(e.start_position, e.goal_position());
  const Rgb target = room_rgb(e.target);

  const EpisodeMapPage page(g);
  const double margin = page.margin, width = page.width, size = 6;
  const double bar_top = page.map_bottom() + 8;
  const double legend_y = bar_top + 5 + 16, height = legend_y + 10 + margin;
  auto draw = [&](cairo_t* cr) {
    const MapPanel map = page.begin_map(cr, e, g);
    map.paint(cr, field_image, g);
    cairo_new_path(cr);
    cell_boundaries(cr, map, band, true);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.45);
    cairo_set_line_width(cr, 0.3);
    cairo_stroke(cr);
    // The target rooms (dashed) and the regions success needs, shrunk by the margin.
    cairo_new_path(cr);
    cell_boundaries(cr, map, room_mask, false);
    const double dash[] = {1.6, 1.2};
    cairo_set_dash(cr, dash, 2, 0);
    figure::set_source(cr, kInk);
    cairo_set_line_width(cr, 0.5);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_new_path(cr);
    cell_boundaries(cr, map, region_mask, false);
    cased_stroke(cr, target, 0.9, 1.6);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_new_path(cr);
    polyline(cr, map, path.points);
    cased_stroke(cr, kInk, 0.7, 1.8);
    for (size_t k = 1; k < e.goals.size(); ++k)
      figure::star(cr, map.to_x(e.goals[k].position.x()), map.to_y(e.goals[k].position.z()), 2.6,
                   {1, 1, 1});
    const Vec3 f = e.start_pose().forward();
    figure::agent_arrow(cr, map.to_x(e.start_position.x()), map.to_y(e.start_position.z()),
                        std::atan2(f.z(), f.x()), 2.6, {1, 1, 1}, kInk);
    figure::star(cr, map.to_x(e.goal_position().x()), map.to_y(e.goal_position().z()), 4.2,
                 kGoalStar);
    page.end_map(cr);

    // The colour bar of geodesic distance from the start.
    const double bar_width = 140;
    viridis_bar(cr, margin, bar_top, bar_width, 5);
    figure::set_source(cr, kInk);
    figure::text(cr, margin, bar_top + 12, "0", size);
    figure::text(cr, margin + bar_width / 2, bar_top + 12, "geodesic distance from the start", size,
                 Align::centre);
    figure::text(cr, margin + bar_width, bar_top + 12, fixed(range, 0) + " m", size, Align::right);
    figure::set_source(cr, kMutedInk);
    figure::text(cr, margin + bar_width + 6, bar_top + 5, "lines every " + fixed(contour, 0) + " m",
                 size);
    double x = margin;
    x = legend_entry(cr, x, legend_y, size, "start", [&](double sx, double sy) {
      figure::agent_arrow(cr, sx, sy, -M_PI / 2, 2.2, {1, 1, 1}, kInk);
    });
    x = legend_entry(cr, x, legend_y, size, "P_GT",
                     [&](double sx, double sy) { figure::star(cr, sx, sy, 3.4, kGoalStar); });
    x = legend_entry(cr, x, legend_y, size, "shortest path", [&](double sx, double sy) {
      figure::set_source(cr, kInk);
      cairo_set_line_width(cr, 0.7);
      cairo_move_to(cr, sx - 4, sy);
      cairo_line_to(cr, sx + 4, sy);
      cairo_stroke(cr);
    });
    x = legend_entry(cr, x, legend_y, size, words(e.target), [&](double sx, double sy) {
      const double d[] = {1.6, 1.2};
      cairo_set_dash(cr, d, 2, 0);
      figure::set_source(cr, kInk);
      cairo_set_line_width(cr, 0.5);
      cairo_rectangle(cr, sx - 3, sy - 3, 6, 6);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    });
    legend_entry(cr, x, legend_y, size, "shrunk by " + fixed(kSuccessMargin, 1) + " m",
                 [&](double sx, double sy) {
                   figure::set_source(cr, target);
                   cairo_set_line_width(cr, 0.9);
                   cairo_rectangle(cr, sx - 3, sy - 3, 6, 6);
                   cairo_stroke(cr);
                 });
  };
  const fs::path base = fs::path(o.out) / ("target_point_" + o.episode);
  figure::write_figure(base, width, height, figure::kPrintDpi, draw);
  print_written(base, " (l = " + fixed(e.geodesic_distance, 2) + " m, farthest " +
                          fixed(farthest, 2) + " m)");
  return base;
}

}  // namespace unscene
