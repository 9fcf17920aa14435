// The planner's panels (the depth image, the depth planner's occupancy grid), frame layouts
// (`render --layout`, `?layout=`), and the allocentric map as SVG (frames/N/map.svg).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <map>
#include <set>
#include <tuple>

#include "agent/depth_planner.h"
#include "render/renderer.h"
#include "render/room_palette.h"
#include "sim/env.h"
#include "sim/error.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/composer.h"
#include "viewer/video/frame_layout.h"
#include "viewer/video/map_svg.h"
#include "viewer/video/planner_replay.h"
#include "viewer/video/rasterizer.h"
#include "viewer/video/render_episode.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// ---- Layout specs ----

std::string layout_error(const std::string& spec) {
  try {
    parse_frame_layout(spec);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FrameLayout, SpecsAddDropOrNameExactlyThePanels) {
  EXPECT_TRUE(parse_frame_layout("default").is_default());
  EXPECT_TRUE(parse_frame_layout(" default ").is_default());
  EXPECT_FALSE(FrameLayout{}.has(Panel::depth));
  EXPECT_FALSE(FrameLayout{}.has(Panel::occupancy));

  const FrameLayout planner = parse_frame_layout("+depth,+occupancy");
  EXPECT_TRUE(planner.has(Panel::depth) && planner.has(Panel::occupancy));
  EXPECT_TRUE(planner.has(Panel::rgb) && planner.has(Panel::beliefs));

  const FrameLayout dropped = parse_frame_layout("-beliefs, -ego");
  EXPECT_FALSE(dropped.has(Panel::beliefs) || dropped.has(Panel::ego));
  EXPECT_TRUE(dropped.has(Panel::map) && dropped.has(Panel::crops));

  const FrameLayout exact = parse_frame_layout("map,occupancy");
  for (int p = 0; p < kNumPanels; ++p)
    EXPECT_EQ(exact.has(static_cast<Panel>(p)),
              static_cast<Panel>(p) == Panel::map || static_cast<Panel>(p) == Panel::occupancy)
        << name_of(static_cast<Panel>(p));
  for (int p = 0; p < kNumPanels; ++p) EXPECT_TRUE(parse_frame_layout("all").has(Panel(p)));

  // Canonical specs: equal layouts, equal specs, whichever way they were written.
  EXPECT_EQ(planner.spec(), "+depth,+occupancy");
  EXPECT_EQ(parse_frame_layout("+occupancy,+depth").spec(), "+depth,+occupancy");
  EXPECT_EQ(parse_frame_layout("rgb,map,ego,status,crops,beliefs").spec(), "default");
  EXPECT_EQ(exact.spec(), "-rgb,-ego,-status,-crops,-beliefs,+occupancy");
  for (const FrameLayout& l : {planner, dropped, exact, parse_frame_layout("all")})
    EXPECT_EQ(parse_frame_layout(l.spec()), l) << l.spec();
}

TEST(FrameLayout, BadSpecsAreOneLineNamingTheProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "empty"},
      {"   ", "empty"},
      {"+bogus", "unknown panel 'bogus' (known: rgb, map, ego, status, crops, beliefs, depth"},
      {"depht", "unknown panel 'depht'"},
      {"+depth,depth", "mixes +NAME/-NAME with bare names"},
      {"+depth,+depth", "names panel 'depth' twice"},
      {"+depth,-depth", "names panel 'depth' twice"},
      {"+depth,,-beliefs", "an empty item"},
      {"+depth,", "an empty item"},
      {"default,+depth", "'default' must be the whole spec"},
      {"-rgb,-map,-ego,-status,-crops,-beliefs", "leaves no panel to draw"},
      {"+", "unknown panel ''"},
  };
  for (const auto& [spec, problem] : cases) {
    const std::string message = layout_error(spec);
    EXPECT_NE(message.find(problem), std::string::npos) << spec << ": " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_EQ(message.rfind("layout '", 0), 0u) << message;
  }
  // A spec with bytes a terminal should not see is shown with them replaced.
  EXPECT_EQ(layout_error("+\x1b[31m").find('\x1b'), std::string::npos);
}

