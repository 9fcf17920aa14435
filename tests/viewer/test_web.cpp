// The web viewer's API, with the server started in process on an ephemeral port.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <thread>

#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/video_writer.h"
#include "viewer/web/web_server.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

class WebTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("web"));
    const fs::path houses = testing::golden_house_with_episodes(*root_, 4, 3);
    for (const char* agent : {"shortest-path", "random"}) {
      RunConfig c;
      c.houses = houses;
      c.episodes = *root_ / "episodes.json.gz";
      c.out = *root_ / agent;
      c.agent.preset = agent;
      c.video = std::string(agent) == "shortest-path";
      c.video_options.frames = c.video;
      c.progress = false;
      run_episodes(c);
    }
    // Something outside the runs that a symlink inside one points to.
    write_file_atomic(*root_ / "secret.txt", "secret");
    fs::create_directory_symlink(*root_ / "shortest-path" / "episodes" / "0",
                                 *root_ / "random" / "episodes" / "linked");
    server_ = new testing::ServingThread({*root_ / "shortest-path", *root_ / "random"});
    port_ = server_->port();
  }
  static void TearDownTestSuite() {
    delete server_;
    delete root_;
  }
  static httplib::Result get(const std::string& path) {
    httplib::Client client("127.0.0.1", port_);
    client.set_read_timeout(20, 0);
    return client.Get(path.c_str());
  }
  static fs::path* root_;
  static testing::ServingThread* server_;
  static int port_;
};
fs::path* WebTest::root_ = nullptr;
testing::ServingThread* WebTest::server_ = nullptr;
int WebTest::port_ = 0;

TEST_F(WebTest, ServesTheAppAndTheRunSummaries) {
  const auto page = get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<script type=\"module\" src=\"/app.js\">"), std::string::npos);
  EXPECT_EQ(get("/app.js")->status, 200);
  const auto runs = get("/api/runs");
  ASSERT_EQ(runs->status, 200);
  const json j = json::parse(runs->body);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["agent"], "shortest-path");
  EXPECT_EQ(j[0]["summary"]["episodes"], 4);
  EXPECT_EQ(j[1]["agent"], "random");
  // Named by their paths below the directory that holds both; counted as they finish.
  EXPECT_EQ(j[0]["name"], "shortest-path");
  EXPECT_EQ(j[1]["name"], "random");
  EXPECT_EQ(j[0]["episodes_done"], 4);
  EXPECT_EQ(j[0]["episodes_total"], 4);
}

TEST_F(WebTest, AClipBetweenTwoStepsIsEncodedOnDemand) {
  const auto clip = get("/api/runs/0/episodes/0/clip.mp4?from=2&to=6");
  ASSERT_EQ(clip->status, 200);
  EXPECT_EQ(clip->get_header_value("Content-Type"), "video/mp4");
  const fs::path file = *root_ / "clip.mp4";
  write_file_atomic(file, clip->body);
  const VideoInfo info = probe_video(file);
  EXPECT_EQ(info.frames, 5);
  EXPECT_EQ(info.codec, "h264");
  EXPECT_EQ(get("/api/runs/0/episodes/0/clip.mp4?from=6&to=2")->status, 400);
  EXPECT_EQ(get("/api/runs/0/episodes/0/clip.mp4?from=0&to=700")->status, 400);
  EXPECT_EQ(get("/api/runs/0/episodes/0/clip.mp4?from=0&to=5000")->status, 400);
  EXPECT_EQ(get("/api/runs/0/episodes/0/clip.mp4?from=500&to=510")->status, 404);
  EXPECT_EQ(get("/api/runs/0/episodes/0/clip.mp4")->status, 400);
}

TEST_F(WebTest, TwoRunsOfOneNameInDifferentDirectoriesAreToldApart) {
  for (const char* experiment : {"a", "b"}) {
    const fs::path run = *root_ / "experiments" / experiment / "random";
    fs::create_directories(run.parent_path());
    fs::copy(*root_ / "random", run, fs::copy_options::recursive | fs::copy_options::skip_symlinks);
  }
  const testing::ServingThread server(
      {*root_ / "experiments" / "a" / "random", *root_ / "experiments" / "b" / "random"});
  httplib::Client client("127.0.0.1", server.port());
  const json j = json::parse(client.Get("/api/runs")->body);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["name"], "a/random");
  EXPECT_EQ(j[1]["name"], "b/random");
}

TEST_F(WebTest, EpisodeListsAndFilters) {
  const json all = json::parse(get("/api/runs/0/episodes")->body);
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[0]["episode_id"], "0");
  EXPECT_EQ(json::parse(get("/api/runs/0/episodes?success=1")->body).size(), 4u);
  EXPECT_EQ(json::parse(get("/api/runs/1/episodes?success=1")->body).size(), 0u);
  const std::string target = all[0]["target_room_type"];
  for (const json& e : json::parse(get("/api/runs/0/episodes?target=" + target)->body))
    EXPECT_EQ(e["target_room_type"], target);
  const json detail = json::parse(get("/api/runs/0/episodes/0")->body);
  EXPECT_EQ(detail["frames"], detail["steps"].size() + 1);
  EXPECT_TRUE(detail["has_video"]);
  EXPECT_TRUE(detail["steps"][1].contains("point_error"));
}

