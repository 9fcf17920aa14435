// Issue 15, section 4: `unscene run --video` killed with SIGKILL at seeded random moments.
// Every finished episode survives a kill byte for byte, the video being encoded plays up to
// its last fragment, and --resume ends with the bytes of an uninterrupted run and no
// temporary of a dead process left behind.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "sim/io.h"
#include "viewer/video/video_writer.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(UNSCENE_TEST_TMP) / "kill" / name;
  fs::remove_all(dir);
  make_directories(dir);
  return dir;
}

// Starts `unscene` with `args`, its output discarded; returns the child's pid.
pid_t start(const std::vector<std::string>& args) {
  std::vector<std::string> argv_text = {UNSCENE_BINARY};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);  // or the child's freopen writes our buffered output again
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits for `pid`; its exit status, or -signal when a signal ended it.
int finish(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

int run_to_end(const std::vector<std::string>& args) { return finish(start(args)); }

// Every file of a run that a finished run and a resumed one must share, by relative path:
// the episodes' records, metrics and videos, metrics.jsonl and the summaries (run.json
// holds timings, so it differs).
std::map<std::string, std::string> result_files(const fs::path& run) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(run)) {
    if (!entry.is_regular_file()) continue;
    const std::string relative = fs::relative(entry.path(), run).string();
    if (relative != "run.json") files[relative] = read_file(entry.path());
  }
  return files;
}

// The files of the episodes finished so far (their metrics.json, the completion mark).
std::map<std::string, std::string> finished_episodes(const fs::path& run) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (const auto& episode : fs::directory_iterator(run / "episodes", ec)) {
    if (!fs::exists(episode.path() / "metrics.json")) continue;
    for (const auto& entry : fs::directory_iterator(episode.path()))
      if (entry.is_regular_file())
        files[fs::relative(entry.path(), run).string()] = read_file(entry.path());
  }
  return files;
}

std::vector<fs::path> temporaries(const fs::path& run) {
  std::vector<fs::path> found;
  for (const auto& entry : fs::recursive_directory_iterator(run))
    if (entry.path().filename().string().find(".tmp.") != std::string::npos)
      found.push_back(entry.path());
  return found;
}

// The whole fragments at the top level of an MP4's bytes: "moof" boxes followed by a "mdat"
// box that ends inside the file. A write that a kill cut short leaves a fragment whose mdat
// runs past the end (libav writes in 32 KB pieces), and that one is not counted.
int whole_fragments(const std::string& bytes) {
  const auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(bytes[at + i]);
    return uint64_t{v};
  };
  int fragments = 0;
  bool after_moof = false;
  for (size_t at = 0; at + 8 <= bytes.size();) {
    uint64_t size = u32(at);
    const std::string type = bytes.substr(at + 4, 4);
    if (size == 1) {  // a 64-bit size follows the type
      if (at + 16 > bytes.size()) break;
      size = u32(at + 8) << 32 | u32(at + 12);
    } else if (size == 0) {  // the box runs to the end of the file
      size = bytes.size() - at;
    }
    if (size < 8 || size > bytes.size() - at) break;  // cut short
    if (type == "mdat" && after_moof) ++fragments;
    after_moof = type == "moof";
    at += size;
  }
  return fragments;
}

// A video being encoded when the process died: a header at once (never the bare 28-byte
// ftyp), then fragments, the last of them perhaps cut short; once a whole fragment is
// there, a decoder reads frames from it. Returns the frames decoded.
int expect_plays_to_last_fragment(const fs::path& video) {
  const std::string bytes = read_file(video);
  if (bytes.empty()) return 0;  // killed between creating the file and writing the header
  EXPECT_NE(bytes.find("moov"), std::string::npos) << video << ": " << bytes.size() << " bytes";
  VideoInfo info;
  try {
    info = probe_video(video);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
    return 0;
  }
  EXPECT_EQ(info.codec, "h264");
  const int fragments = whole_fragments(bytes);
  if (fragments > 0) {
    EXPECT_GT(info.frames, 0) << video << ": a whole fragment but no frame";
  }
  std::printf("  in-progress %s: %zu bytes, %d whole fragments, %d frames decoded\n",
              fs::relative(video, video.parent_path().parent_path().parent_path()).c_str(),
              bytes.size(), fragments, info.frames);
  return info.frames;
}