TEST(DepthColor, RunsFromDarkNearToBrightFar) {
  auto brightness = [](Color c) { return 0.3 * c.r + 0.59 * c.g + 0.11 * c.b; };
  double before = -1;
  for (int i = 0; i <= 20; ++i) {
    const double b = brightness(depth_color(i / 20.0));
    EXPECT_GT(b, before) << "at " << i / 20.0;
    before = b;
  }
  EXPECT_EQ(brightness(depth_color(2.0)), brightness(depth_color(1.0)));  // clipped
}

// ---- One episode of the depth planner in the golden house ----

class PlannerPanelsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("planner-panels"));
    const fs::path houses = testing::golden_house_with_episodes(*root_, 2, 3);
    houses_ = new HouseSet(houses);
    for (const char* agent : {"gtpoint+pointnav", "shortest-path"}) {
      RunConfig c;
      c.houses = houses;
      c.episodes = *root_ / "episodes.json.gz";
      c.out = *root_ / agent;
      c.agent.preset = agent;
      c.agent.nav = "planner";
      c.max_episodes = 1;
      c.progress = false;
      run_episodes(c);
    }
  }
  static void TearDownTestSuite() {
    delete houses_;
    delete root_;
  }
  static fs::path planner_run() { return *root_ / "gtpoint+pointnav"; }
  static EpisodeRecord record() { return load_record(planner_run() / "episodes" / "0"); }
  static const House& house(const EpisodeRecord& r) { return houses_->get(r.episode.scene_id); }
  static ComposerSettings planner_settings(const std::string& spec = "+depth,+occupancy") {
    ComposerSettings settings;
    settings.layout = parse_frame_layout(spec);
    settings.planner_run = run_planner(planner_run());
    return settings;
  }
  static const ImageLayer* layer(const FrameDescription& f, const std::string& name) {
    for (const ImageLayer& l : f.images)
      if (l.name == name) return &l;
    return nullptr;
  }
  static fs::path* root_;
  static HouseSet* houses_;
};
fs::path* PlannerPanelsTest::root_ = nullptr;
HouseSet* PlannerPanelsTest::houses_ = nullptr;

