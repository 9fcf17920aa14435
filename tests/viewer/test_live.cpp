// Live episodes (viewer/web/live_session.h): the sessions driven directly, then the same
// through the web server's /api/live/ endpoints on an ephemeral port.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <set>
#include <thread>

#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"
#include "viewer/run/run_files.h"
#include "viewer/video/composer.h"
#include "viewer/video/rasterizer.h"
#include "viewer/web/live_session.h"
#include "viewer/web/web_server.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The status of a LiveError thrown by `call`, or 0 when it throws none; its message in `what`.
template <typename F>
int refusal(F&& call, std::string* what = nullptr) {
  try {
    call();
  } catch (const LiveError& e) {
    if (what) *what = e.what();
    return e.status();
  }
  return 0;
}

class LiveTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("live"));
    houses_ = new fs::path(testing::golden_house_with_episodes(*root_, 3, 11));
  }
  static void TearDownTestSuite() {
    delete houses_;
    delete root_;
  }
  // The depth planner towards the ground-truth point: images, a plan, two components to swap.
  LiveOptions options(const std::string& out) const {
    LiveOptions o;
    o.houses = *houses_;
    o.episodes = *root_ / "episodes.json.gz";
    o.out = *root_ / out;
    o.agents = {"gtpoint+pointnav", "random"};
    o.resolution = 128;
    o.reaper = false;
    return o;
  }
  static std::string first_episode() {
    return load_episodes(*root_ / "episodes.json.gz").front().episode_id;
  }
  static fs::path* root_;
  static fs::path* houses_;
};
fs::path* LiveTest::root_ = nullptr;
fs::path* LiveTest::houses_ = nullptr;

TEST_F(LiveTest, BadActionsUnknownComponentsAndSessionsAreRefused) {
  LiveSessions live(options("refusals"));
  const json s = json::parse(live.create(first_episode()));
  const std::string id = s["session"];
  EXPECT_EQ(s["t"], 0);
  EXPECT_EQ(s["stack"]["preset"], "gtpoint+pointnav");
  std::string what;
  EXPECT_EQ(refusal([&] { live.step(id, "jump"); }, &what), 400);
  EXPECT_NE(what.find("unknown action 'jump'"), std::string::npos) << what;
  EXPECT_EQ(refusal([&] { live.swap(id, "wheels", "square"); }, &what), 400);
  EXPECT_NE(what.find("swappable: point, nav"), std::string::npos) << what;
  EXPECT_EQ(refusal([&] { live.swap(id, "nav", "teleport"); }, &what), 400);
  EXPECT_NE(what.find("planner, oracle"), std::string::npos) << what;
  EXPECT_EQ(refusal([&] { live.swap(id, "nav", "planner"); }, &what), 400);
  EXPECT_NE(what.find("already"), std::string::npos) << what;
  EXPECT_EQ(refusal([&] { live.state("live-999"); }, &what), 404);
  EXPECT_EQ(refusal([&] { live.create("no-such-episode"); }), 404);
  EXPECT_EQ(refusal([&] { live.create(first_episode(), "mapgen+pointpred+pointnav"); }), 400);
  // Nothing refused moved the agent; a step of the wrong expected index neither.
  EXPECT_EQ(refusal([&] { live.step(id, "agent", 3); }, &what), 409);
  EXPECT_NE(what.find("is at step 0, not 3"), std::string::npos) << what;
  EXPECT_EQ(json::parse(live.state(id))["t"], 0);
  // A preset without components has none to swap.
  const std::string random = json::parse(live.create(first_episode(), "random"))["session"];
  EXPECT_EQ(refusal([&] { live.swap(random, "nav", "oracle"); }, &what), 400);
  EXPECT_NE(what.find("it has none to swap"), std::string::npos) << what;
}