// Waits until the run `pid` writes into `run` has a video temporary holding a whole
// fragment, or `timeout_s` passes; returns whether it saw one. A kill timed by this watch
// catches a video being encoded however loaded the machine is.
bool wait_for_a_fragment(const fs::path& run, pid_t pid, double timeout_s) {
  const std::string prefix = "video.mp4.tmp." + std::to_string(pid) + ".mp4";
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Clock::now() < deadline) {
    std::error_code ec;
    for (const auto& episode : fs::directory_iterator(run / "episodes", ec))
      for (const auto& entry : fs::directory_iterator(episode.path(), ec))
        if (entry.path().filename().string().rfind(prefix, 0) == 0) {
          try {
            if (whole_fragments(read_file(entry.path())) > 0) return true;
          } catch (const std::exception&) {
            // renamed into place between the listing and the read: the next look goes on
          }
        }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(KillTest, KilledVideoRunsKeepFinishedEpisodesAndResumeToIdenticalBytes) {
  constexpr int kEpisodes = 2;
  const fs::path dir = scratch("video");
  const std::string houses = (dir / "houses").string(), episodes = (dir / "val.json.gz").string();
  ASSERT_EQ(
      run_to_end({"houses", "--split", "val", "--count", "1", "--seed", "5", "--out", houses}), 0);
  ASSERT_EQ(run_to_end({"episodes", "--houses", houses, "--split", "val", "--count",
                        std::to_string(kEpisodes), "--seed", "2", "--out", episodes}),
            0);
  auto run_args = [&](const fs::path& out, bool resume) {
    std::vector<std::string> args = {"run",    "--houses",  houses,          "--episodes",
                                     episodes, "--agent",   "shortest-path", "--video",
                                     "--out",  out.string()};
    if (resume) args.push_back("--resume");
    return args;
  };

  const fs::path reference = dir / "reference";
  const auto started = Clock::now();
  ASSERT_EQ(run_to_end(run_args(reference, false)), 0);
  const double reference_s = std::chrono::duration<double>(Clock::now() - started).count();
  std::printf("uninterrupted run: %.2f s\n", reference_s);
  const auto expected = result_files(reference);
  ASSERT_TRUE(expected.count("episodes/0/video.mp4"));

  // One run directory, killed again and again: each start resumes the last one's work. The
  // first kill waits for a video fragment to be on disk; the others come at seeded random
  // moments, which on a loaded machine may fall anywhere, even after the run's end.
  const fs::path killed = dir / "killed";
  std::mt19937 random(15);
  std::uniform_real_distribution<double> moment(0.55, 0.95);
  int kills = 0, videos_in_progress = 0, frames_seen = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const auto before = finished_episodes(killed);
    const pid_t pid = start(run_args(killed, trial > 0));
    // A resume has only the unfinished episodes to do: a moment within its share.
    size_t finished = 0;
    for (const auto& [file, bytes] : before)
      finished += file.size() > 12 && file.rfind("/metrics.json") == file.size() - 13;
    const double share = (kEpisodes - static_cast<double>(finished)) / kEpisodes;
    double delay_s = moment(random) * reference_s * share;
    if (trial == 0) {
      const auto watch_started = Clock::now();
      ASSERT_TRUE(wait_for_a_fragment(killed, pid, 120.0))
          << "the run never wrote a video fragment";
      delay_s = std::chrono::duration<double>(Clock::now() - watch_started).count();
    } else {
      std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
    }
    ::kill(pid, SIGKILL);
    const int status = finish(pid);
    if (status == -SIGKILL) ++kills;
    // What was finished before stays as it was.
    const auto after = finished_episodes(killed);
    for (const auto& [file, bytes] : before) {
      ASSERT_TRUE(after.count(file)) << "trial " << trial << ": " << file << " lost";
      EXPECT_EQ(after.at(file), bytes) << "trial " << trial << ": " << file << " changed";
    }
    for (const fs::path& temporary : temporaries(killed)) {
      const std::string name = temporary.filename().string();
      if (name.find("video.mp4.tmp." + std::to_string(pid) + ".mp4") == 0) {
        ++videos_in_progress;
        frames_seen += expect_plays_to_last_fragment(temporary);
      }
    }
    std::printf("trial %d: killed after %.2f s (exit %d); %zu files of finished episodes\n", trial,
                delay_s, status, after.size());
  }
  EXPECT_GE(kills, 2);
  EXPECT_GE(videos_in_progress, 1) << "no kill caught a video being encoded";
  EXPECT_GT(frames_seen, 0) << "no killed video held a fragment";

  ASSERT_EQ(run_to_end(run_args(killed, true)), 0);
  EXPECT_TRUE(temporaries(killed).empty()) << temporaries(killed).front();
  const auto resumed = result_files(killed);
  for (const auto& [file, bytes] : expected) {
    ASSERT_TRUE(resumed.count(file)) << file;
    EXPECT_TRUE(resumed.at(file) == bytes) << file << " differs from the uninterrupted run's";
  }
  EXPECT_EQ(resumed.size(), expected.size());
}

