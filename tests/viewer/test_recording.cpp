// Episodes watched while they are recorded (issue 16): a RunRecorder driven by hand publishes
// its open episode in recording/<id>/, the viewer lists it and serves its steps so far through
// the episode endpoints, and once the episode ends the recording is gone and the record is what
// `unscene run` writes. Torn and bad recordings give errors naming the file, never a crash.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "agent/presets.h"
#include "sim/env.h"
#include "sim/error.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/record.h"
#include "viewer/run/recorder.h"
#include "viewer/run/run_driver.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

json get_json(int port, const std::string& path, int expect_status = 200) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(20, 0);
  const auto r = client.Get(path.c_str());
  EXPECT_TRUE(r) << path;
  if (!r) return json();
  EXPECT_EQ(r->status, expect_status) << path << ": " << r->body;
  return json::parse(r->body);
}

int status_of(int port, const std::string& path) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(20, 0);
  const auto r = client.Get(path.c_str());
  return r ? r->status : -1;
}

void append(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::app) << bytes;
}

// Belief maps that differ from step to step, for the recording's beliefs.part.
BeliefMaps beliefs_of_step(int t) {
  BeliefMaps b(16);
  for (int type = 0; type < kNumTargetTypes; ++type)
    for (int row = 0; row < b.size; ++row)
      for (int col = 0; col < b.size; ++col) {
        const float p2 = ((row + col + t + type) % 5) / 5.0f;
        b.at(type, 2, row, col) = p2;
        b.at(type, 1, row, col) = (1 - p2) / 2;
        b.at(type, 0, row, col) = (1 - p2) / 2;
      }
  return b;
}

class RecordingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("recording"));
    houses_ = new fs::path(testing::golden_house_with_episodes(*root_, 2, 5));
    episodes_ = new std::vector<Episode>(load_episodes(*root_ / "episodes.json.gz"));
    set_ = new HouseSet(*houses_);
  }
  static void TearDownTestSuite() {
    delete set_;
    delete episodes_;
    delete houses_;
    delete root_;
  }
  static RecorderOptions options(const std::string& name) {
    RecorderOptions o;
    o.out = *root_ / name;
    o.houses = *houses_;
    o.agent = "gtpoint+pointnav";
    o.nav = "oracle";
    o.episodes = (*root_ / "episodes.json.gz").string();
    o.publish_interval_s = 0;  // every step, for the test to see each
    return o;
  }
  static fs::path* root_;
  static fs::path* houses_;
  static std::vector<Episode>* episodes_;
  static HouseSet* set_;
};
fs::path* RecordingTest::root_ = nullptr;
fs::path* RecordingTest::houses_ = nullptr;
std::vector<Episode>* RecordingTest::episodes_ = nullptr;
HouseSet* RecordingTest::set_ = nullptr;