TEST_F(LiveTest, FiveStepsThenTheSavedRecordLoadsAndRendersAFrame) {
  LiveSessions live(options("five"));
  const std::string id = json::parse(live.create(first_episode()))["session"];
  const std::string start_png = live.frame_png(id);
  EXPECT_EQ(start_png.substr(1, 3), "PNG");
  for (const char* action : {"agent", "agent", "left", "agent"}) {
    const json s = json::parse(live.step(id, action));
    EXPECT_FALSE(s["done"]);
  }
  EXPECT_NE(live.frame_png(id), start_png);
  const json s = json::parse(live.step(id, "stop", 4));
  EXPECT_EQ(s["t"], 5);
  EXPECT_TRUE(s["done"]);
  EXPECT_EQ(s["frames"], 7);
  EXPECT_EQ(s["last"]["by"], "keyboard");
  EXPECT_EQ(s["metrics"]["steps"], 5);
  EXPECT_EQ(refusal([&] { live.step(id, "agent"); }), 409);  // the episode has ended
  EXPECT_EQ(live.frame_png(id, 6).substr(1, 3), "PNG");      // its final frame
  EXPECT_EQ(refusal([&] { live.frame_png(id, 7); }), 404);
  const fs::path dir = s["dir"].get<std::string>();
  // Another episode in the same session; one a run holds already is refused.
  EXPECT_EQ(refusal([&] { live.next_episode(id, first_episode()); }), 409);
  const std::string second = load_episodes(*root_ / "episodes.json.gz")[1].episode_id;
  const json next = json::parse(live.next_episode(id, second));
  EXPECT_EQ(next["t"], 0);
  EXPECT_EQ(next["episode_id"], second);
  live.step(id, "agent");
  live.close(id);
  // Not ended, the second episode is not kept.
  EXPECT_FALSE(fs::exists(dir / "episodes" / second));

  // An ordinary run: complete, one episode, its five steps with who chose them.
  EXPECT_EQ(parse_run_file(read_file(dir / "run.json"), "run.json").status, "complete");
  const EpisodeRecord record = load_run_record(dir, first_episode());
  ASSERT_EQ(record.steps.size(), 6u);
  EXPECT_EQ(*record.steps[3].action, Action::turn_left);
  EXPECT_EQ(*record.steps[5].action, Action::stop);
  auto scalar = [&](int t, const std::string& name) {
    for (const auto& [n, v] : record.steps[t].scalars)
      if (n == name) return v;
    return -1.0;
  };
  EXPECT_EQ(scalar(1, "keyboard"), 0);
  EXPECT_EQ(scalar(3, "keyboard"), 1);
  EXPECT_EQ(scalar(5, "keyboard"), 1);
  const HouseSet houses(*houses_);
  Composer composer(houses.get(record.episode.scene_id), record);
  Rasterizer rasterizer;
  const Image frame = rasterizer.draw(composer.describe(3));
  EXPECT_EQ(frame.width, composer.width());
  // And `unscene render` reads it like any run.
  const auto rendered =
      testing::run_unscene("render " + dir.string() + " --episode " + first_episode() + " --out " +
                           (*root_ / "five-render").string());
  EXPECT_EQ(rendered.status, 0) << rendered.output;
  EXPECT_TRUE(fs::exists(*root_ / "five-render" / "video.mp4"));
  // A closed session is told apart from one that never was.
  std::string what;
  EXPECT_EQ(refusal([&] { live.state(id); }, &what), 410);
  EXPECT_NE(what.find("was closed"), std::string::npos) << what;
}