TEST_F(WebTest, AFrameIsTheRecordedFrame) {
  const auto frame = get("/api/runs/0/episodes/0/frames/3.png");
  ASSERT_EQ(frame->status, 200);
  EXPECT_EQ(frame->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(frame->body, read_file(*root_ / "shortest-path" / "episodes" / "0" / "frame_0003.png"));
  EXPECT_EQ(get("/api/runs/0/episodes/0/frames/3.png?scale=2")->status, 200);
  EXPECT_EQ(get("/api/runs/0/episodes/0/video.mp4")->status, 200);
  // Without a plan in the record, the planner's layer changes nothing; a bad value is a 400.
  EXPECT_EQ(get("/api/runs/0/episodes/0/frames/3.png?planner=0")->body, frame->body);
  EXPECT_EQ(get("/api/runs/0/episodes/0/frames/3.png?planner=2")->status, 400);
  EXPECT_EQ(json::parse(get("/api/runs/0/episodes/0")->body)["has_planner"], false);
  // Compare: the random run's path overlaid on the oracle's frame.
  const auto overlaid = get("/api/runs/0/episodes/0/frames/3.png?with=1");
  ASSERT_EQ(overlaid->status, 200);
  EXPECT_NE(overlaid->body, frame->body);
  EXPECT_EQ(get("/api/runs/0/episodes/0/frames/3.png?with=9")->status, 404);
  EXPECT_EQ(get("/api/runs/0/episodes/0/frames/3.png?with=x")->status, 400);
}

TEST_F(WebTest, RefusesEverythingOutsideTheRuns) {
  for (const char* path :
       {"/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/..%2f..%2fetc%2fpasswd", "//etc/passwd",
        "/api/runs/0/episodes/..", "/api/runs/0/episodes/%2e%2e/frames/1.png",
        "/api/runs/0/episodes/..%2f..%2fsecret.txt/video.mp4", "/api/runs/9/episodes",
        "/api/runs/0/episodes/404", "/api/runs/0/episodes/0/frames/99999.png", "/secret.txt",
        "/api/runs/1/episodes/linked/video.mp4", "/api/runs/1/episodes/linked"}) {
    const auto r = get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_GE(r->status, 400) << path;
    EXPECT_LT(r->status, 500) << path;
    EXPECT_EQ(r->body.find("secret"), std::string::npos) << path;
    EXPECT_NO_THROW(json::parse(r->body)) << path;
  }
  EXPECT_EQ(get("/api/runs/0/episodes/0/frames/1.png?scale=99")->status, 400);
}

TEST_F(WebTest, ALiveRunIsReadFromItsCompletionMarks) {
  const fs::path live = *root_ / "random";
  const std::string run_json = read_file(live / "run.json");
  write_file_atomic(
      live / "run.json",
      json{{"status", "running"}, {"config", json::parse(run_json)["config"]}}.dump());
  fs::remove(live / "metrics.jsonl");
  fs::remove(live / "episodes" / "2" / "metrics.json");  // not finished yet
  const json list = json::parse(get("/api/runs/1/episodes")->body);
  EXPECT_EQ(list.size(), 3u);
  write_file_atomic(live / "run.json", run_json);
}

// Issue 15: a corrupt run.json or metrics.jsonl reached the browser as the parser's bare text.
TEST_F(WebTest, ACorruptRunFileIsAnErrorNamingTheFileAndLine) {
  const fs::path run = *root_ / "shortest-path";
  const std::string metrics = read_file(run / "metrics.jsonl");
  write_file_atomic(run / "metrics.jsonl",
                    metrics.substr(0, metrics.find('\n') + 1) + "{\"episode_id\": \n");
  const auto list = get("/api/runs/0/episodes");
  ASSERT_TRUE(list);
  EXPECT_GE(list->status, 400);
  const std::string error = json::parse(list->body).value("error", "");
  EXPECT_NE(error.find("metrics.jsonl:2: not valid JSON"), std::string::npos) << error;
  write_file_atomic(run / "metrics.jsonl", metrics);

  const std::string info = read_file(run / "run.json");
  write_file_atomic(run / "run.json", "{\"status\": ");
  const auto runs = get("/api/runs");
  ASSERT_TRUE(runs);
  const std::string message = json::parse(runs->body).value("error", "");
  EXPECT_NE(message.find("run.json: not valid JSON"), std::string::npos) << message;
  write_file_atomic(run / "run.json", info);
}

}  // namespace
}  // namespace unscene