TEST_F(RecordingTest, AnEpisodeIsServedUpToItsLatestStepWhileRecordedAndItsRecordIsUnchanged) {
  RunConfig c;
  c.houses = *houses_;
  c.episodes = *root_ / "episodes.json.gz";
  c.out = *root_ / "by-run";
  c.agent = AgentOptions("gtpoint+pointnav", "oracle");
  c.renderer = "none";
  c.progress = false;
  c.threads = 2;
  c.publish_interval_s = 0;
  run_episodes(c);
  EXPECT_FALSE(fs::exists(c.out / kRecordingDir)) << "a complete run leaves no recording";

  const RecorderOptions o = options("watched");
  RunRecorder recorder(o);
  const testing::ServingThread server({o.out});
  const int port = server.port();
  const Episode& e = episodes_->front();
  const House& house = set_->get(e.scene_id);
  Env env(house);
  Observation obs = env.reset(e);
  auto agent = make_agent(c.agent, env.ground_truth(), 0);
  agent->reset(obs);
  recorder.start_episode(house, env);
  const fs::path recording = o.out / kRecordingDir / e.episode_id;
  const std::string episode = "/api/runs/0/episodes/" + e.episode_id;
  std::string published;
  for (int t = 1; !env.done(); ++t) {
    const Action action = agent->act(obs);
    const AgentDebug debug = agent->debug();
    obs = env.step(action);
    recorder.log_step(action, debug);
    published = read_file(recording / "steps.jsonl");
    if (t > 6) continue;  // the server is asked about the first steps
    const json runs = get_json(port, "/api/runs");
    ASSERT_EQ(runs[0]["recording"].size(), 1u) << runs.dump();
    const json& listed = runs[0]["recording"][0];
    EXPECT_EQ(listed["episode_id"], e.episode_id);
    EXPECT_EQ(listed["t"], t);
    EXPECT_EQ(listed["state"], "recording");
    EXPECT_EQ(listed["target_room_type"], std::string(name_of(e.target)));
    EXPECT_EQ(runs[0]["episodes_done"], 0);
    const json detail = get_json(port, episode);
    EXPECT_TRUE(detail["in_progress"]);
    EXPECT_EQ(detail["recording"]["state"], "recording");
    EXPECT_EQ(detail["recording"]["t"], t);
    EXPECT_TRUE(detail["metrics"].is_null());
    EXPECT_FALSE(detail["has_beliefs"]);
    EXPECT_EQ(detail["frames"], t + 1);  // a frame a step, no final frame yet
    ASSERT_EQ(detail["steps"].size(), static_cast<size_t>(t + 1));
    EXPECT_EQ(detail["steps"][t]["action"], std::string(name_of(action)));
    EXPECT_EQ(status_of(port, episode + "/frames/" + std::to_string(t) + ".png"), 200);
    EXPECT_EQ(status_of(port, episode + "/frames/" + std::to_string(t + 1) + ".png"), 404);
    if (t == 3) {
      EXPECT_EQ(status_of(port, episode + "/frames/2/map.svg"), 200);
      EXPECT_EQ(status_of(port, episode + "/clip.mp4?from=0&to=3"), 200);
      EXPECT_EQ(status_of(port, episode + "/video.mp4"), 404);
    }
  }
  // The lines published are the record's, as it will be saved.
  recorder.end_episode();
  const fs::path saved = o.out / "episodes" / e.episode_id;
  const std::string steps = read_file(saved / "steps.jsonl");
  EXPECT_EQ(steps.substr(0, published.size()), published);
  EXPECT_EQ(published, steps);  // published after every step
  EXPECT_FALSE(fs::exists(recording)) << "the recording outlived the episode";
  EXPECT_EQ(steps, read_file(c.out / "episodes" / e.episode_id / "steps.jsonl"));
  EXPECT_EQ(read_file(saved / "metrics.json"),
            read_file(c.out / "episodes" / e.episode_id / "metrics.json"));
  const json runs = get_json(port, "/api/runs");
  EXPECT_TRUE(runs[0]["recording"].empty());
  EXPECT_EQ(runs[0]["episodes_done"], 1);
  const json detail = get_json(port, episode);
  EXPECT_FALSE(detail["in_progress"]);
  EXPECT_TRUE(detail["recording"].is_null());
  EXPECT_EQ(detail["frames"], detail["steps"].size() + 1);
  EXPECT_EQ(detail["metrics"]["episode_id"], e.episode_id);
  recorder.close();
  EXPECT_FALSE(fs::exists(o.out / kRecordingDir));
}