TEST_F(LiveTest, ASwapForksTheStackAtItsStep) {
  LiveSessions live(options("swap"));
  const std::string id = json::parse(live.create(first_episode()))["session"];
  for (int k = 0; k < 3; ++k) live.step(id, "agent");
  const json swapped = json::parse(live.swap(id, "nav", "oracle", 3));
  EXPECT_EQ(swapped["t"], 3);
  EXPECT_EQ(swapped["stack"]["nav"], "oracle");
  ASSERT_EQ(swapped["events"].size(), 2u);
  EXPECT_EQ(swapped["events"][1]["t"], 3);
  EXPECT_NE(swapped["events"][1]["text"].get<std::string>().find("nav: planner -> oracle"),
            std::string::npos);
  // The point swapped to the predictor without maps, and back to the ground truth.
  const json point = json::parse(live.swap(id, "point", "pointpred"));
  EXPECT_EQ(point["stack"]["preset"], "pointpred+pointnav");
  EXPECT_EQ(point["components"][0]["name"], "mapper");
  const json back = json::parse(live.swap(id, "point", "gtpoint"));
  EXPECT_EQ(back["stack"]["preset"], "gtpoint+pointnav");
  live.step(id, "agent");
  json s;
  while (!(s = json::parse(live.step(id, "agent")))["done"].get<bool>()) {
  }
  // The oracle navigator walks to the ground-truth point and stops inside the room.
  EXPECT_TRUE(s["metrics"]["success"]) << s.dump();
  live.close(id);
  const EpisodeRecord record = load_run_record(s["dir"].get<std::string>(), first_episode());
  auto stack_at = [&](int t) {
    for (const auto& [n, v] : record.steps[t].scalars)
      if (n == "stack") return v;
    return -1.0;
  };
  EXPECT_EQ(stack_at(3), 0);
  EXPECT_EQ(stack_at(4), 3);  // three swaps before step 4
}

TEST_F(LiveTest, AForkIsASecondSessionFromTheSameStep) {
  LiveSessions live(options("fork"));
  const std::string id = json::parse(live.create(first_episode()))["session"];
  for (const char* action : {"agent", "left", "agent", "agent"}) live.step(id, action);
  const json parent_before = json::parse(live.state(id));
  std::string what;
  EXPECT_EQ(refusal([&] { live.fork(id, "wheels", "x"); }, &what), 400);
  EXPECT_EQ(refusal([&] { live.fork(id, "nav", "oracle", 2); }, &what), 409);
  const json f = json::parse(live.fork(id, "nav", "oracle", 4));
  const std::string fid = f["session"];
  EXPECT_NE(fid, id);
  EXPECT_EQ(f["t"], 4);
  EXPECT_EQ(f["stack"]["nav"], "oracle");
  EXPECT_EQ(f["forked_from"]["session"], id);
  EXPECT_EQ(f["forked_from"]["t"], 4);
  // The same pose at the same step; the parent goes on as it was, and lists the fork.
  EXPECT_EQ(f["position"], parent_before["position"]);
  EXPECT_EQ(f["yaw_deg"], parent_before["yaw_deg"]);
  const json parent = json::parse(live.state(id));
  EXPECT_EQ(parent["stack"]["nav"], "planner");
  ASSERT_EQ(parent["forks"].size(), 1u);
  EXPECT_EQ(parent["forks"][0]["session"], fid);
  // Both end; the fork's record holds the parent's first four actions, marked replayed.
  json a, b;
  while (!(a = json::parse(live.step(id, "agent")))["done"].get<bool>()) {
  }
  while (!(b = json::parse(live.step(fid, "agent")))["done"].get<bool>()) {
  }
  const EpisodeRecord pa = load_run_record(a["dir"].get<std::string>(), first_episode());
  const EpisodeRecord fb = load_run_record(b["dir"].get<std::string>(), first_episode());
  ASSERT_GE(fb.steps.size(), 5u);
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(*fb.steps[k].action, *pa.steps[k].action);
    EXPECT_LT((fb.steps[k].pose.position - pa.steps[k].pose.position).norm(), 1e-9);
    bool replayed = false;
    for (const auto& [n, v] : fb.steps[k].scalars) replayed |= n == "replayed" && v == 1;
    EXPECT_TRUE(replayed) << "step " << k;
  }
  for (const auto& [n, v] : fb.steps[5].scalars) EXPECT_NE(n, "replayed");
  EXPECT_TRUE(b["metrics"]["success"]) << b.dump();  // the oracle navigator to the GT point
}