TEST_F(PlannerPanelsTest, OnlyDepthPlannerRunsReplayThePlanner) {
  const std::optional<PlannerRun> planner = run_planner(planner_run());
  ASSERT_TRUE(planner);
  EXPECT_EQ(planner->resolution, 256);
  EXPECT_FALSE(run_planner(*root_ / "shortest-path"));  // its binding's nav is none
  RunFile external;
  external.binding = {{{"agent", "external"}, {"nav", "planner"}, {"resolution", "256"}}};
  EXPECT_FALSE(planner_run_of(external, "run.json"));
  RunFile odd = external;
  odd.binding = {{{"agent", "gtpoint+pointnav"}, {"nav", "planner"}, {"resolution", "25x"}}};
  try {
    planner_run_of(odd, "R/run.json");
    FAIL() << "a bad resolution was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("R/run.json: binding field 'resolution'"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(PlannerPanelsTest, PanelsFormARowUnderRowOneAndKeepTheRest) {
  const EpisodeRecord r = record();
  Composer plain(house(r), r);
  Composer planner(house(r), r, planner_settings());
  EXPECT_EQ(planner.width(), plain.width());
  EXPECT_EQ(planner.height(), plain.height() + 308);  // one row of 300 px and its gap
  EXPECT_EQ(planner.height() % 2, 0);
  const FrameDescription a = plain.describe(4), b = planner.describe(4);
  for (const char* name : {"rgb", "map", "ego"}) {
    ASSERT_TRUE(layer(a, name) && layer(b, name)) << name;
    EXPECT_EQ(layer(a, name)->area.x, layer(b, name)->area.x) << name;
    EXPECT_EQ(layer(a, name)->area.y, layer(b, name)->area.y) << name;
    EXPECT_EQ(layer(a, name)->image.rgb, layer(b, name)->image.rgb) << name;
  }
  ASSERT_TRUE(layer(b, "depth") && layer(b, "occupancy"));
  EXPECT_FALSE(layer(a, "depth") || layer(a, "occupancy"));
  // The depth image sits under the RGB view, the grid under the map, at the map's scale.
  EXPECT_EQ(layer(b, "depth")->area.x, layer(b, "rgb")->area.x);
  EXPECT_EQ(layer(b, "occupancy")->area.x, layer(b, "map")->area.x);
  EXPECT_EQ(layer(b, "occupancy")->area.width, layer(b, "map")->area.width);
  EXPECT_EQ(layer(b, "truth_bathroom")->area.y, layer(a, "truth_bathroom")->area.y + 308);
  // The legend numbers the rows as they are now.
  auto has_label = [](const FrameDescription& f, const std::string& part) {
    for (const Label& l : f.labels)
      if (l.text.find(part) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has_label(a, "row 2: ground truth   row 3: predicted belief maps"));
  EXPECT_TRUE(has_label(b, "row 3: ground truth   row 4: predicted belief maps"));
  EXPECT_TRUE(has_label(b, "depth, metres"));

  // Dropping panels leaves them out, markers and lines included.
  Composer lean(house(r), r, planner_settings("-ego,-beliefs"));
  const FrameDescription c = lean.describe(4);
  EXPECT_FALSE(layer(c, "ego") || layer(c, "belief_bathroom"));
  EXPECT_FALSE(c.marker("ego_agent"));
  for (const Polyline& line : c.lines) EXPECT_NE(line.name, "ego_path");
  EXPECT_LT(lean.height(), plain.height());
  EXPECT_TRUE(has_label(c, "row 2: ground truth"));
  EXPECT_FALSE(has_label(c, "belief maps"));
  // Every layout draws.
  Rasterizer rasterizer;
  for (const char* spec : {"all", "occupancy", "depth,status", "-rgb,-map", "beliefs"}) {
    Composer any(house(r), r, planner_settings(spec));
    const Image frame = rasterizer.draw(any.describe(any.frame_count() - 1));
    EXPECT_EQ(frame.height % 2, 0) << spec;
    EXPECT_EQ(frame.width, std::string(spec) == "all" ? 1528 : 1280) << spec;  // all has points
  }
}

// The points panel (the paper's last panel of row 1): P_GT, the predicted point and the start
// on the whole house's map, where the allocentric map has them; only when asked for.
TEST_F(PlannerPanelsTest, ThePointsPanelEndsRowOneWhenAsked) {
  const EpisodeRecord r = record();
  ASSERT_TRUE(r.steps[12].predicted_point);
  Composer plain(house(r), r);
  const FrameDescription a = plain.describe(12);
  EXPECT_FALSE(layer(a, "points_map"));
  for (const Marker& m : a.markers) EXPECT_EQ(m.name.rfind("points_", 0), std::string::npos);
  for (const Polyline& l : a.lines) EXPECT_NE(l.name, "points_error");

  ComposerSettings settings;
  settings.layout = parse_frame_layout("+points");
  Composer points(house(r), r, settings);
  EXPECT_EQ(points.width(), plain.width() + 248);  // beside the status panel, which keeps its size
  const FrameDescription b = points.describe(12);
  const ImageLayer* map = layer(b, "map");
  const ImageLayer* panel = layer(b, "points_map");
  ASSERT_TRUE(map && panel);
  EXPECT_EQ(layer(b, "map")->area.x, layer(a, "map")->area.x);
  // The last panel of row 1: right of the status panel, at row 1's height, inside the canvas.
  EXPECT_GE(panel->area.x, 1280 - 8);
  EXPECT_LE(panel->area.x + panel->area.width, points.width() - 8);
  EXPECT_NEAR(panel->area.y + panel->area.height / 2.0, map->area.y + map->area.height / 2.0, 1);
  EXPECT_EQ(panel->image.rgb.size(), map->image.rgb.size());
  // Each marker at the place on the house that the map's marker of the same kind has, in the
  // same shape and colour.
  auto where = [](const Marker& m, const ImageLayer& on) {
    return Eigen::Vector2d((m.at.x() - on.area.x) / on.area.width,
                           (m.at.y() - on.area.y) / on.area.height);
  };
  for (const auto& [on_map, on_points] :
       {std::pair<const char*, const char*>{"start", "points_start"},
        {"goal", "points_goal"},
        {"predicted", "points_predicted"},
        {"agent", "points_agent"}}) {
    const Marker* m = b.marker(on_map);
    const Marker* p = b.marker(on_points);
    ASSERT_TRUE(m && p) << on_points;
    EXPECT_LT((where(*m, *map) - where(*p, *panel)).norm(), 0.01) << on_points;
    EXPECT_EQ(static_cast<int>(p->shape), static_cast<int>(m->shape)) << on_points;
    EXPECT_EQ(std::tie(p->color.r, p->color.g, p->color.b),
              std::tie(m->color.r, m->color.g, m->color.b))
        << on_points;
    EXPECT_EQ(p->clip.x, b.marker("points_goal")->clip.x) << on_points;
  }
  EXPECT_EQ(b.marker("points_goal")->color.r, 200);       // P_GT red
  EXPECT_EQ(b.marker("points_predicted")->color.g, 200);  // green
  EXPECT_EQ(b.marker("points_start")->shape, MarkerShape::square);
  // This run's points are the oracle's aim point, and the panel says so.
  auto has_label = [](const FrameDescription& f, const std::string& text) {
    return std::any_of(f.labels.begin(), f.labels.end(),
                       [&](const Label& l) { return l.text == text; });
  };
  EXPECT_TRUE(has_label(b, "P_GT, aim point (oracle)"));
  EXPECT_FALSE(has_label(b, "P_GT, predicted point"));
  const Vec3 d = *r.steps[12].predicted_point - r.episode.goal_position();
  char error[64];
  std::snprintf(error, sizeof error, "point error %.2f m", std::hypot(d.x(), d.z()));
  EXPECT_TRUE(has_label(b, error));
  // In the status panel's place (-status, the paper's row 1) the canvas keeps its width.
  settings.layout = parse_frame_layout("-status,+points");
  Composer paper(house(r), r, settings);
  EXPECT_EQ(paper.width(), plain.width());
  const FrameDescription c = paper.describe(12);
  ASSERT_TRUE(layer(c, "points_map"));
  EXPECT_GE(layer(c, "points_map")->area.x, 1024);
  EXPECT_FALSE(std::any_of(c.labels.begin(), c.labels.end(),
                           [](const Label& l) { return l.text.rfind("to target:", 0) == 0; }));
  Rasterizer rasterizer;
  EXPECT_EQ(rasterizer.draw(paper.describe(12)).width, 1280);
}

// The depth panel is the depth of the recorded pose, coloured by depth_color: it changes with
// the depth.
TEST_F(PlannerPanelsTest, TheDepthPanelIsTheDepthOfTheStep) {
  const EpisodeRecord r = record();
  Composer composer(house(r), r, planner_settings("+depth"));
  CameraSettings camera;
  auto renderer = make_renderer(r.renderer, house(r).scene, camera);
  std::set<std::vector<uint8_t>> seen;
  for (int k : {0, 10, 20, 30}) {
    const FrameDescription f = composer.describe(k);
    const ImageLayer* depth = layer(f, "depth");
    ASSERT_TRUE(depth);
    Frame frame;
    renderer->render(r.steps[k].pose, frame);
    ASSERT_EQ(depth->image.width, frame.width);
    ASSERT_EQ(depth->image.height, frame.height);
    float nearest = 1, farthest = 0;
    for (size_t i = 0; i < frame.depth.size(); ++i) {
      const Color c = depth_color(frame.depth[i]);
      ASSERT_EQ(depth->image.rgb[3 * i], c.r) << "step " << k << ", pixel " << i;
      ASSERT_EQ(depth->image.rgb[3 * i + 1], c.g) << "step " << k << ", pixel " << i;
      ASSERT_EQ(depth->image.rgb[3 * i + 2], c.b) << "step " << k << ", pixel " << i;
      nearest = std::min(nearest, frame.depth[i]), farthest = std::max(farthest, frame.depth[i]);
    }
    EXPECT_GT(farthest - nearest, 0.05) << "a flat depth image at step " << k;
    seen.insert(depth->image.rgb);
  }
  EXPECT_EQ(seen.size(), 4u) << "the depth panel did not change as the agent moved";
}

// The occupancy panel at step T shows the cells of a DepthPlanner driven directly through Env's
// observations up to T; and the replay makes the plans the run recorded.
TEST_F(PlannerPanelsTest, TheOccupancyPanelIsThePlannersGrid) {
  const EpisodeRecord r = record();
  const House& h = house(r);
  ASSERT_GT(r.steps.size(), 40u);
  CameraSettings camera;
  RendererSensors sensors(make_renderer(r.renderer, h.scene, camera));
  Env env(h, &sensors);
  Observation obs = env.reset(r.episode);
  DepthPlanner direct;
  const EpisodeFrame recorded(r.episode.start_pose());
  Composer composer(h, r, planner_settings());
  const MapGrid& g = h.topdown.grid;
  const EpisodeFrame observed(r.steps.front().pose);
  size_t free_at_start = 0, free_at_end = 0;
  for (int t = 0; t <= 36; ++t) {
    // The point the run's agent sent its planner to from pose t, recorded with step t + 1.
    const Action action = direct.act(obs, recorded.from_world(*r.steps[t + 1].predicted_point));
    EXPECT_EQ(action, *r.steps[t + 1].action) << "the direct planner left the record at " << t;
    if (t % 12 == 0) {
      const FrameDescription f = composer.describe(t);
      const ImageLayer* grid = layer(f, "occupancy");
      ASSERT_TRUE(grid);
      ASSERT_EQ(grid->image.width, g.cols);
      ASSERT_EQ(grid->image.height, g.rows);
      // Each class of the direct planner's cells is drawn in one colour, the three distinct.
      std::map<int, std::set<std::tuple<int, int, int>>> colours;
      size_t free = 0;
      for (int i = 0; i < g.size(); ++i) {
        const Vec2 w = g.cell_to_world({i / g.cols, i % g.cols});
        const Eigen::Vector2d gps = observed.from_world(Vec3(w.x(), 0, w.y()));
        const Cell c = direct.grid().world_to_cell(Vec2(gps.x(), gps.y()));
        const int klass = direct.grid().in_bounds(c) ? direct.cells()[direct.grid().index(c)] : 0;
        free += klass == 1;
        const uint8_t* p = &grid->image.rgb[3 * static_cast<size_t>(i)];
        colours[klass].insert({p[0], p[1], p[2]});
      }
      for (const auto& [klass, set] : colours)
        EXPECT_EQ(set.size(), 1u) << "class " << klass << " at step " << t;
      ASSERT_EQ(colours.size(), 3u) << "step " << t;
      EXPECT_NE(*colours[0].begin(), *colours[1].begin());
      EXPECT_NE(*colours[1].begin(), *colours[2].begin());
      EXPECT_NE(*colours[0].begin(), *colours[2].begin());
      if (t == 0) free_at_start = free;
      free_at_end = free;
      // The plan it made here is drawn on the grid.
      EXPECT_TRUE(f.marker("occupancy_agent"));
      bool plan = false;
      for (const Polyline& line : f.lines) plan |= line.name == "occupancy_plan";
      EXPECT_TRUE(plan) << "step " << t;
    }
    obs = env.step(action);
  }
  EXPECT_GT(free_at_end, free_at_start + 100) << "the grid hardly grew";

  PlannerReplay replay(h.scene, r, *run_planner(planner_run()));
  replay.seek(static_cast<int>(r.steps.size()) - 1);
  for (size_t k = 0; k + 1 < r.steps.size(); ++k) {
    const std::vector<Vec3>& plan = replay.replayed_plan(static_cast<int>(k));
    ASSERT_EQ(plan.size(), r.steps[k + 1].plan.size()) << "step " << k;
    for (size_t i = 0; i < plan.size(); ++i)
      ASSERT_LT((plan[i] - r.steps[k + 1].plan[i]).norm(), 1e-4) << "step " << k << ", point " << i;
  }
}

TEST_F(PlannerPanelsTest, OccupancyFramesInAnyOrderEqualFramesInSequence) {
  const EpisodeRecord r = record();
  Composer in_sequence(house(r), r, planner_settings("occupancy"));
  std::vector<std::vector<uint8_t>> expected;
  for (int k = 0; k < in_sequence.frame_count(); ++k)
    expected.push_back(layer(in_sequence.describe(k), "occupancy")->image.rgb);
  EXPECT_NE(expected.front(), expected.back());
  Composer scrubbed(house(r), r, planner_settings("occupancy"));
  for (int k : {60, 3, 90, 0, in_sequence.frame_count() - 1, 45, 44, 46}) {
    if (k >= scrubbed.frame_count()) continue;
    EXPECT_EQ(layer(scrubbed.describe(k), "occupancy")->image.rgb, expected[k]) << "frame " << k;
  }
}

TEST_F(PlannerPanelsTest, ARunWithoutTheDepthPlannerSaysSo) {
  const EpisodeRecord r = load_record(*root_ / "shortest-path" / "episodes" / "0");
  ComposerSettings settings;
  settings.layout = parse_frame_layout("+occupancy");
  settings.planner_run = run_planner(*root_ / "shortest-path");
  Composer composer(house(r), r, settings);
  const FrameDescription f = composer.describe(3);
  EXPECT_FALSE(layer(f, "occupancy"));
  bool told = false;
  for (const Label& l : f.labels) told |= l.text.find("not the depth planner") != std::string::npos;
  EXPECT_TRUE(told);
}

// ---- The allocentric map as SVG ----

// What python's XML parser makes of an SVG: the root's tag and, per element tag, a count; the
// classes of the elements; the fills of the map's cells.
json parse_svg(const fs::path& file) {
  const testing::CommandOutcome out = testing::run_shell(
      "python3 -c 'import json, sys, xml.etree.ElementTree as ET\n"
      "root = ET.parse(sys.argv[1]).getroot()\n"
      "tags, classes, fills = {}, {}, set()\n"
      "for e in root.iter():\n"
      "    tag = e.tag.split(\"}\")[-1]\n"
      "    tags[tag] = tags.get(tag, 0) + 1\n"
      "    for c in e.get(\"class\", \"\").split(): classes[c] = classes.get(c, 0) + 1\n"
      "for g in root.iter(\"{http://www.w3.org/2000/svg}g\"):\n"
      "    if g.get(\"class\") == \"map\": fills |= {r.get(\"fill\") for r in g}\n"
      "print(json.dumps({\"root\": root.tag, \"width\": root.get(\"width\"), \"tags\": tags,\n"
      "                  \"classes\": classes, \"fills\": sorted(fills)}))' " +
      file.string() + " 2>&1");
  EXPECT_EQ(out.status, 0) << out.output;
  return out.status == 0 ? json::parse(out.output) : json::object();
}

std::string hex_of(Rgb8 c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", (c.r + 2 * 255) / 3, (c.g + 2 * 255) / 3,
                (c.b + 2 * 255) / 3);
  return text;
}

// Per room path of an SVG (class "room ...", data-room): its area (the subpaths' signed areas
// summed: holes count against it) and its number of subpaths.
json room_paths(const fs::path& file) {
  const testing::CommandOutcome out = testing::run_shell(
      "python3 -c 'import json, sys, xml.etree.ElementTree as ET\n"
      "rooms = {}\n"
      "for e in ET.parse(sys.argv[1]).getroot().iter(\"{http://www.w3.org/2000/svg}path\"):\n"
      "    if \"room\" not in e.get(\"class\", \"\").split(): continue\n"
      "    area, loops, loop = 0.0, 0, []\n"
      "    for t in e.get(\"d\").split():\n"
      "        if t == \"Z\":\n"
      "            area += sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(loop, loop[1:] + "
      "loop[:1])) / 2\n"
      "            loops, loop = loops + 1, []\n"
      "        else: loop.append([float(v) for v in t.lstrip(\"ML\").split(\",\")])\n"
      "    rooms[e.get(\"data-room\")] = {\"area\": area, \"loops\": loops}\n"
      "print(json.dumps(rooms))' " +
      file.string() + " 2>&1");
  EXPECT_EQ(out.status, 0) << out.output;
  return out.status == 0 ? json::parse(out.output) : json::object();
}

TEST(CellBoundaries, TraceOuterBoundariesHolesAndCornerTouchingCells) {
  auto area = [](const std::vector<Eigen::Vector2i>& loop) {
    int twice = 0;
    for (size_t i = 0; i < loop.size(); ++i) {
      const Eigen::Vector2i& a = loop[i];
      const Eigen::Vector2i& b = loop[(i + 1) % loop.size()];
      twice += a.x() * b.y() - b.x() * a.y();
    }
    return twice / 2.0;
  };
  // A 3 x 3 ring around a hole, in a 5 x 5 grid: the outside clockwise, the hole against it.
  std::vector<int> ring;
  for (int r = 1; r <= 3; ++r)
    for (int c = 1; c <= 3; ++c)
      if (r != 2 || c != 2) ring.push_back(r * 5 + c);
  const auto loops = cell_boundaries(ring, 5, 5);
  ASSERT_EQ(loops.size(), 2u);
  EXPECT_EQ(loops[0].size(), 4u);  // corners only
  EXPECT_EQ(area(loops[0]), 9);
  EXPECT_EQ(area(loops[1]), -1);
  // Cells that share only a corner are two polygons; an L is one of six corners.
  const auto corner = cell_boundaries({0, 4}, 3, 3);  // (0,0) and (1,1) of a 3 x 3 grid
  ASSERT_EQ(corner.size(), 2u);
  EXPECT_EQ(area(corner[0]) + area(corner[1]), 2);
  const auto l_shape = cell_boundaries({0, 3, 4}, 2, 3);
  ASSERT_EQ(l_shape.size(), 1u);
  EXPECT_EQ(l_shape[0].size(), 6u);
  EXPECT_EQ(area(l_shape[0]), 3);
  EXPECT_TRUE(cell_boundaries({}, 4, 4).empty());
}

TEST_F(PlannerPanelsTest, TheMapAsSvgHasTheMapsShapes) {
  const EpisodeRecord r = record();
  Composer composer(house(r), r);
  const FrameDescription f = composer.describe(30);
  const MapCells cells = composer.map_cells(30);
  const std::string svg = panel_svg(f, composer.map_panel(), "episode 0 & <map>", &cells);
  EXPECT_EQ(svg.find("<image"), std::string::npos) << "a raster in the SVG";
  const fs::path file = *root_ / "map.svg";
  write_file_atomic(file, svg);
  const json parsed = parse_svg(file);  // well-formed XML, or it fails here
  ASSERT_FALSE(parsed.empty());
  EXPECT_EQ(parsed["root"], "{http://www.w3.org/2000/svg}svg");
  EXPECT_EQ(parsed["width"], std::to_string(composer.map_panel().width));
  EXPECT_EQ(parsed["tags"]["title"], 1);
  // Each room is one path of polygons whose area is its cells' (holes left out), in the map's
  // scale; no cells are drawn as rectangles.
  const TopDownMaps& maps = house(r).topdown;
  const MapGrid& g = maps.grid;
  const ImageLayer* map = layer(f, "map");
  ASSERT_TRUE(map);
  const double cell_area =
      static_cast<double>(map->area.width) / g.cols * map->area.height / g.rows;
  std::map<int, int> count;
  for (int i = 0; i < g.size(); ++i)
    if (maps.room[i] >= 0) ++count[maps.room[i]];
  const json rooms = room_paths(file);
  EXPECT_EQ(rooms.size(), count.size());
  for (const auto& [room, cells_in_room] : count) {
    const std::string id = std::to_string(room);
    ASSERT_TRUE(rooms.contains(id)) << "no path for room " << room;
    const double expected = cells_in_room * cell_area;
    EXPECT_NEAR(rooms[id]["area"].get<double>(), expected, 0.01 * expected) << "room " << room;
    EXPECT_GE(rooms[id]["loops"].get<int>(), 1);
  }
  EXPECT_LT(parsed["tags"]["rect"].get<int>(), 10);
  for (const char* cls : {"path", "plan", "point_error", "scale_bar", "agent", "start", "goal",
                          "predicted", "waypoint"})
    EXPECT_TRUE(parsed["classes"].contains(cls)) << cls;
  EXPECT_EQ(parsed["classes"]["agent"], 1);
  EXPECT_EQ(parsed["tags"]["polygon"], 1);  // the agent's arrow
  EXPECT_GE(parsed["tags"]["circle"], 2);   // P_GT and the aim point
  // The rooms in the palette's colours (seen cells at their floor tint).
  const std::vector<std::string> fills = parsed["fills"];
  ASSERT_TRUE(r.steps.front().room_type);
  const RoomType room = *r.steps.front().room_type;
  EXPECT_NE(std::find(fills.begin(), fills.end(), hex_of(room_color(room))), fills.end())
      << "no cell in the colour of the start's room, " << name_of(room);
  // Everything the rasteriser would have clipped away stays out.
  EXPECT_EQ(parsed["classes"].count("ego_agent"), 0u);
  EXPECT_EQ(parsed["classes"].count("crop_agent"), 0u);
}

// ---- The CLI and the web viewer ----

TEST_F(PlannerPanelsTest, RenderTakesALayout) {
  const fs::path out = *root_ / "render-layout";
  const testing::CommandOutcome bad =
      testing::run_unscene("render " + planner_run().string() + " --episode 0 --out " +
                           out.string() + " --layout +depth,+bogus");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_EQ(bad.output,
            "unscene: usage: layout '+depth,+bogus': unknown panel 'bogus' (known: rgb, map, ego, "
            "status, crops, beliefs, depth, occupancy, points)\nRun 'unscene <command> --help' for "
            "usage.\n");
  EXPECT_FALSE(fs::exists(out));
  const testing::CommandOutcome good =
      testing::run_unscene("render " + planner_run().string() + " --episode 0 --out " +
                           out.string() + " --layout +depth,+occupancy --frames");
  ASSERT_EQ(good.status, 0) << good.output;
  const cv::Mat frame = cv::imread((out / "frame_0010.png").string(), cv::IMREAD_COLOR);
  const EpisodeRecord r = record();
  Composer plain(house(r), r);
  EXPECT_EQ(frame.rows, plain.height() + 308);
  // What render drew is what the composer draws with that layout.
  Composer planner(house(r), r, planner_settings());
  Rasterizer rasterizer;
  EXPECT_EQ(read_file(out / "frame_0010.png"), encode_png(rasterizer.draw(planner.describe(10))));
}

TEST_F(PlannerPanelsTest, TheViewerServesLayoutsAndTheMapAsSvg) {
  const testing::ServingThread server({planner_run(), *root_ / "shortest-path"});
  httplib::Client client("127.0.0.1", server.port());
  client.set_read_timeout(30, 0);
  const std::string episode = "/api/runs/0/episodes/0";
  const json detail = json::parse(client.Get(episode.c_str())->body);
  EXPECT_TRUE(detail["has_occupancy"]);
  EXPECT_FALSE(json::parse(client.Get("/api/runs/1/episodes/0")->body)["has_occupancy"]);

  const auto plain = client.Get((episode + "/frames/8.png").c_str());
  const auto planner =
      client.Get((episode + "/frames/8.png?layout=%2Bdepth%2C%2Boccupancy").c_str());
  ASSERT_EQ(plain->status, 200);
  ASSERT_EQ(planner->status, 200);
  auto decoded = [](const std::string& png) {
    return cv::imdecode(
        cv::Mat(1, static_cast<int>(png.size()), CV_8U, const_cast<char*>(png.data())),
        cv::IMREAD_COLOR);
  };
  EXPECT_EQ(decoded(planner->body).rows, decoded(plain->body).rows + 308);
  // The same layout written another way is the same frame (one canonical cache key).
  EXPECT_EQ(client.Get((episode + "/frames/8.png?layout=%2Boccupancy,%2Bdepth").c_str())->body,
            planner->body);
  const auto bad = client.Get((episode + "/frames/8.png?layout=%2Bbogus").c_str());
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(json::parse(bad->body)["error"].get<std::string>().find("unknown panel 'bogus'"),
            std::string::npos)
      << bad->body;
  EXPECT_EQ(client.Get((episode + "/clip.mp4?from=0&to=2&layout=-map").c_str())->status, 200);

  const auto svg = client.Get((episode + "/frames/8/map.svg").c_str());
  ASSERT_EQ(svg->status, 200);
  EXPECT_EQ(svg->get_header_value("Content-Type"), "image/svg+xml");
  EXPECT_NE(svg->get_header_value("Content-Disposition").find("episode-0-frame-8-map.svg"),
            std::string::npos);
  const fs::path file = *root_ / "served.svg";
  write_file_atomic(file, svg->body);
  const json parsed = parse_svg(file);
  ASSERT_FALSE(parsed.empty());
  EXPECT_EQ(parsed["root"], "{http://www.w3.org/2000/svg}svg");
  EXPECT_TRUE(parsed["classes"].contains("plan"));
  EXPECT_TRUE(parsed["classes"].contains("agent"));
  EXPECT_GE(parsed["classes"]["room"].get<int>(), 2);  // the rooms as polygons
  EXPECT_EQ(parsed["tags"].value("rect", 0) > 10, false);
  const auto without = client.Get((episode + "/frames/8/map.svg?planner=0").c_str());
  ASSERT_EQ(without->status, 200);
  EXPECT_EQ(without->body.find("class=\"plan\""), std::string::npos);
  EXPECT_EQ(client.Get((episode + "/frames/99999/map.svg").c_str())->status, 404);
  EXPECT_EQ(client.Get((episode + "/frames/x/map.svg").c_str())->status, 404);
  EXPECT_EQ(client.Get((episode + "/frames/8/map.svg?scale=9").c_str())->status, 400);
}

}  // namespace
}  // namespace unscene
