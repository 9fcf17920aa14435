#include "viewer/video/composer.h"

#include <cmath>
#include <cstdio>
#include <initializer_list>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render/room_palette.h"

namespace unscene {
namespace {

constexpr Color kStart{0, 0, 200};      // Habitat's start blue
constexpr Color kGoal{200, 0, 0};       // Habitat's goal red
constexpr Color kPredicted{0, 200, 0};  // predicted point green
constexpr Color kPlan{150, 40, 200};    // the planner's path and waypoint, violet
// Two runs compared on one map: the trajectories figure's first two run colours.
constexpr Color kRunColours[] = {{31, 119, 180}, {214, 39, 40}};
constexpr Color kAgent{255, 140, 0};
constexpr Color kText{20, 20, 20};
constexpr Color kMuted{110, 110, 110};
constexpr Color kTargetMark{230, 120, 0};
constexpr double kEgoMetres = 10;  // the egocentric map's side
// The depth planner's cells: unknown, free, occupied.
constexpr Color kOccupancy[3] = {{200, 200, 200}, {255, 255, 255}, {40, 40, 40}};

Color from(Rgb8 c) { return {c.r, c.g, c.b}; }

// A room's colour on the allocentric map where it is navigable: its type's, lightened.
Color floor_tint(const Rgb8& c) {
  return {static_cast<uint8_t>((c.r + 2 * 255) / 3), static_cast<uint8_t>((c.g + 2 * 255) / 3),
          static_cast<uint8_t>((c.b + 2 * 255) / 3)};
}

// ... and where it is not (furniture, walls): its type's, darkened.
Color obstacle_tint(const Rgb8& c) {
  return {static_cast<uint8_t>(c.r / 3 + 30), static_cast<uint8_t>(c.g / 3 + 30),
          static_cast<uint8_t>(c.b / 3 + 30)};
}

std::string fmt(const char* format, double v) {
  char text[64];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

// A grey panel with a line or two on why it shows nothing (no view in the record, no
// planner to replay).
void empty_panel(FrameDescription& f, const Box& panel, int s,
                 std::initializer_list<const char*> lines) {
  f.rectangles.push_back({panel, Color{236, 236, 236}, 0, 1.0f});
  double y = panel.y + 10.0 * s;
  for (const char* line : lines) {
    f.labels.push_back({Eigen::Vector2d(panel.x + 10 * s, y), line, 13.0 * s, kMuted, false});
    y += 18.0 * s;
  }
}

}  // namespace

Image house_map_image(const TopDownMaps& maps) {
  const MapGrid& g = maps.grid;
  Image image;
  image.width = g.cols, image.height = g.rows;
  image.rgb.assign(static_cast<size_t>(g.size()) * 3, 255);
  for (int i = 0; i < g.size(); ++i) {
    if (maps.room[i] < 0) continue;
    const Rgb8 c = room_color(maps.room_types[maps.room[i]]);
    const Color tint = maps.navigable[i] ? floor_tint(c) : obstacle_tint(c);
    uint8_t* p = &image.rgb[3 * static_cast<size_t>(i)];
    p[0] = tint.r, p[1] = tint.g, p[2] = tint.b;
  }
  return image;
}

Color jet(double t) {
  t = std::clamp(t, 0.0, 1.0);
  auto channel = [](double x) {
    return static_cast<uint8_t>(255 * std::clamp(1.5 - std::abs(4 * x), 0.0, 1.0));
  };
  return {channel(t - 0.75), channel(t - 0.5), channel(t - 0.25)};
}

Color depth_color(double normalised) {
  // Viridis, sampled at nine stops and interpolated linearly between them.
  static constexpr Color kStops[] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                     {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                     {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
  const double t = std::clamp(std::isfinite(normalised) ? normalised : 1.0, 0.0, 1.0) * 8;
  const int i = std::min(7, static_cast<int>(t));
  const double a = t - i;
  auto mix = [a](uint8_t p, uint8_t q) {
    return static_cast<uint8_t>(std::lround(p + a * (q - p)));
  };
  return {mix(kStops[i].r, kStops[i + 1].r), mix(kStops[i].g, kStops[i + 1].g),
          mix(kStops[i].b, kStops[i + 1].b)};
}

struct Composer::Layout {
  int s, margin, gap;
  Box rgb, map, ego, status;
  Box points;  // the points panel, the last of row 1 where the layout has it
  Box depth, occupancy, planner_legend;  // the planner's row, where the layout has it
  std::array<Box, kNumTargetTypes> truth, belief;
  int header_y, legend_y;
  int crops_row = 0, beliefs_row = 0;  // the rows' numbers in the legend; 0 where absent
  double map_scale;                    // panel pixels per map cell
  Eigen::Vector2d map_inset;           // the map's top-left inside a map-sized panel
  Eigen::Vector2d map_offset;          // ... on the canvas, in the map panel
  double points_scale = 0;             // the points panel's pixels per map cell
  Eigen::Vector2d points_offset;       // the map's top-left on the canvas, in the points panel
  FrameLayout panels;
};

Composer::Composer(const House& house, const EpisodeRecord& record,
                   const ComposerSettings& settings)
    : Composer(&house.scene, house.topdown, record, settings) {}

Composer::Composer(const Scene* scene, const TopDownMaps& maps, const EpisodeRecord& record,
                   const ComposerSettings& settings, ViewReader views)
    : record_(record),
      settings_(settings),
      layout_(new Layout),
      maps_(maps),
      seen_(maps_.grid.size(), scene ? 0 : 1),
      views_(std::move(views)) {
  if (scene) {
    embree_ = std::make_unique<EmbreeScene>(*scene);
    fog_ = std::make_unique<FogOfWar>(*embree_, maps_.grid);
  }
  Layout& L = *layout_;
  const FrameLayout& panels = L.panels = settings.layout;
  const int s = std::max(1, settings.scale);
  L.s = s, L.margin = 8 * s, L.gap = 8 * s;
  // The points panel ends row 1, as in the paper's video. Beside the status panel the canvas
  // widens by a status panel's width (248 px with its gap at scale 1), so that both keep the
  // status panel's size; in its place (-status) the canvas keeps its width.
  const bool points_widen = panels.has(Panel::points) && panels.has(Panel::status);
  width_ = (1280 + (points_widen ? 248 : 0)) * s;
  // Rows of panels, each panel after the one before it; a row's last panel takes what width is
  // left. With the default layout this is the paper's layout (docs/video.md).
  int y = L.margin, row = 0, x = L.margin;
  auto put = [&](Panel panel, Box& box, int w) {
    if (!panels.has(panel)) return;
    box = {x, y, w, 300 * s};
    x += w + L.gap;
  };
  auto next_row = [&] {
    if (x == L.margin) return;  // nothing in it
    y += 300 * s + L.gap, x = L.margin;
    ++row;
  };
  put(Panel::rgb, L.rgb, 300 * s);
  put(Panel::map, L.map, 400 * s);
  put(Panel::ego, L.ego, 300 * s);
  put(Panel::status, L.status, panels.has(Panel::points) ? 240 * s : width_ - L.margin - x);
  put(Panel::points, L.points, width_ - L.margin - x);
  next_row();
  // The planner's row: the depth image under the RGB view, the grid at the map's size (and
  // scale) under the map, their legend in what is left.
  put(Panel::depth, L.depth, 300 * s);
  put(Panel::occupancy, L.occupancy, 400 * s);
  if (x != L.margin) L.planner_legend = {x, y, width_ - L.margin - x, 300 * s};
  next_row();
  L.header_y = y;
  const int crop = (width_ - 2 * L.margin - 4 * L.gap) / kNumTargetTypes;
  if (panels.has(Panel::crops) || panels.has(Panel::beliefs)) y += 20 * s;  // the types' names
  auto crop_row = [&](Panel panel, std::array<Box, kNumTargetTypes>& boxes, int& number) {
    if (!panels.has(panel)) return;
    for (int t = 0; t < kNumTargetTypes; ++t)
      boxes[t] = {L.margin + t * (crop + L.gap), y, crop, crop};
    number = ++row;
    y += crop + L.gap;
  };
  crop_row(Panel::crops, L.truth, L.crops_row);
  crop_row(Panel::beliefs, L.belief, L.beliefs_row);
  L.legend_y = y;
  height_ = L.legend_y + 2 * 22 * s + L.margin;  // the markers' legend, then the rooms'
  for (const auto& step : record.steps)
    has_plan_ |= settings.planner && (!step.plan.empty() || step.waypoint.has_value());
  for (const auto& step : record.steps)
    oracle_point_ &=
        step.predicted_point && (*step.predicted_point - record.episode.aim_position).norm() < 1e-3;
  height_ += height_ % 2;

  const MapGrid& g = maps_.grid;
  base_map_ = house_map_image(maps_);
  // The map keeps its scale in any panel of the map's size (the occupancy grid's too).
  const Box map_size{0, 0, 400 * s, 300 * s};
  L.map_scale = std::min(static_cast<double>(map_size.width) / g.cols,
                         static_cast<double>(map_size.height) / g.rows);
  L.map_inset = Eigen::Vector2d((map_size.width - g.cols * L.map_scale) / 2,
                                (map_size.height - g.rows * L.map_scale) / 2);
  L.map_offset = Eigen::Vector2d(L.map.x, L.map.y) + L.map_inset;
  if (panels.has(Panel::points)) {
    L.points_scale = std::min(static_cast<double>(L.points.width) / g.cols,
                              static_cast<double>(L.points.height) / g.rows);
    L.points_offset = Eigen::Vector2d(L.points.x + (L.points.width - g.cols * L.points_scale) / 2,
                                      L.points.y + (L.points.height - g.rows * L.points_scale) / 2);
  }

  CameraSettings camera;
  // The sensor's own resolution (Habitat's 256), scaled smoothly into the panel.
  camera.width = camera.height = 256 * s;
  camera.threads = settings.render_threads;
  if (scene) renderer_ = make_renderer(record.renderer, *scene, camera);
  if (scene && panels.has(Panel::occupancy) && settings.planner_run && !record.steps.empty())
    replay_ = std::make_unique<PlannerReplay>(*scene, record, *settings.planner_run);
}

Box Composer::map_panel() const { return layout_->map; }

MapCells Composer::map_cells(int frame) {
  advance_fog(std::min(frame, static_cast<int>(record_.steps.size()) - 1));
  const MapGrid& g = maps_.grid;
  MapCells out;
  out.layer = "map";
  out.rows = g.rows, out.cols = g.cols;
  const int rooms = static_cast<int>(maps_.room_types.size());
  // Per room: all its cells, its seen obstacles, its unseen floor, its unseen obstacles.
  std::vector<std::array<CellRegion, 4>> parts(rooms);
  auto halved = [](Color c) {
    return Color{static_cast<uint8_t>(c.r / 2), static_cast<uint8_t>(c.g / 2),
                 static_cast<uint8_t>(c.b / 2)};
  };
  for (int r = 0; r < rooms; ++r) {
    const RoomType type = maps_.room_types[r];
    const Rgb8 c = room_color(type);
    const Color floor = floor_tint(c);
    const Color obstacle = obstacle_tint(c);
    parts[r][0] = {"room " + std::string(name_of(type)), r, floor, {}};
    parts[r][1] = {"obstacle", r, obstacle, {}};
    parts[r][2] = {"unseen", r, halved(floor), {}};
    parts[r][3] = {"unseen obstacle", r, halved(obstacle), {}};
  }
  for (int i = 0; i < g.size(); ++i) {
    const int r = maps_.room[i];
    if (r < 0 || r >= rooms) continue;
    parts[r][0].cells.push_back(i);
    const int shade = (maps_.navigable[i] ? 0 : 1) + (seen_[i] ? 0 : 2);
    if (shade > 0) parts[r][shade].cells.push_back(i);
  }
  // Every room first, then what is drawn over them.
  for (int layer = 0; layer < 4; ++layer)
    for (auto& room : parts)
      if (!room[layer].cells.empty()) out.regions.push_back(std::move(room[layer]));
  return out;
}

Composer::~Composer() = default;

void Composer::scale_bar(FrameDescription& f, const Box& panel, double pixels_per_metre) const {
  // The round length (1, 2 or 5 times a power of ten metres) nearest below a fifth of the
  // panel's width, in its bottom-left corner on a pale ground that keeps it readable over
  // walls and rooms alike.
  const int s = layout_->s;
  const double most = panel.width / 5.0 / pixels_per_metre;
  const double base = std::pow(10.0, std::floor(std::log10(most)));
  double metres = base;
  for (double k : {2.0, 5.0})
    if (base * k <= most) metres = base * k;
  const double length = metres * pixels_per_metre;
  const double x0 = panel.x + 8.0 * s, y0 = panel.y + panel.height - 8.0 * s;
  const std::string words = fmt("%g m", metres);
  f.rectangles.push_back(
      {Box{panel.x + 3 * s, panel.y + panel.height - 21 * s,
           static_cast<int>(std::lround(length + (14 + 7.5 * words.size()) * s)), 18 * s},
       Color{255, 255, 255}, 0, 0.75f});
  Polyline bar;
  bar.name = "scale_bar";
  bar.points = {{x0, y0 - 5.0 * s}, {x0, y0}, {x0 + length, y0}, {x0 + length, y0 - 5.0 * s}};
  bar.colors = {kText};
  bar.width = 2.0 * s;
  bar.clip = panel;
  f.lines.push_back(bar);
  f.labels.push_back(
      {Eigen::Vector2d(x0 + length + 4.0 * s, y0 - 12.0 * s), words, 12.0 * s, kText, false});
}

Eigen::Vector2d Composer::map_to_panel(const Vec3& w, const Box* panel) const {
  const MapGrid& g = maps_.grid;
  const Eigen::Vector2d offset =
      panel ? Eigen::Vector2d(panel->x, panel->y) + layout_->map_inset : layout_->map_offset;
  return offset + layout_->map_scale * Eigen::Vector2d((w.x() - g.origin_x) / g.metres_per_cell,
                                                       (w.z() - g.origin_z) / g.metres_per_cell);
}

std::optional<Image> Composer::recorded_view(int step) const {
  if (!views_) return std::nullopt;
  const std::optional<std::string> png = views_(step);
  if (!png) return std::nullopt;
  const cv::Mat bytes(1, static_cast<int>(png->size()), CV_8U, const_cast<char*>(png->data()));
  const cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
  if (bgr.empty() || bgr.cols > 4096 || bgr.rows > 4096) return std::nullopt;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  Image image;
  image.width = rgb.cols, image.height = rgb.rows;
  image.rgb.assign(rgb.data, rgb.data + static_cast<size_t>(rgb.cols) * rgb.rows * 3);
  return image;
}

void Composer::advance_fog(int step) {
  if (!fog_) return;  // without a scene everything counts as seen
  // The first-seen lists are disjoint, so any step's fog is reached from any other by setting
  // or clearing the cells of the steps between: a user scrubbing back costs no ray casting.
  while (static_cast<int>(first_seen_.size()) <= step) {
    const Pose& pose = record_.steps[first_seen_.size()].pose;
    fog_->update(pose, &first_seen_.emplace_back());
  }
  for (; seen_step_ < step; ++seen_step_)
    for (uint32_t cell : first_seen_[seen_step_ + 1]) seen_[cell] = 1;
  for (; seen_step_ > step; --seen_step_)
    for (uint32_t cell : first_seen_[seen_step_]) seen_[cell] = 0;
}

FrameDescription Composer::describe(int frame_index) {
  const Layout& L = *layout_;
  const FrameLayout& panels = L.panels;
  const bool final_frame = frame_index >= static_cast<int>(record_.steps.size());
  const int k = std::min(frame_index, static_cast<int>(record_.steps.size()) - 1);
  const StepRecord& step = record_.steps[k];
  const Episode& e = record_.episode;
  const int s = L.s;
  FrameDescription f;
  f.width = width_, f.height = height_;
  advance_fog(k);

  // Row 1: the RGB view, re-rendered from the recorded pose (or the record's own view). The
  // same rendering gives the depth panel its image.
  const bool view = panels.has(Panel::rgb) || panels.has(Panel::depth);
  if (renderer_ && view) renderer_->render(step.pose, frame_);
  if (panels.has(Panel::rgb)) {
    if (renderer_) {
      f.images.push_back({"rgb", rgb_image(frame_), L.rgb, true});
    } else if (auto recorded = recorded_view(k)) {
      f.images.push_back({"rgb", std::move(*recorded), L.rgb, true});
    } else {
      empty_panel(f, L.rgb, s, {"no RGB view in this record"});
    }
  }

  // The allocentric map with fog of war: unseen cells at half brightness.
  Image fogged = base_map_;
  for (size_t i = 0; i < seen_.size(); ++i)
    if (!seen_[i] && maps_.room[i] >= 0)  // outside the house stays white
      for (int c = 0; c < 3; ++c)
        fogged.rgb[3 * i + c] = static_cast<uint8_t>(fogged.rgb[3 * i + c] / 2);
  const MapGrid& g = maps_.grid;
  const Box map_area{static_cast<int>(std::lround(L.map_offset.x())),
                     static_cast<int>(std::lround(L.map_offset.y())),
                     static_cast<int>(std::lround(g.cols * L.map_scale)),
                     static_cast<int>(std::lround(g.rows * L.map_scale))};
  if (panels.has(Panel::map)) f.images.push_back({"map", fogged, map_area, false});

  // The egocentric map: the fogged map around the agent, heading up.
  const Vec3 forward = step.pose.forward();
  const Vec3 right(std::cos(step.pose.yaw), 0, -std::sin(step.pose.yaw));
  const double ego_ppm = L.ego.width / kEgoMetres;  // panel pixels per metre
  if (panels.has(Panel::ego)) {
    // Sampled once per map cell (10 m / 5 cm = 200 samples a side); the rasteriser scales it.
    const int samples = static_cast<int>(std::lround(kEgoMetres / g.metres_per_cell));
    const double spm = samples / kEgoMetres;  // samples per metre
    Image ego;
    ego.width = ego.height = samples;
    ego.rgb.assign(static_cast<size_t>(samples) * samples * 3, 255);
    for (int v = 0; v < samples; ++v)
      for (int u = 0; u < samples; ++u) {
        const double ahead = (samples / 2.0 - v - 0.5) / spm,
                     aside = (u + 0.5 - samples / 2.0) / spm;
        const Cell c =
            g.world_to_cell(step.pose.position.x() + ahead * forward.x() + aside * right.x(),
                            step.pose.position.z() + ahead * forward.z() + aside * right.z());
        if (!g.in_bounds(c)) continue;
        const uint8_t* p = &fogged.rgb[3 * static_cast<size_t>(g.index(c))];
        uint8_t* q = &ego.rgb[3 * (static_cast<size_t>(v) * samples + u)];
        q[0] = p[0], q[1] = p[1], q[2] = p[2];
      }
    f.images.push_back({"ego", std::move(ego), L.ego, false});
  }
  auto to_ego = [&](const Vec3& w) {
    const Vec3 d = w - step.pose.position;
    return Eigen::Vector2d(L.ego.x + L.ego.width / 2.0 + d.dot(right) * ego_ppm,
                           L.ego.y + L.ego.height / 2.0 - d.dot(forward) * ego_ppm);
  };

  // Trajectories in a time ramp over the whole episode, on both maps.
  Polyline map_path, ego_path;
  map_path.name = "path", ego_path.name = "ego_path";
  map_path.width = ego_path.width = 2.0 * s;
  map_path.clip = L.map, ego_path.clip = L.ego;
  const double last = std::max<size_t>(1, record_.steps.size() - 1);
  for (int i = 0; i <= k; ++i) {
    map_path.points.push_back(map_to_panel(record_.steps[i].pose.position));
    ego_path.points.push_back(to_ego(record_.steps[i].pose.position));
    if (i > 0) map_path.colors.push_back(jet(i / last)), ego_path.colors.push_back(jet(i / last));
  }
  if (step.predicted_point && panels.has(Panel::map)) {
    // The point error: from the predicted point to P_GT.
    Polyline error_line;
    error_line.name = "point_error";
    error_line.points = {map_to_panel(*step.predicted_point), map_to_panel(e.goal_position())};
    error_line.colors = {kPredicted};
    error_line.width = 1.5 * s;
    error_line.clip = L.map;
    f.lines.push_back(error_line);
  }
  if (const EpisodeRecord* other = settings_.overlay; other && panels.has(Panel::map)) {
    // Compare mode: the two runs' paths in their colours; the other's up to the same step.
    map_path.colors = {kRunColours[0]};
    Polyline other_path;
    other_path.name = "overlay_path";
    other_path.width = 2.0 * s;
    other_path.colors = {kRunColours[1]};
    other_path.clip = L.map;
    const int j = std::min<int>(k, static_cast<int>(other->steps.size()) - 1);
    for (int i = 0; i <= j; ++i)
      other_path.points.push_back(map_to_panel(other->steps[i].pose.position));
    f.lines.push_back(other_path);
  }
  if (panels.has(Panel::map)) f.lines.push_back(map_path);
  if (panels.has(Panel::ego)) f.lines.push_back(ego_path);
  if (has_plan_) {
    // The planner's layer: the path it planned at this step, and its waypoint.
    if (step.plan.size() >= 2) {
      Polyline map_plan, ego_plan;
      map_plan.name = "plan", ego_plan.name = "ego_plan";
      map_plan.width = ego_plan.width = 2.0 * s;
      map_plan.colors = ego_plan.colors = {kPlan};
      map_plan.clip = L.map, ego_plan.clip = L.ego;
      for (const Vec3& p : step.plan) {
        map_plan.points.push_back(map_to_panel(p));
        ego_plan.points.push_back(to_ego(p));
      }
      if (panels.has(Panel::map)) f.lines.push_back(map_plan);
      if (panels.has(Panel::ego)) f.lines.push_back(ego_plan);
    }
  }

  const double marker = 5.0 * s;
  auto add_marker = [&](const std::string& name, Eigen::Vector2d at, MarkerShape shape, Color color,
                        double size, Box clip, double heading = 0) {
    if (clip.width <= 0) return;  // a panel the layout leaves out
    f.markers.push_back({name, at, shape, color, size, heading, clip});
  };
  const Vec3& start = record_.steps.front().pose.position;
  add_marker("start", map_to_panel(start), MarkerShape::square, kStart, marker, L.map);
  add_marker("goal", map_to_panel(e.goal_position()), MarkerShape::circle, kGoal, marker, L.map);
  add_marker("ego_start", to_ego(start), MarkerShape::square, kStart, marker, L.ego);
  add_marker("ego_goal", to_ego(e.goal_position()), MarkerShape::circle, kGoal, marker, L.ego);
  if (step.predicted_point) {
    add_marker("predicted", map_to_panel(*step.predicted_point), MarkerShape::circle, kPredicted,
               marker, L.map);
    add_marker("ego_predicted", to_ego(*step.predicted_point), MarkerShape::circle, kPredicted,
               marker, L.ego);
  }
  if (const EpisodeRecord* other = settings_.overlay) {
    const StepRecord& o =
        other->steps[std::min<size_t>(static_cast<size_t>(k), other->steps.size() - 1)];
    if (o.predicted_point)
      add_marker("overlay_predicted", map_to_panel(*o.predicted_point), MarkerShape::circle,
                 kRunColours[1], marker, L.map);
    add_marker("overlay_agent", map_to_panel(o.pose.position), MarkerShape::arrow, kRunColours[1],
               7.0 * s, L.map, std::atan2(o.pose.forward().z(), o.pose.forward().x()));
  }
  if (has_plan_ && step.waypoint) {
    add_marker("waypoint", map_to_panel(*step.waypoint), MarkerShape::cross, kPlan, 4.0 * s, L.map);
    add_marker("ego_waypoint", to_ego(*step.waypoint), MarkerShape::cross, kPlan, 5.0 * s, L.ego);
  }
  add_marker("agent", map_to_panel(step.pose.position), MarkerShape::arrow, kAgent, 8.0 * s, L.map,
             std::atan2(forward.z(), forward.x()));
  add_marker("ego_agent",
             Eigen::Vector2d(L.ego.x + L.ego.width / 2.0, L.ego.y + L.ego.height / 2.0),
             MarkerShape::arrow, kAgent, 7.0 * s, L.ego, -M_PI / 2);

  if (panels.has(Panel::points)) describe_points(f, step);
  for (const Box& b : {L.rgb, L.map, L.ego, L.status, L.points})
    if (b.width > 0) f.rectangles.push_back({b, Color{90, 90, 90}, std::max(1, s)});

  // The status panel.
  const double line = 20.0 * s, text = 14.0 * s;
  double y = L.status.y + 8 * s;
  auto say = [&](const std::string& words, Color color = kText, bool bold = false,
                 double size = 0) {
    f.labels.push_back(
        {Eigen::Vector2d(L.status.x + 8 * s, y), words, size > 0 ? size : text, color, bold});
    y += size > 0 ? size * 1.45 : line;
  };
  if (panels.has(Panel::status)) {
    say("episode " + e.episode_id, kText, true);
    say(e.scene_id, kMuted);
    say("target: " + std::string(name_of(e.target)), kTargetMark, true);
    say("step " + std::to_string(step.t) + " / " + std::to_string(record_.steps.size() - 1));
    say("action: " + (step.action ? std::string(name_of(*step.action)) : std::string("start")));
    say(step.collided ? "collision: yes" : "collision: no",
        step.collided ? Color{200, 0, 0} : kText);
    say("to target: " + (std::isfinite(step.geodesic_distance)
                             ? fmt("%.2f m", step.geodesic_distance)
                             : std::string("unreachable")));
    if (step.predicted_point) {
      const Vec3 d = *step.predicted_point - e.goal_position();
      say("point error: " + fmt("%.2f m", std::hypot(d.x(), d.z())));
    } else {
      say("point error: none (no point)", kMuted);
    }
    say("in: " + (step.room_type ? std::string(name_of(*step.room_type)) : std::string("no room")));
    say("l = " + fmt("%.2f m", e.geodesic_distance), kMuted);
  }
  if (final_frame && panels.has(Panel::status)) {
    const EpisodeMetrics& m = record_.metrics;
    y += 4 * s;
    say(m.success ? "SUCCESS" : "FAILED: " + std::string(name_of(m.outcome)),
        m.success ? Color{0, 150, 0} : Color{200, 0, 0}, true, 16.0 * s);
    say("SPL " + fmt("%.3f", m.spl) + "   path " + fmt("%.2f m", m.path_length));
    say("steps " + std::to_string(m.steps) + "   collisions " + std::to_string(m.collisions));
    if (m.agent_error) {
      // What the external agent did, wrapped to the panel: the two lines it has room for.
      std::string line, rest = *m.agent_error;
      int lines = 0;
      while (!rest.empty() && lines < 2) {
        const size_t fit = rest.size() <= 32 ? rest.size() : rest.rfind(' ', 32);
        const size_t cut =
            fit == std::string::npos || fit == 0 ? std::min<size_t>(32, rest.size()) : fit;
        line = rest.substr(0, cut);
        rest = rest.substr(std::min(rest.size(), cut + (cut < rest.size() && rest[cut] == ' ')));
        if (++lines == 2 && !rest.empty()) line += "...";
        say(line, Color{200, 0, 0});
      }
    }
  }

  if (panels.has(Panel::depth) || panels.has(Panel::occupancy))
    describe_planner_row(f, k, renderer_ && view);

  // Rows 2 and 3: ground-truth crops and predicted belief maps, per type.
  const bool crops_shown = panels.has(Panel::crops), beliefs_shown = panels.has(Panel::beliefs);
  const auto crops = ego_crops(maps_, step.pose);
  const int cells = EgoCropSettings{}.cells;
  // The belief maps made at this pose, from its observation: the record keeps them with the
  // step they led to (step k + 1), since an agent's maps describe the pose it acted from. At
  // the last pose the agent acted no more: its maps of the step before still hold if that
  // step was a STOP (the pose did not change), else there are none to show.
  const BeliefMaps* beliefs = nullptr;
  bool ended = false;
  if (!record_.beliefs.empty()) {
    const size_t next = static_cast<size_t>(k) + 1;
    if (next < record_.beliefs.size())
      beliefs = record_.beliefs[next] ? &*record_.beliefs[next] : nullptr;
    else if (step.action == Action::stop && record_.beliefs[k])
      beliefs = &*record_.beliefs[k];
    else
      ended = true;
  }
  for (int t = 0; t < kNumTargetTypes && (crops_shown || beliefs_shown); ++t) {
    const Color type = from(room_color(static_cast<RoomType>(t)));
    const Color classes[3] = {{250, 250, 250}, {150, 150, 150}, type};
    if (crops_shown)
      f.images.push_back({"truth_" + std::string(name_of(static_cast<RoomType>(t))),
                          crop_image(crops[t], cells, static_cast<RoomType>(t)), L.truth[t],
                          false});
    if (beliefs_shown && beliefs) {
      Image belief;
      belief.width = belief.height = beliefs->size;
      belief.rgb.resize(static_cast<size_t>(beliefs->size) * beliefs->size * 3);
      for (int row = 0; row < beliefs->size; ++row)
        for (int col = 0; col < beliefs->size; ++col) {
          double r = 0, gg = 0, b = 0;
          for (int klass = 0; klass < 3; ++klass) {
            const double p = beliefs->at(t, klass, row, col);
            r += p * classes[klass].r, gg += p * classes[klass].g, b += p * classes[klass].b;
          }
          uint8_t* q = &belief.rgb[3 * (static_cast<size_t>(row) * beliefs->size + col)];
          q[0] = static_cast<uint8_t>(std::clamp(r, 0.0, 255.0)),
          q[1] = static_cast<uint8_t>(std::clamp(gg, 0.0, 255.0)),
          q[2] = static_cast<uint8_t>(std::clamp(b, 0.0, 255.0));
        }
      f.images.push_back(
          {"belief_" + std::string(name_of(static_cast<RoomType>(t))), belief, L.belief[t], false});
    } else if (beliefs_shown) {
      f.rectangles.push_back({L.belief[t], Color{238, 238, 238}, 0});
      if (t == 0)
        f.labels.push_back({Eigen::Vector2d(L.belief[t].x + 8 * s, L.belief[t].y + 8 * s),
                            "no belief maps:", 13.0 * s, kMuted, false});
      if (t == 0)
        f.labels.push_back({Eigen::Vector2d(L.belief[t].x + 8 * s, L.belief[t].y + 26 * s),
                            ended ? "the episode ended here" : "this agent has no mapper", 13.0 * s,
                            kMuted, false});
    }
    for (const Box& b : {L.truth[t], L.belief[t]})
      if (b.width > 0) f.rectangles.push_back({b, Color{90, 90, 90}, std::max(1, s)});
    const bool target = static_cast<int>(e.target) == t;
    const Box& top = crops_shown ? L.truth[t] : L.belief[t];
    const Box& bottom = beliefs_shown ? L.belief[t] : L.truth[t];
    f.labels.push_back({Eigen::Vector2d(top.x, L.header_y),
                        (target ? "target: " : "") + std::string(name_of(static_cast<RoomType>(t))),
                        14.0 * s, target ? kTargetMark : kText, target});
    if (target) {
      const Box column{top.x - 3 * s, top.y - 3 * s, top.width + 6 * s,
                       bottom.y + bottom.height - top.y + 6 * s};
      f.rectangles.push_back({column, kTargetMark, 3 * s});
    }
    // The agent at the centre of each crop, heading up.
    for (const Box& b : {L.truth[t], L.belief[t]})
      add_marker("crop_agent", Eigen::Vector2d(b.x + b.width / 2.0, b.y + b.height / 2.0),
                 MarkerShape::arrow, kAgent, 5.0 * s, b, -M_PI / 2);
  }

  // Scale bars: on both maps and on the first crop (the crops share one scale).
  const Box& first_crop = crops_shown ? L.truth[0] : L.belief[0];
  const double crop_ppm = first_crop.width / EgoCropSettings{}.size_m;
  if (panels.has(Panel::map)) scale_bar(f, L.map, L.map_scale / g.metres_per_cell);
  if (panels.has(Panel::ego)) scale_bar(f, L.ego, ego_ppm);
  if (crops_shown || beliefs_shown) scale_bar(f, first_crop, crop_ppm);

  // The legend.
  double x = L.margin;
  const double ly = L.legend_y + 10.0 * s;
  auto legend = [&](MarkerShape shape, Color color, const std::string& words) {
    add_marker("legend", Eigen::Vector2d(x + 6 * s, ly), shape, color, 5.0 * s,
               Box{0, 0, width_, height_}, shape == MarkerShape::arrow ? -M_PI / 2 : 0);
    f.labels.push_back({Eigen::Vector2d(x + 16 * s, ly - 8 * s), words, 13.0 * s, kText, false});
    x += (16 + 8.0 * words.size() + 14) * s;
  };
  legend(MarkerShape::square, kStart, "start");
  legend(MarkerShape::circle, kGoal, "P_GT");
  // An oracle's point is the episode's aim point, not a prediction.
  legend(MarkerShape::circle, kPredicted, oracle_point_ ? "aim point (oracle)" : "predicted point");
  legend(MarkerShape::arrow, kAgent, "agent");
  if (has_plan_) legend(MarkerShape::cross, kPlan, "plan, waypoint");
  Polyline ramp;
  ramp.name = "legend_ramp";
  ramp.width = 3.0 * s;
  ramp.clip = Box{0, 0, width_, height_};
  for (int i = 0; i <= 10; ++i) {
    ramp.points.push_back(Eigen::Vector2d(x + 4.0 * s * i, ly));
    if (i > 0) ramp.colors.push_back(jet(i / 10.0));
  }
  f.lines.push_back(ramp);
  std::string rows_words = "trajectory (time)";
  if (fog_) rows_words += "   darker: unseen";
  if (L.crops_row) rows_words += "   row " + std::to_string(L.crops_row) + ": ground truth";
  if (L.beliefs_row)
    rows_words += "   row " + std::to_string(L.beliefs_row) + ": predicted belief maps";
  f.labels.push_back({Eigen::Vector2d(x + 46 * s, ly - 8 * s), rows_words, 13.0 * s, kText, false});

  // The rooms' colours on the maps, for the types this house has.
  const double ry = ly + 22.0 * s;
  f.labels.push_back({Eigen::Vector2d(L.margin, ry - 8 * s), "rooms:", 13.0 * s, kText, false});
  x = L.margin + 56.0 * s;
  for (int t = 0; t < kNumRoomTypes; ++t) {
    const RoomType type = static_cast<RoomType>(t);
    if (std::find(maps_.room_types.begin(), maps_.room_types.end(), type) == maps_.room_types.end())
      continue;
    const Box swatch{static_cast<int>(x), static_cast<int>(ry - 6 * s), 12 * s, 12 * s};
    f.rectangles.push_back({swatch, floor_tint(room_color(type)), 0, 1.0f});
    f.rectangles.push_back({swatch, Color{90, 90, 90}, 1, 1.0f});
    const std::string name(name_of(type));
    f.labels.push_back({Eigen::Vector2d(x + 16 * s, ry - 8 * s), name, 13.0 * s, kText, false});
    x += (16 + 7.5 * name.size() + 14) * s;
  }

  if (step.collided)
    f.rectangles.push_back({Box{0, 0, width_, height_}, Color{220, 0, 0}, 8 * s, 0.6f});
  return f;
}

void Composer::describe_points(FrameDescription& f, const StepRecord& step) const {
  // The whole house without the fog of war (the points are ground truth and prediction, not
  // what the agent has seen), at the scale that fits the panel, with the map's markers.
  const Layout& L = *layout_;
  const int s = L.s;
  const MapGrid& g = maps_.grid;
  const Box& panel = L.points;
  const Episode& e = record_.episode;
  auto at = [&](const Vec3& w) -> Eigen::Vector2d {
    return L.points_offset +
           L.points_scale * Eigen::Vector2d((w.x() - g.origin_x) / g.metres_per_cell,
                                            (w.z() - g.origin_z) / g.metres_per_cell);
  };
  f.images.push_back({"points_map", base_map_,
                      Box{static_cast<int>(std::lround(L.points_offset.x())),
                          static_cast<int>(std::lround(L.points_offset.y())),
                          static_cast<int>(std::lround(g.cols * L.points_scale)),
                          static_cast<int>(std::lround(g.rows * L.points_scale))},
                      false});
  if (step.predicted_point) {
    Polyline error_line;
    error_line.name = "points_error";
    error_line.points = {at(*step.predicted_point), at(e.goal_position())};
    error_line.colors = {kPredicted};
    error_line.width = 1.5 * s;
    error_line.clip = panel;
    f.lines.push_back(error_line);
  }
  const double marker = 5.0 * s;
  auto mark = [&](const std::string& name, const Vec3& w, MarkerShape shape, Color color,
                  double size, double heading = 0) {
    f.markers.push_back({name, at(w), shape, color, size, heading, panel});
  };
  mark("points_start", record_.steps.front().pose.position, MarkerShape::square, kStart, marker);
  mark("points_goal", e.goal_position(), MarkerShape::circle, kGoal, marker);
  if (step.predicted_point)
    mark("points_predicted", *step.predicted_point, MarkerShape::circle, kPredicted, marker);
  mark("points_agent", step.pose.position, MarkerShape::arrow, kAgent, 6.0 * s,
       std::atan2(step.pose.forward().z(), step.pose.forward().x()));
  scale_bar(f, panel, L.points_scale / g.metres_per_cell);

  // What the two points are, and how far apart, on a pale ground in the top-left corner.
  const std::string title = oracle_point_ ? "P_GT, aim point (oracle)" : "P_GT, predicted point";
  std::string error = "no point at this step";
  if (step.predicted_point) {
    const Vec3 d = *step.predicted_point - e.goal_position();
    error = "point error " + fmt("%.2f m", std::hypot(d.x(), d.z()));
  }
  const size_t longest = std::max(title.size(), error.size());
  f.rectangles.push_back(
      {Box{panel.x + 3 * s, panel.y + 3 * s,
           std::min(panel.width - 6 * s, static_cast<int>(std::lround((12 + 7.0 * longest) * s))),
           36 * s},
       Color{255, 255, 255}, 0, 0.8f});
  f.labels.push_back(
      {Eigen::Vector2d(panel.x + 8.0 * s, panel.y + 6.0 * s), title, 12.0 * s, kText, false});
  f.labels.push_back({Eigen::Vector2d(panel.x + 8.0 * s, panel.y + 22.0 * s), error, 12.0 * s,
                      step.predicted_point ? kText : kMuted, false});
}

void Composer::describe_planner_row(FrameDescription& f, int k, bool rendered) {
  const Layout& L = *layout_;
  const int s = L.s;
  const MapGrid& g = maps_.grid;
  auto title = [&](const Box& panel, const std::string& words) {
    f.rectangles.push_back(
        {Box{panel.x + 3 * s, panel.y + 3 * s,
             static_cast<int>(std::lround((12 + 7.0 * words.size()) * s)), 19 * s},
         Color{255, 255, 255}, 0, 0.8f});
    f.labels.push_back(
        {Eigen::Vector2d(panel.x + 8.0 * s, panel.y + 6.0 * s), words, 12.0 * s, kText, false});
  };
  if (L.depth.width > 0) {
    if (rendered) {
      Image depth;
      depth.width = frame_.width, depth.height = frame_.height;
      depth.rgb.resize(frame_.depth.size() * 3);
      for (size_t i = 0; i < frame_.depth.size(); ++i) {
        const Color c = depth_color(frame_.depth[i]);
        depth.rgb[3 * i] = c.r, depth.rgb[3 * i + 1] = c.g, depth.rgb[3 * i + 2] = c.b;
      }
      f.images.push_back({"depth", std::move(depth), L.depth, true});
      title(L.depth, "depth");
    } else {
      empty_panel(f, L.depth, s, {"no depth in this record", "(no scene to render it from)"});
    }
    f.rectangles.push_back({L.depth, Color{90, 90, 90}, std::max(1, s)});
  }

  const int acted = replay_ ? replay_->acted_step(k) : k;
  if (L.occupancy.width > 0) {
    const Box& panel = L.occupancy;
    if (replay_) {
      replay_->seek(k, rendered ? &frame_ : nullptr);
      if (planner_cell_of_.empty()) {
        // Which planner cell lies under each map cell's centre: the grid drawn in the world's
        // orientation, at the allocentric map's framing and scale.
        planner_cell_of_.assign(g.size(), -1);
        const EpisodeFrame frame(record_.steps.front().pose);
        const MapGrid& p = replay_->grid();
        for (int i = 0; i < g.size(); ++i) {
          const Vec2 w = g.cell_to_world({i / g.cols, i % g.cols});
          const Eigen::Vector2d gps = frame.from_world(Vec3(w.x(), 0, w.y()));
          const Cell c = p.world_to_cell(Vec2(gps.x(), gps.y()));
          if (p.in_bounds(c)) planner_cell_of_[i] = p.index(c);
        }
      }
      Image grid;
      grid.width = g.cols, grid.height = g.rows;
      grid.rgb.resize(static_cast<size_t>(g.size()) * 3);
      const std::vector<uint8_t>& cells = replay_->cells();
      for (int i = 0; i < g.size(); ++i) {
        const int j = planner_cell_of_[i];
        const Color c = kOccupancy[j < 0 ? 0 : std::min<int>(cells[j], 2)];
        uint8_t* q = &grid.rgb[3 * static_cast<size_t>(i)];
        q[0] = c.r, q[1] = c.g, q[2] = c.b;
      }
      const Eigen::Vector2d at = Eigen::Vector2d(panel.x, panel.y) + L.map_inset;
      f.images.push_back(
          {"occupancy", std::move(grid),
           Box{static_cast<int>(std::lround(at.x())), static_cast<int>(std::lround(at.y())),
               static_cast<int>(std::lround(g.cols * L.map_scale)),
               static_cast<int>(std::lround(g.rows * L.map_scale))},
           false});
      // The path so far, the plan the planner made at this pose and its waypoint, the point it
      // was sent to, and the agent.
      Polyline path;
      path.name = "occupancy_path";
      path.width = 2.0 * s;
      path.clip = panel;
      const double last = std::max<size_t>(1, record_.steps.size() - 1);
      for (int i = 0; i <= k; ++i) {
        path.points.push_back(map_to_panel(record_.steps[i].pose.position, &panel));
        if (i > 0) path.colors.push_back(jet(i / last));
      }
      f.lines.push_back(path);
      const size_t made = static_cast<size_t>(acted) + 1;  // recorded with the next step
      const StepRecord* plan_step = made < record_.steps.size() ? &record_.steps[made] : nullptr;
      if (plan_step && plan_step->plan.size() >= 2) {
        Polyline plan;
        plan.name = "occupancy_plan";
        plan.width = 2.0 * s;
        plan.colors = {kPlan};
        plan.clip = panel;
        for (const Vec3& p : plan_step->plan) plan.points.push_back(map_to_panel(p, &panel));
        f.lines.push_back(plan);
      }
      auto mark = [&](const std::string& name, const Vec3& w, MarkerShape shape, Color color,
                      double size, double heading = 0) {
        f.markers.push_back({name, map_to_panel(w, &panel), shape, color, size, heading, panel});
      };
      mark("occupancy_start", record_.steps.front().pose.position, MarkerShape::square, kStart,
           5.0 * s);
      if (plan_step && plan_step->predicted_point)
        mark("occupancy_goal", *plan_step->predicted_point, MarkerShape::circle, kPredicted,
             5.0 * s);
      if (plan_step && plan_step->waypoint)
        mark("occupancy_waypoint", *plan_step->waypoint, MarkerShape::cross, kPlan, 4.0 * s);
      const Pose& pose = record_.steps[k].pose;
      mark("occupancy_agent", pose.position, MarkerShape::arrow, kAgent, 8.0 * s,
           std::atan2(pose.forward().z(), pose.forward().x()));
      scale_bar(f, panel, L.map_scale / g.metres_per_cell);
      title(panel, "depth planner's occupancy grid");
    } else if (!renderer_) {
      empty_panel(f, panel, s,
                  {"no occupancy grid: the record has", "no scene to replay the planner in"});
    } else {
      empty_panel(f, panel, s,
                  {"no occupancy grid: this run's", "navigator is not the depth planner"});
    }
    f.rectangles.push_back({panel, Color{90, 90, 90}, std::max(1, s)});
  }

  // The legend of the row: the depth colours in metres, the grid's classes, and which step the
  // grid is of.
  const Box& box = L.planner_legend;
  if (box.width < 120 * s) return;
  const double x0 = box.x + 6.0 * s;
  double y = box.y + 4.0 * s;
  f.labels.push_back({Eigen::Vector2d(x0, y), "the planner's view", 14.0 * s, kText, true});
  y += 26.0 * s;
  if (L.depth.width > 0) {
    const double metres = DepthPlannerSettings{}.max_depth;
    f.labels.push_back({Eigen::Vector2d(x0, y), "depth, metres", 13.0 * s, kText, false});
    y += 20.0 * s;
    const int bar_width = std::min(box.width - 24 * s, 260 * s);
    Image ramp;
    ramp.width = 256, ramp.height = 1;
    for (int i = 0; i < 256; ++i) {
      const Color c = depth_color(i / 255.0);
      ramp.rgb.insert(ramp.rgb.end(), {c.r, c.g, c.b});
    }
    const Box bar{static_cast<int>(x0) + 4 * s, static_cast<int>(y), bar_width, 14 * s};
    f.images.push_back({"depth_scale", std::move(ramp), bar, false});
    f.rectangles.push_back({bar, Color{90, 90, 90}, 1, 1.0f});
    for (int tick = 0; tick <= 10; tick += 2) {
      const double tx = bar.x + bar.width * tick / metres;
      Polyline mark;
      mark.name = "depth_tick";
      mark.points = {{tx, bar.y + bar.height + 0.0}, {tx, bar.y + bar.height + 4.0 * s}};
      mark.colors = {kText};
      mark.width = 1.0 * s;
      mark.clip = box;
      f.lines.push_back(mark);
      const std::string words = std::to_string(tick);
      f.labels.push_back(
          {Eigen::Vector2d(tx - 3.5 * s * words.size(), bar.y + bar.height + 6.0 * s), words,
           11.0 * s, kText, false});
    }
    y += 40.0 * s;
    f.labels.push_back(
        {Eigen::Vector2d(x0, y),
         "the planner maps what lies within " + fmt("%g m", DepthPlannerSettings{}.range), 12.0 * s,
         kMuted, false});
    y += 28.0 * s;
  }
  if (L.occupancy.width > 0 && replay_) {
    f.labels.push_back({Eigen::Vector2d(x0, y), "occupancy grid", 13.0 * s, kText, false});
    y += 20.0 * s;
    const char* classes[] = {"unknown", "free", "occupied"};
    double x = x0 + 4.0 * s;
    for (int c = 0; c < 3; ++c) {
      const Box swatch{static_cast<int>(x), static_cast<int>(y + 1.0 * s), 12 * s, 12 * s};
      f.rectangles.push_back({swatch, kOccupancy[c], 0, 1.0f});
      f.rectangles.push_back({swatch, Color{90, 90, 90}, 1, 1.0f});
      f.labels.push_back({Eigen::Vector2d(x + 16.0 * s, y), classes[c], 12.0 * s, kText, false});
      x += (16 + 7.0 * std::string(classes[c]).size() + 14) * s;
    }
    y += 22.0 * s;
    auto entry = [&](MarkerShape shape, Color color, const std::string& words) {
      f.markers.push_back({"occupancy_legend", Eigen::Vector2d(x0 + 10.0 * s, y + 7.0 * s), shape,
                           color, 5.0 * s, 0, box});
      f.labels.push_back({Eigen::Vector2d(x0 + 22.0 * s, y), words, 12.0 * s, kText, false});
      y += 19.0 * s;
    };
    entry(MarkerShape::cross, kPlan, "the plan it made here, its waypoint");
    entry(MarkerShape::circle, kPredicted, "the point it was sent to");
    y += 6.0 * s;
    const std::string when = acted == k ? "the grid after its depth of step " + std::to_string(k)
                                        : "the planner acted last at step " + std::to_string(acted);
    f.labels.push_back({Eigen::Vector2d(x0, y), when, 12.0 * s, kMuted, false});
  }
}

}  // namespace unscene