TEST_F(LiveTest, AnIdleSessionIsClosedAndSaysSo) {
  LiveOptions o = options("idle");
  o.idle_timeout_s = 0.2;
  o.max_sessions = 1;
  LiveSessions live(o);
  const json s = json::parse(live.create(first_episode()));
  const std::string id = s["session"];
  live.step(id, "agent");
  EXPECT_EQ(refusal([&] { live.create(first_episode()); }), 503);  // one at a time
  EXPECT_EQ(live.reap(), 0);                                       // just used
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(live.reap(), 1);
  std::string what;
  EXPECT_EQ(refusal([&] { live.step(id, "agent"); }, &what), 410);
  EXPECT_NE(what.find("closed after 0.2 s without a request"), std::string::npos) << what;
  EXPECT_NE(what.find(s["dir"].get<std::string>()), std::string::npos) << what;
  // Its run is complete (the open episode not kept), and the place is free again.
  const fs::path dir = s["dir"].get<std::string>();
  EXPECT_EQ(parse_run_file(read_file(dir / "run.json"), "run.json").status, "complete");
  EXPECT_NO_THROW(live.create(first_episode()));
}

// The server with live episodes on an ephemeral port, serving on its own thread.
class LiveServer {
 public:
  explicit LiveServer(LiveOptions o)
      : server_({}, {}, std::move(o)),
        port_(server_.bind("127.0.0.1", 0)),
        thread_([this] { server_.serve(); }) {}
  ~LiveServer() {
    server_.stop();
    thread_.join();
  }
  int port() const { return port_; }

 private:
  WebServer server_;
  int port_;
  std::thread thread_;
};

httplib::Result post(httplib::Client& client, const std::string& path, bool marked = true) {
  httplib::Headers headers;
  if (marked) headers.emplace("X-Unscene", "live");
  return client.Post(path.c_str(), headers, "", "text/plain");
}

// A JSON error of one line.
void expect_error(const httplib::Result& r, int status, const std::string& words) {
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, status) << r->body;
  EXPECT_EQ(r->body.find('\n'), std::string::npos);
  const json j = json::parse(r->body);
  EXPECT_NE(j.at("error").get<std::string>().find(words), std::string::npos) << r->body;
}

TEST_F(LiveTest, TheEndpointsStepSwapAndRefuseOverHttp) {
  LiveServer server(options("http"));
  httplib::Client client("127.0.0.1", server.port());
  client.set_read_timeout(30, 0);
  const json catalogue = json::parse(client.Get("/api/live")->body);
  EXPECT_EQ(catalogue["episodes"].size(), 3u);
  EXPECT_EQ(catalogue["agents"][0]["preset"], "gtpoint+pointnav");
  expect_error(post(client, "/api/live/sessions?episode=" + first_episode(), false), 403,
               "X-Unscene: live");
  expect_error(client.Get(("/api/live/sessions/x/step?action=agent")), 405, "takes POST");
  const auto made = post(client, "/api/live/sessions?episode=" + first_episode());
  ASSERT_EQ(made->status, 200) << made->body;
  const json s = json::parse(made->body);
  const std::string base = "/api/live/sessions/" + s["session"].get<std::string>();
  expect_error(post(client, base + "/step?action=jump"), 400, "unknown action");
  expect_error(post(client, base + "/swap?component=wheels&to=x"), 400, "unknown component");
  expect_error(post(client, "/api/live/sessions/live-77/step?action=agent"), 404,
               "no live session");
  expect_error(post(client, base + "/step"), 400, "missing ?action=");
  const json one = json::parse(post(client, base + "/step?action=agent&expect=0")->body);
  EXPECT_EQ(one["t"], 1);
  expect_error(post(client, base + "/step?action=agent&expect=0"), 409, "is at step 1, not 0");
  const auto frame = client.Get(base + "/frame.png");
  ASSERT_EQ(frame->status, 200);
  EXPECT_EQ(frame->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(client.Get(base + "/frames/1.png")->body, frame->body);
  expect_error(client.Get(base + "/frames/9.png"), 404, "no frame 9");
  const json swapped = json::parse(post(client, base + "/swap?component=nav&to=oracle")->body);
  EXPECT_EQ(swapped["stack"]["nav"], "oracle");
  // The session's run is served with the others from the start.
  const json runs = json::parse(client.Get("/api/runs")->body);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0]["index"], s["run"]);
  EXPECT_EQ(runs[0]["name"], "http/" + s["session"].get<std::string>());
  EXPECT_EQ(runs[0]["status"], "running");
  EXPECT_EQ(runs[0]["live"]["session"], s["session"]);  // the runs page links it to its page
  EXPECT_EQ(runs[0]["live"]["t"], 1);
  // Stopped, its episode opens on the viewer's own pages.
  EXPECT_TRUE(json::parse(post(client, base + "/step?action=stop")->body)["done"]);
  const std::string episode =
      "/api/runs/" + std::to_string(s["run"].get<int>()) + "/episodes/" + first_episode();
  const json detail = json::parse(client.Get(episode)->body);
  EXPECT_EQ(detail["frames"], 4);
  EXPECT_EQ(client.Get(episode + "/frames/2.png")->status, 200);
  EXPECT_TRUE(json::parse(post(client, base + "/close")->body)["closed"]);
  expect_error(client.Get(base), 410, "was closed");
  const json closed = json::parse(client.Get("/api/runs")->body);
  EXPECT_EQ(closed[0]["status"], "complete");
  EXPECT_TRUE(closed[0]["live"].is_null());
}

