// `unscene bench`'s live-viewer benchmark (issue 16): one step of a live session as the page
// asks for it, the agent's decision, the simulator's step (its sensors' render), the record's
// new step and the frame composed and PNG-encoded at the default scale. Linked into the
// `unscene` executable itself, beside viewer/cli/bench_command.cpp's benchmarks: the viewer
// library is static, and nothing else would pull a file of registrations out of it.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>

#include "sim/episode_generator.h"
#include "sim/house_generator.h"
#include "sim/house_plan.h"
#include "sim/io.h"
#include "viewer/web/live_session.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// The field of a session's state; the answers are one-line JSON objects of known shape.
std::string field(const std::string& state, const std::string& name) {
  const std::string key = "\"" + name + "\":";
  const size_t at = state.find(key);
  if (at == std::string::npos) return {};
  size_t begin = at + key.size(), end = begin;
  if (state[begin] == '"') {
    end = state.find('"', ++begin);
  } else {
    while (end < state.size() && state[end] != ',' && state[end] != '}') ++end;
  }
  return state.substr(begin, end - begin);
}

// The typical house of the other benchmarks (validation seed 7, house 1) and eight of its
// episodes; a live session on one, the next episode's session when it ends. Counters: the
// step request and the frame request apart, in milliseconds.
void BM_LiveStep(benchmark::State& state, const char* preset) {
  const fs::path dir = fs::temp_directory_path() /
                       ("unscene-bench-live-" + std::to_string(::getpid()) + "-" + preset);
  std::error_code ec;
  fs::remove_all(dir, ec);
  make_directories(dir / "houses");
  const HousePlan plan = generate_house(Split::val, 7, 1);
  save_house_plan(plan, dir / "houses" / (plan.id + ".house.json"));
  {
    const HouseSet houses(dir / "houses");
    save_episodes(generate_episodes(houses, {plan.id}, 8, 4), dir / "episodes.json.gz");
  }
  const std::vector<Episode> episodes = load_episodes(dir / "episodes.json.gz");
  LiveOptions options;
  options.houses = dir / "houses";
  options.episodes = dir / "episodes.json.gz";
  options.out = dir / "live";
  options.agents = {preset};
  options.max_sessions = 1;
  options.reaper = false;
  {
    LiveSessions live(options);
    size_t next = 0;
    // A session's first step makes its composers (the start's, the record's); untimed.
    auto start = [&] {
      const std::string s =
          field(live.create(episodes[next++ % episodes.size()].episode_id), "session");
      live.frame_png(s);
      live.step(s, "agent");
      live.frame_png(s);
      return s;
    };
    std::string session = start();
    double step_ms = 0, frame_ms = 0;
    using Clock = std::chrono::steady_clock;
    for (auto _ : state) {
      const auto t0 = Clock::now();
      const std::string answer = live.step(session, "agent");
      const auto t1 = Clock::now();
      benchmark::DoNotOptimize(live.frame_png(session).size());
      step_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
      frame_ms += std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
      if (field(answer, "done") == "true") {
        state.PauseTiming();
        live.close(session);
        session = start();
        state.ResumeTiming();
      }
    }
    const double n = static_cast<double>(std::max<int64_t>(1, state.iterations()));
    state.counters["step_ms"] = step_ms / n;
    state.counters["frame_ms"] = frame_ms / n;
  }
  fs::remove_all(dir, ec);
}
BENCHMARK_CAPTURE(BM_LiveStep, paper_model, "mapgen+pointpred+pointnav")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(60);
BENCHMARK_CAPTURE(BM_LiveStep, gtpoint_planner, "gtpoint+pointnav")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(60);

}  // namespace
}  // namespace unscene