TEST_F(RecordingTest, BeliefMapsArePublishedWithTheirStepsAndTornTailsWaitForTheNextRead) {
  // An agent whose maps begin at its third step, published at a rate that skips some calls.
  const Episode& e = episodes_->front();
  const House& house = set_->get(e.scene_id);
  Env env(house);
  env.reset(e);
  EpisodeRecorder recorder(house, env);
  const fs::path run = *root_ / "beliefs";
  EpisodePublisher publisher(run, e, "gl", 0);
  // Another that publishes the first step only: the maps come after, none of them published.
  EpisodePublisher seldom(*root_ / "beliefs-seldom", e, "gl", 3600);
  for (int t = 1; t <= 8; ++t) {
    env.step(t % 3 ? Action::turn_left : Action::move_forward);
    AgentDebug debug;
    if (t >= 3) debug.beliefs = beliefs_of_step(t);
    recorder.record(debug);
    publisher.publish(recorder.so_far());
    seldom.publish(recorder.so_far());
  }
  const fs::path dir = run / kRecordingDir / e.episode_id;
  const RecordFileReader read = [](const fs::path& path) -> std::optional<std::string> {
    if (!fs::exists(path)) return std::nullopt;
    return read_file(path);
  };
  Recording r = load_recording(dir, read);
  const EpisodeRecord whole = recorder.finish();
  ASSERT_EQ(r.record.steps.size(), 9u);
  ASSERT_EQ(r.record.beliefs.size(), 9u);
  EXPECT_EQ(encode_beliefs(r.record.beliefs), encode_beliefs(whole.beliefs));
  EXPECT_EQ(steps_to_jsonl(r.record.steps), steps_to_jsonl(whole.steps));
  EXPECT_EQ(r.record.episode.episode_id, e.episode_id);
  EXPECT_EQ(r.record.renderer, "gl");
  EXPECT_FALSE(recording_writer_gone(r));
  const Recording listed = load_recording(dir, read, false);  // without decoding the maps
  EXPECT_EQ(listed.record.steps.size(), 9u);
  EXPECT_TRUE(listed.has_maps);
  EXPECT_TRUE(listed.record.beliefs.empty());

  // A torn last line, and a torn chunk of maps: the whole ones are read, the rest waits.
  append(dir / "steps.jsonl", "{\"t\": 9, \"posit");
  EXPECT_EQ(load_recording(dir, read).record.steps.size(), 9u);
  append(dir / "beliefs.part", std::string("\x10\x00\x00\x00\x40\x00", 6));
  EXPECT_EQ(load_recording(dir, read).record.steps.size(), 9u);
  // Steps whose maps are not on disk yet are left for the next read.
  const std::string chunks = read_file(dir / "beliefs.part");
  write_file_atomic(dir / "beliefs.part", chunks.substr(0, chunks.size() / 2));
  r = load_recording(dir, read);
  EXPECT_LT(r.record.steps.size(), 9u);
  EXPECT_EQ(r.record.beliefs.size(), r.record.steps.size());

  // Saved, the record is save_record's byte for byte, its maps published or not.
  const std::string line = metrics_to_json_line(e.episode_id, e.scene_id, e.target, whole.metrics);
  save_record(whole, *root_ / "saved" / "plain", line);
  publisher.save(whole, *root_ / "saved" / "published", line);
  seldom.save(whole, *root_ / "saved" / "seldom", line);
  for (const char* file : {"episode.json", "steps.jsonl", "beliefs.bin"}) {
    const std::string plain = read_file(*root_ / "saved" / "plain" / file);
    EXPECT_EQ(read_file(*root_ / "saved" / "published" / file), plain) << file;
    EXPECT_EQ(read_file(*root_ / "saved" / "seldom" / file), plain) << file;
  }
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(fs::exists(*root_ / "beliefs-seldom" / kRecordingDir / e.episode_id));
}