// A temporary named by a live process (another run writing into the same directory) is
// never removed by a resume; one of a dead process is.
TEST(KillTest, ResumeRemovesOnlyTheTemporariesOfDeadProcesses) {
  const fs::path dir = scratch("temporaries");
  const std::string houses = (dir / "houses").string(), episodes = (dir / "val.json.gz").string();
  ASSERT_EQ(
      run_to_end({"houses", "--split", "val", "--count", "1", "--seed", "5", "--out", houses}), 0);
  ASSERT_EQ(run_to_end({"episodes", "--houses", houses, "--split", "val", "--count", "1", "--seed",
                        "2", "--out", episodes}),
            0);
  const fs::path out = dir / "run";
  const std::vector<std::string> args = {"run",           "--houses", houses,
                                         "--episodes",    episodes,   "--agent",
                                         "shortest-path", "--out",    out.string()};
  ASSERT_EQ(run_to_end(args), 0);

  // A dead pid: a child that has exited and been reaped.
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  finish(dead);
  const pid_t alive = ::getppid();  // the test's parent (ctest or a shell) outlives the resume
  const fs::path episode = out / "episodes" / "0";
  const fs::path dead_video = episode / ("video.mp4.tmp." + std::to_string(dead) + ".mp4");
  const fs::path dead_file = out / ("summary.json.tmp." + std::to_string(dead));
  const fs::path live_video = episode / ("video.mp4.tmp." + std::to_string(alive) + ".mp4");
  const fs::path other = episode / "notes.tmp.txt";  // not a temporary of ours
  for (const fs::path& p : {dead_video, dead_file, live_video, other}) write_file_atomic(p, "x");

  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  ASSERT_EQ(run_to_end(resume), 0);
  EXPECT_FALSE(fs::exists(dead_video));
  EXPECT_FALSE(fs::exists(dead_file));
  EXPECT_TRUE(fs::exists(live_video));
  EXPECT_TRUE(fs::exists(other));
}

// A replacing run (a rerun without --resume) writes its run beside the old one, in
// `.<run>.new-<pid>`, and moves it into place when complete. Killed while writing it, it
// leaves that directory; the next run into the same place removes it, as it removes one of
// any dead process, but never a live one's.
TEST(KillTest, ARunRemovesTheReplacementsThatKilledRunsLeft) {
  const fs::path dir = scratch("replacement");
  const std::string houses = (dir / "houses").string(), episodes = (dir / "val.json.gz").string();
  ASSERT_EQ(
      run_to_end({"houses", "--split", "val", "--count", "1", "--seed", "5", "--out", houses}), 0);
  ASSERT_EQ(run_to_end({"episodes", "--houses", houses, "--split", "val", "--count", "2", "--seed",
                        "2", "--out", episodes}),
            0);
  const fs::path out = dir / "run";
  const std::vector<std::string> args = {"run",    "--houses",  houses,          "--episodes",
                                         episodes, "--agent",   "shortest-path", "--video",
                                         "--out",  out.string()};
  ASSERT_EQ(run_to_end(args), 0);
  const auto expected = result_files(out);

  // Killed as soon as its replacement holds an episode's directory.
  const auto started = Clock::now();
  const pid_t pid = start(args);
  const fs::path replacement = dir / (".run.new-" + std::to_string(pid));
  while (!fs::exists(replacement / "episodes") && Clock::now() < started + std::chrono::minutes(1))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGKILL);
  ASSERT_EQ(finish(pid), -SIGKILL) << "the replacing run ended before it was killed";
  ASSERT_TRUE(fs::is_directory(replacement)) << replacement;
  std::printf("replacing run killed after %.2f s, leaving %s\n",
              std::chrono::duration<double>(Clock::now() - started).count(),
              replacement.filename().c_str());
  EXPECT_EQ(result_files(out), expected) << "the old run changed";

  // A live process's replacement beside it: the test's parent outlives the next run.
  const fs::path live = dir / (".run.new-" + std::to_string(::getppid()));
  make_directories(live / "episodes");
  const fs::path other = dir / ".run.new-backup";  // not a process's
  make_directories(other);

  ASSERT_EQ(run_to_end(args), 0);
  EXPECT_FALSE(fs::exists(replacement)) << replacement;
  EXPECT_TRUE(fs::is_directory(live / "episodes"));
  EXPECT_TRUE(fs::is_directory(other));
  EXPECT_EQ(result_files(out), expected) << "the rerun differs from the first run";
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind(".run.", 0) != 0 || entry.path() == live || entry.path() == other)
        << name << " left beside the run";
  }
}

}  // namespace
}  // namespace unscene