// Episodes made by a click on a house's map (make_episode): a valid one is the file's episode
// made again from its start, and steps; a start off the navmesh, a target type the house has
// not, and a start in a room of the target type are refused with the rule they break.
TEST_F(LiveTest, AnEpisodeMadeByAClickStepsAndBadClicksAreRefused) {
  LiveSessions live(options("click"));
  const Episode file = load_episodes(*root_ / "episodes.json.gz").front();
  const HouseSet houses(*houses_);
  const House& house = houses.get(file.scene_id);
  const std::string target(name_of(file.target));
  const json made = json::parse(
      live.create_at(file.scene_id, file.start_position.x(), file.start_position.z(), 30, target));
  EXPECT_EQ(made["episode_id"], "click-1");
  EXPECT_EQ(made["scene_id"], file.scene_id);
  EXPECT_EQ(made["target_room_type"], target);
  // The generator's P_GT and l, from the same start.
  EXPECT_NEAR(made["geodesic_distance"].get<double>(), file.geodesic_distance, 1e-3);
  EXPECT_NEAR(made["yaw_deg"].get<double>(), 30, 1e-6);
  const std::string id = made["session"];
  for (int t = 0; t < 3; ++t) EXPECT_EQ(json::parse(live.step(id, "agent"))["t"], t + 1);
  const json stopped = json::parse(live.step(id, "stop"));
  EXPECT_TRUE(stopped["done"]);
  const EpisodeRecord record =
      load_record(fs::path(stopped["dir"].get<std::string>()) / "episodes" / "click-1");
  EXPECT_EQ(record.steps.size(), 5u);
  EXPECT_NEAR((record.episode.goal_position() - file.goal_position()).norm(), 0, 1e-3);
  EXPECT_NEAR(record.episode.start_yaw, 30 * M_PI / 180, 1e-9);

  std::string what;
  // Off the navmesh: outside the house, and on an obstacle well inside a room.
  const MapGrid& g = house.topdown.grid;
  EXPECT_EQ(
      refusal([&] { live.create_at(file.scene_id, g.origin_x - 3, g.origin_z - 3, 0, target); },
              &what),
      400);
  EXPECT_NE(what.find("no episode from this click: start on the navmesh: "), std::string::npos)
      << what;
  std::optional<Vec2> obstacle;
  for (int i = 0; i < g.size() && !obstacle; ++i) {
    const Cell c{i / g.cols, i % g.cols};
    bool clear = house.topdown.room[i] >= 0;
    for (int dr = -6; dr <= 6 && clear; ++dr)
      for (int dc = -6; dc <= 6 && clear; ++dc) {
        const Cell n{c.row + dr, c.col + dc};
        clear = g.in_bounds(n) && !house.topdown.navigable[g.index(n)];
      }
    if (clear) obstacle = g.cell_to_world(c);
  }
  ASSERT_TRUE(obstacle) << "no obstacle 30 cm across in the golden house";
  EXPECT_EQ(refusal([&] { live.create_at(file.scene_id, obstacle->x(), obstacle->y(), 0, target); },
                    &what),
            400);
  EXPECT_NE(what.find("start on the navmesh: "), std::string::npos) << what;
  EXPECT_NE(what.find("is not navigable"), std::string::npos) << what;
  // A target type the house has not: the golden house has them all, the two-room house (its
  // living room and bedroom) served beside it has no kitchen.
  const HousePlan two_rooms = testing::two_room_plan();
  LiveOptions with_two = options("click-two");
  with_two.houses = testing::write_plans("live-click", {two_rooms});
  fs::copy_file(*houses_ / (file.scene_id + ".house.json"),
                with_two.houses / (file.scene_id + ".house.json"));
  LiveSessions two(with_two);
  EXPECT_EQ(refusal([&] { two.create_at(two_rooms.id, 2, 2, 0, "kitchen"); }, &what), 400);
  EXPECT_NE(what.find("target type present: house " + two_rooms.id +
                      " has no kitchen (it has bedroom, living_room)"),
            std::string::npos)
      << what;
  // There a click in the living room makes an episode to the bedroom next door.
  const json next_door = json::parse(two.create_at(two_rooms.id, 2, 2, 90, "bedroom"));
  EXPECT_GT(next_door["geodesic_distance"].get<double>(), 2);
  EXPECT_EQ(json::parse(two.step(next_door["session"], "agent"))["t"], 1);
  // A start in a room of the target type already, an unknown type and an unknown house.
  EXPECT_EQ(refusal(
                [&] {
                  live.create_at(file.scene_id, file.goal_position().x(), file.goal_position().z(),
                                 0, target);
                },
                &what),
            400);
  EXPECT_NE(what.find("start outside the target type: "), std::string::npos) << what;
  EXPECT_EQ(refusal([&] { live.create_at(file.scene_id, 0, 0, 0, "attic"); }, &what), 400);
  EXPECT_NE(what.find("unknown target type 'attic'"), std::string::npos) << what;
  EXPECT_EQ(refusal([&] { live.create_at("no-such-house", 0, 0, 0, target); }, &what), 404);
  // Nothing refused opened a session.
  EXPECT_EQ(live.open_sessions(), 1);
}