TEST_F(RecordingTest, BadRecordingsAreErrorsNamingTheFileAndInterruptedOnesAreNotLive) {
  const RecorderOptions o = options("bad");
  const Episode& e = episodes_->front();
  const House& house = set_->get(e.scene_id);
  const fs::path dir = o.out / kRecordingDir / e.episode_id;
  const std::string path = "/api/runs/0/episodes/" + e.episode_id;
  {
    auto recorder = std::make_unique<RunRecorder>(o);
    Env env(house);
    env.reset(e);
    recorder->start_episode(house, env);
    for (int t = 0; t < 4; ++t) {
      env.step(Action::turn_left);
      recorder->log_step(Action::turn_left, {});
    }
    const testing::ServingThread server({o.out});
    const int port = server.port();
    const std::string head = read_file(dir / "episode.json");
    const std::string steps = read_file(dir / "steps.jsonl");
    // A torn last line is left out; a bad whole line is an error naming the file and line.
    append(dir / "steps.jsonl", "{\"t\": 5, \"posi");
    EXPECT_EQ(get_json(port, path)["recording"]["t"], 4);
    write_file_atomic(dir / "steps.jsonl", steps + "{\"t\": 7}\n");
    const std::string bad_line = get_json(port, path, 500).value("error", "");
    EXPECT_NE(bad_line.find("steps.jsonl:6: field 't' = 7, expected 5"), std::string::npos)
        << bad_line;
    EXPECT_EQ(status_of(port, path + "/frames/1.png"), 500);
    const json listed = get_json(port, "/api/runs")[0]["recording"];
    ASSERT_EQ(listed.size(), 1u);
    EXPECT_EQ(listed[0]["state"], "unreadable");
    EXPECT_NE(listed[0].value("error", "").find("steps.jsonl:6"), std::string::npos);
    write_file_atomic(dir / "steps.jsonl", steps);
    // The head: not JSON, of another format, without its writer.
    json without_writer = json::parse(head);
    without_writer.erase("writer");
    for (const auto& [text, problem] : std::vector<std::pair<std::string, std::string>>{
             {"{\"format\": ", "episode.json: not valid JSON"},
             {R"({"format": "unscene.episode", "version": 1})",
              "episode.json: not an episode being recorded"},
             {without_writer.dump(), "episode.json: field 'writer' must be {pid, host}"}}) {
      write_file_atomic(dir / "episode.json", text);
      const std::string error = get_json(port, path, 500).value("error", "");
      EXPECT_NE(error.find(problem), std::string::npos) << error;
      EXPECT_EQ(get_json(port, "/api/runs")[0]["recording"][0]["state"], "unreadable");
    }
    write_file_atomic(dir / "episode.json", head);
    // Maps of an impossible size are no torn write.
    write_file_atomic(dir / "beliefs.part", std::string("\xff\xff\x00\x00\x04\x00\x00\x00", 8));
    const std::string maps = get_json(port, path, 500).value("error", "");
    EXPECT_NE(maps.find("beliefs.part: step 0: belief map size out of range"), std::string::npos)
        << maps;
    fs::remove(dir / "beliefs.part");
    // Before its first step a recording is not listed, and its page is a 404 that says why.
    write_file_atomic(dir / "steps.jsonl", "");
    EXPECT_TRUE(get_json(port, "/api/runs")[0]["recording"].empty());
    EXPECT_NE(get_json(port, path, 404).value("error", "").find("has no step yet"),
              std::string::npos);
    write_file_atomic(dir / "steps.jsonl", steps);
    EXPECT_EQ(get_json(port, "/api/runs")[0]["recording"][0]["state"], "recording");
    // A writer that is gone (a dead pid of this host) while run.json still says running.
    json dead = json::parse(head);
    dead["writer"]["pid"] = 1 << 22;  // above Linux's pid_max
    write_file_atomic(dir / "episode.json", dead.dump());
    EXPECT_EQ(get_json(port, "/api/runs")[0]["recording"][0]["state"], "interrupted");
    EXPECT_EQ(get_json(port, path)["recording"]["state"], "interrupted");
    write_file_atomic(dir / "episode.json", head);
  }
  // The recorder dropped without close(): the run failed, its episode was interrupted.
  EXPECT_NE(read_file(o.out / "run.json").find("\"failed\""), std::string::npos);
  ASSERT_TRUE(fs::exists(dir / "steps.jsonl"));
  {
    const testing::ServingThread server({o.out});
    const json listed = get_json(server.port(), "/api/runs")[0]["recording"];
    ASSERT_EQ(listed.size(), 1u);
    EXPECT_EQ(listed[0]["state"], "interrupted");
    EXPECT_EQ(listed[0]["t"], 4);
    EXPECT_EQ(get_json(server.port(), path)["recording"]["state"], "interrupted");
  }
  // A resume removes the recordings of writers that are gone, never a live one's.
  const fs::path live = o.out / kRecordingDir / "live";
  fs::copy(dir, live);
  json dead = json::parse(read_file(dir / "episode.json"));
  dead["writer"]["pid"] = 1 << 22;
  write_file_atomic(dir / "episode.json", dead.dump());
  make_directories(o.out / kRecordingDir / "headless");
  remove_dead_recordings(o.out);
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(fs::exists(o.out / kRecordingDir / "headless"));
  EXPECT_TRUE(fs::exists(live / "steps.jsonl"));  // ours: this process is alive
}

}  // namespace
}  // namespace unscene