TEST_F(LiveTest, AClickEpisodeOverHttp) {
  LiveServer server(options("click-http"));
  httplib::Client client("127.0.0.1", server.port());
  client.set_read_timeout(30, 0);
  const Episode file = load_episodes(*root_ / "episodes.json.gz").front();
  const json catalogue = json::parse(client.Get("/api/live")->body);
  EXPECT_NE(std::find(catalogue["houses"].begin(), catalogue["houses"].end(), file.scene_id),
            catalogue["houses"].end());
  const json house = json::parse(client.Get("/api/live/houses/" + file.scene_id)->body);
  const HouseSet houses(*houses_);
  const MapGrid& g = houses.get(file.scene_id).topdown.grid;
  EXPECT_EQ(house["grid"]["cols"], g.cols);
  EXPECT_EQ(house["grid"]["rows"], g.rows);
  EXPECT_NE(std::find(house["targets"].begin(), house["targets"].end(),
                      std::string(name_of(file.target))),
            house["targets"].end());
  const auto map = client.Get("/api/live/houses/" + file.scene_id + "/map.png");
  ASSERT_EQ(map->status, 200);
  EXPECT_EQ(map->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(map->body.substr(1, 3), "PNG");
  expect_error(client.Get("/api/live/houses/nowhere"), 404, "no house 'nowhere'");
  char query[256];
  std::snprintf(query, sizeof query,
                "/api/live/sessions?house=%s&x=%.3f&z=%.3f&yaw_deg=-90&target=%s",
                file.scene_id.c_str(), file.start_position.x(), file.start_position.z(),
                std::string(name_of(file.target)).c_str());
  const auto made = post(client, query);
  ASSERT_EQ(made->status, 200) << made->body;
  const json s = json::parse(made->body);
  EXPECT_EQ(s["episode_id"], "click-1");
  const std::string base = "/api/live/sessions/" + s["session"].get<std::string>();
  EXPECT_EQ(json::parse(post(client, base + "/step?action=agent&expect=0")->body)["t"], 1);
  expect_error(
      post(client, "/api/live/sessions?house=" + file.scene_id +
                       "&x=-999&z=-999&yaw_deg=0&target=" + std::string(name_of(file.target))),
      400, "start on the navmesh");
  expect_error(post(client, "/api/live/sessions?house=" + file.scene_id +
                                "&x=abc&z=0&yaw_deg=0&target=kitchen"),
               400, "x must be a number");
  expect_error(post(client, "/api/live/sessions?house=" + file.scene_id + "&x=0&z=0&yaw_deg=0"),
               400, "missing ?target=");
}

TEST_F(LiveTest, AForkAndItsParentAreComparedOnOneMap) {
  LiveServer server(options("forkmap"));
  httplib::Client client("127.0.0.1", server.port());
  client.set_read_timeout(30, 0);
  const json s = json::parse(post(client, "/api/live/sessions?episode=" + first_episode())->body);
  const std::string base = "/api/live/sessions/" + s["session"].get<std::string>();
  for (int k = 0; k < 3; ++k) post(client, base + "/step?action=agent");
  const auto forked = post(client, base + "/fork?component=nav&to=oracle&expect=3");
  ASSERT_EQ(forked->status, 200) << forked->body;
  const json f = json::parse(forked->body);
  const std::string fork_base = "/api/live/sessions/" + f["session"].get<std::string>();
  for (int k = 0; k < 4; ++k) post(client, fork_base + "/step?action=agent");
  EXPECT_TRUE(json::parse(post(client, base + "/step?action=stop")->body)["done"]);
  EXPECT_TRUE(json::parse(post(client, fork_base + "/step?action=stop")->body)["done"]);
  // The compare page's overlay: the parent's frame with the fork's path on it.
  const std::string frame = "/api/runs/" + std::to_string(s["run"].get<int>()) + "/episodes/" +
                            first_episode() +
                            "/frames/4.png?with=" + std::to_string(f["run"].get<int>());
  const auto overlay = client.Get(frame);
  ASSERT_EQ(overlay->status, 200) << overlay->body;
  EXPECT_EQ(overlay->get_header_value("Content-Type"), "image/png");
}

TEST_F(LiveTest, TwoClientsOfOneSessionAreServedOneStepAtATime) {
  LiveServer server(options("two"));
  httplib::Client setup("127.0.0.1", server.port());
  const json s = json::parse(post(setup, "/api/live/sessions?episode=" + first_episode())->body);
  const std::string base = "/api/live/sessions/" + s["session"].get<std::string>();
  std::mutex mutex;
  std::vector<int> seen;
  std::atomic<int> failures{0};
  auto client = [&](const char* action) {
    httplib::Client c("127.0.0.1", server.port());
    c.set_read_timeout(30, 0);
    for (int k = 0; k < 4; ++k) {
      const auto r = post(c, base + "/step?action=" + action);
      if (!r || r->status != 200) {
        ++failures;
        continue;
      }
      std::lock_guard<std::mutex> lock(mutex);
      seen.push_back(json::parse(r->body)["t"]);
    }
  };
  std::thread a(client, "agent"), b(client, "left");
  a.join();
  b.join();
  EXPECT_EQ(failures, 0);
  // Every answer names its own step: eight steps, each answered once.
  EXPECT_EQ(std::set<int>(seen.begin(), seen.end()), (std::set<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(json::parse(setup.Get(base)->body)["t"], 8);
}

TEST_F(LiveTest, AnIdleSessionIsReapedByTheServer) {
  LiveOptions o = options("reaped");
  o.idle_timeout_s = 0.3;
  o.reaper = true;
  LiveServer server(o);
  httplib::Client client("127.0.0.1", server.port());
  const json s = json::parse(post(client, "/api/live/sessions?episode=" + first_episode())->body);
  const std::string base = "/api/live/sessions/" + s["session"].get<std::string>();
  EXPECT_EQ(client.Get(base)->status, 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  expect_error(post(client, base + "/step?action=agent"), 410, "without a request");
  EXPECT_EQ(json::parse(client.Get("/api/live/sessions")->body).size(), 0u);
}

}  // namespace
}  // namespace unscene
