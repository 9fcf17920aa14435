#include "viewer/cli/bench_command.h"

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include <unistd.h>

#include "agent/anticipation.h"
#include "agent/depth_planner.h"
#include "agent/learned.h"
#include "agent/policy.h"
#include "agent/presets.h"
#include "agent/training.h"
#include "render/embree_renderer.h"
#include "render/gl_renderer.h"
#include "sim/env.h"
#include "sim/episode_generator.h"
#include "sim/house_generator.h"
#include "sim/house_stats.h"
#include "sim/io.h"
#include "sim/navmesh.h"
#include "sim/random.h"
#include "sim/scene.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/composer.h"
#include "viewer/video/rasterizer.h"
#include "viewer/video/video_writer.h"

namespace unscene {
namespace {

constexpr int kBenchHouses = 50;

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

// One iteration of a benchmark that times a whole command (a process) by the wall clock, as its
// manual time: the seconds it took, or nullopt when it failed (the benchmark is then skipped
// with the command's line).
std::optional<double> time_command(benchmark::State& state, const std::string& command) {
  const auto start = std::chrono::steady_clock::now();
  if (std::system(command.c_str()) != 0) {
    state.SkipWithError(("failed: " + command).c_str());
    return std::nullopt;
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  state.SetIterationTime(elapsed);
  return elapsed;
}

// Generation, scene and navmesh build of each of 50 validation houses; the per-house
// medians are reported as counters (the time per iteration covers all 50).
void BM_HousePipeline(benchmark::State& state) {
  std::vector<double> generate, scene_ms, navmesh_ms, total;
  for (auto _ : state) {
    for (int i = 0; i < kBenchHouses; ++i) {
      auto t0 = std::chrono::steady_clock::now();
      const HousePlan plan = generate_house(Split::val, 7, i);
      generate.push_back(elapsed_ms(t0));
      auto t1 = std::chrono::steady_clock::now();
      const Scene scene = build_scene(plan);
      scene_ms.push_back(elapsed_ms(t1));
      auto t2 = std::chrono::steady_clock::now();
      const NavMesh navmesh = NavMesh::build(scene);
      benchmark::DoNotOptimize(navmesh.polygon_count());
      navmesh_ms.push_back(elapsed_ms(t2));
      total.push_back(elapsed_ms(t0));
    }
  }
  state.counters["generate_ms_median"] = median(generate);
  state.counters["scene_ms_median"] = median(scene_ms);
  state.counters["navmesh_ms_median"] = median(navmesh_ms);
  state.counters["total_ms_median"] = median(total);
  state.counters["total_ms_p90"] = percentile(total, 0.9);
}
BENCHMARK(BM_HousePipeline)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_GeodesicDistance(benchmark::State& state) {
  const Scene scene = build_scene(generate_house(Split::val, 7, 0));
  const NavMesh navmesh = NavMesh::build(scene);
  Rng rng(1);
  std::vector<std::pair<Vec3, Vec3>> pairs;
  for (int i = 0; i < 256; ++i)
    pairs.push_back({navmesh.random_point(rng), navmesh.random_point(rng)});
  size_t k = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[k++ % pairs.size()];
    benchmark::DoNotOptimize(navmesh.geodesic_distance(a, b));
  }
}
BENCHMARK(BM_GeodesicDistance)->Unit(benchmark::kMicrosecond);

void BM_TryStep(benchmark::State& state) {
  const Scene scene = build_scene(generate_house(Split::val, 7, 0));
  const NavMesh navmesh = NavMesh::build(scene);
  Rng rng(2);
  std::vector<Vec3> starts;
  for (int i = 0; i < 256; ++i) starts.push_back(navmesh.random_point(rng));
  size_t k = 0;
  for (auto _ : state) {
    const Vec3& a = starts[k++ % starts.size()];
    benchmark::DoNotOptimize(navmesh.try_step(a, a + Vec3(0, 0, -0.25)));
  }
}
BENCHMARK(BM_TryStep)->Unit(benchmark::kMicrosecond);

// The typical house the per-stage benchmarks share (validation seed 7, house 1), as a
// one-plan HouseSet in a scratch directory that goes away with it.
class BenchHouse {
 public:
  explicit BenchHouse(const std::string& name)
      : dir_(std::filesystem::temp_directory_path() / ("unscene-bench-" + name)) {
    make_directories(dir_);
    const HousePlan plan = generate_house(Split::val, 7, 1);
    id_ = plan.id;
    save_house_plan(plan, dir_ / (plan.id + ".house.json"));
    houses_ = std::make_unique<HouseSet>(dir_);
  }
  ~BenchHouse() {
    houses_.reset();
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  const HouseSet& houses() const { return *houses_; }
  const std::string& id() const { return id_; }
  const House& house() const { return houses_->get(id_); }

 private:
  std::filesystem::path dir_;
  std::string id_;
  std::unique_ptr<HouseSet> houses_;
};

// Episode generation on one typical house: items per second = episodes per second.
void BM_EpisodeGeneration(benchmark::State& state) {
  const BenchHouse bench("episodes");
  bench.house();  // build outside the timing
  uint64_t seed = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(generate_episodes(bench.houses(), {bench.id()}, 50, seed++).size());
  state.SetItemsProcessed(state.iterations() * 50);
}
BENCHMARK(BM_EpisodeGeneration)->Unit(benchmark::kMillisecond);

// One oracle episode (shortest-path agent), items per second = episodes per second.
void BM_OracleEpisode(benchmark::State& state) {
  const BenchHouse bench("oracle");
  const auto episodes = generate_episodes(bench.houses(), {bench.id()}, 20, 1);
  size_t k = 0;
  for (auto _ : state) {
    const Episode& e = episodes[k++ % episodes.size()];
    Env env(bench.house());
    Observation o = env.reset(e);
    auto agent = make_agent({"shortest-path", "oracle"}, env.ground_truth(), 0);
    agent->reset(o);
    while (!env.done()) o = env.step(agent->act(o));
    benchmark::DoNotOptimize(env.metrics().spl);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OracleEpisode)->Unit(benchmark::kMillisecond);

// The sensor benchmarks' scene: one typical house, a square camera, 32 seeded poses on the
// navmesh.
struct SensorScene {
  explicit SensorScene(int size) : house(House::build(generate_house(Split::val, 7, 1))) {
    camera.width = camera.height = size;
    Rng rng(9);
    for (int i = 0; i < 32; ++i)
      poses.push_back({house->navmesh.random_point(rng), rng.uniform(-M_PI, M_PI)});
  }
  std::unique_ptr<House> house;
  CameraSettings camera;
  std::vector<Pose> poses;
};

// RGB-D frames per second of one back-end on one core, with the raw ceiling measured in the
// same run (Embree: the bare intersection of the same rays; GL: a clear with no geometry
// and the same readback) and the ratio of the two. Arguments: back-end (0 gl, 1 embree),
// resolution.
void BM_RenderRGBD(benchmark::State& state) {
  const bool embree = state.range(0) == 1;
  const SensorScene scene(static_cast<int>(state.range(1)));
  const auto& [house, camera, poses] = scene;
  std::unique_ptr<GlRenderer> gl;
  std::unique_ptr<EmbreeRenderer> ray;
  if (embree) {
    ray = std::make_unique<EmbreeRenderer>(house->scene, camera);
  } else {
    gl = std::make_unique<GlRenderer>(house->scene, camera);
  }
  Frame frame;
  size_t k = 0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const Pose& pose = poses[k++ % poses.size()];
    if (embree) {
      ray->render(pose, frame);
    } else {
      gl->render(pose, frame);
    }
    benchmark::DoNotOptimize(frame.depth.data());
  }
  const double frame_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
      state.iterations();
  state.SetItemsProcessed(state.iterations());
  // The ceiling, timed over as many frames.
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t n = std::max<int64_t>(state.iterations(), 20);
  int hits = 0;
  for (int64_t i = 0; i < n; ++i) {
    if (embree) {
      hits += ray->intersect_only(poses[i % poses.size()]);
    } else {
      gl->empty_frame(frame);
    }
  }
  benchmark::DoNotOptimize(hits);
  const double ceiling_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n;
  state.counters["fps"] = 1.0 / frame_s;
  state.counters["ceiling_fps"] = 1.0 / ceiling_s;
  state.counters["ratio"] = ceiling_s / frame_s;
}
BENCHMARK(BM_RenderRGBD)
    ->ArgNames({"embree", "px"})
    ->Args({0, 128})
    ->Args({0, 256})
    ->Args({1, 128})
    ->Args({1, 256})
    ->Unit(benchmark::kMillisecond);

// RGB-D frames per second of one back-end over both cores, as `run --threads 2` renders:
// one renderer per thread, each on its own frames. Counters: frames per second with 1 and 2
// threads (measured in turn, in the same run) and their ratio, the scaling. Arguments:
// back-end (0 gl, 1 embree), resolution.
void BM_RenderRGBDTwoThreads(benchmark::State& state) {
  const bool embree = state.range(0) == 1;
  const SensorScene scene(static_cast<int>(state.range(1)));
  const auto& [house, camera, poses] = scene;
  constexpr int kFrames = 400;  // per thread
  auto frames_per_second = [&](int threads) {
    std::vector<std::unique_ptr<Renderer>> renderers;
    for (int t = 0; t < threads; ++t)
      renderers.push_back(make_renderer(embree ? "embree" : "gl", house->scene, camera));
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        Frame frame;
        for (int i = 0; i < kFrames; ++i)
          renderers[t]->render(poses[(i + t) % poses.size()], frame);
      });
    for (auto& thread : pool) thread.join();
    return threads * kFrames /
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  double one = 0, two = 0;
  for (auto _ : state) {
    one = frames_per_second(1);
    two = frames_per_second(2);
    state.SetIterationTime(2.0 * kFrames / two);
  }
  state.counters["fps_1_thread"] = one;
  state.counters["fps_2_threads"] = two;
  state.counters["scaling"] = two / one;
}
BENCHMARK(BM_RenderRGBDTwoThreads)
    ->ArgNames({"embree", "px"})
    ->Args({0, 128})
    ->Args({1, 128})
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);

// The whole loop behind `unscene run --video`, one oracle episode per iteration: sim and agent,
// then each frame composed (describe, re-render the RGB view, rasterise into a frame the
// encoder is done with) while libx264 encodes the previous ones on the second core, as
// render_episode does. Counters: wall-clock frames per second end to end; each stage's cost
// per frame and share of the work; and, in the same run, libx264 alone encoding the same
// frames (drawn again, untimed, and held in memory). Arguments: x264's preset (0: ours,
// superfast; 1: medium, what a Habitat user gets by default) and the canvas scale.
void BM_VideoLoop(benchmark::State& state) {
  VideoSettings settings;
  settings.preset = state.range(0) == 1 ? "medium" : "superfast";
  ComposerSettings composing;
  composing.scale = static_cast<int>(state.range(1));
  const BenchHouse bench("video");
  const House& house = bench.house();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "unscene-bench-video-out";
  make_directories(dir);
  const auto episodes = generate_episodes(bench.houses(), {bench.id()}, 8, 2);
  double sim = 0, compose = 0, wall = 0, x264 = 0;
  long frames = 0;
  size_t k = 0;
  Rasterizer rasterizer;
  auto seconds = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  for (auto _ : state) {
    const Episode& e = episodes[k++ % episodes.size()];
    const auto start = std::chrono::steady_clock::now();
    const EpisodeRecord record = run_episode(house, e, {"shortest-path", "oracle"}, 0);
    sim += seconds(start);
    int count = 0;
    {
      Composer composer(house, record, composing);
      VideoWriter video(dir / "loop.mp4", composer.width(), composer.height(), settings);
      for (int i = 0; i < composer.frame_count(); ++i) {
        const auto t = std::chrono::steady_clock::now();
        Image frame = video.spare();
        rasterizer.draw(composer.describe(i), frame);
        compose += seconds(t);
        video.write(std::move(frame));
      }
      video.close();
      count = composer.frame_count();
    }
    wall += seconds(start);
    frames += count;
    state.PauseTiming();
    std::vector<Image> images;
    {
      Composer composer(house, record, composing);
      for (int i = 0; i < composer.frame_count(); ++i)
        images.push_back(rasterizer.draw(composer.describe(i)));
    }
    const auto t = std::chrono::steady_clock::now();
    {
      VideoSettings alone = settings;
      alone.background = false;
      VideoWriter video(dir / "alone.mp4", images[0].width, images[0].height, alone);
      for (const Image& image : images) video.write(image);
      video.close();
    }
    x264 += seconds(t);
    state.ResumeTiming();
  }
  const double work = sim + compose + x264;
  state.counters["fps"] = frames / wall;
  state.counters["sim_ms"] = 1000 * sim / frames;
  state.counters["compose_ms"] = 1000 * compose / frames;
  state.counters["encode_ms"] = 1000 * x264 / frames;
  state.counters["sim_share"] = sim / work;
  state.counters["compose_share"] = compose / work;
  state.counters["encode_share"] = x264 / work;
  state.counters["x264_alone_fps"] = frames / x264;
  state.counters["ratio"] = (frames / wall) / (frames / x264);  // of the encoder's limit
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_VideoLoop)
    ->ArgNames({"medium", "scale"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(8);

// The whole `unscene render` command (a process: start-up, the record read, the house built,
// every frame composed and encoded) of a recorded episode of the paper's model, against
// libx264 alone on the same frames with the same settings (drawn beforehand, held in memory,
// encoded on this thread). Argument: x264's preset, 0 superfast (ours), 1 medium (Habitat's
// default); crf 23 both.
void BM_RenderCommand(benchmark::State& state) {
  VideoSettings settings;
  settings.preset = state.range(0) == 1 ? "medium" : "superfast";
  settings.background = false;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("unscene-bench-render-" + std::to_string(::getpid()));
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::filesystem::path run = dir / "run";
  if (!std::filesystem::exists(run / "summary.json")) {
    make_directories(dir / "houses");
    const HousePlan plan = generate_house(Split::val, 7, 0);
    save_house_plan(plan, dir / "houses" / (plan.id + ".house.json"));
    save_episodes(generate_episodes(HouseSet(dir / "houses"), {plan.id}, 6, 5),
                  dir / "episodes.json.gz");
    const std::string command = self + " run --houses " + (dir / "houses").string() +
                                " --episodes " + (dir / "episodes.json.gz").string() +
                                " --agent anticipation+pointpred+pointnav --out " + run.string() +
                                " > /dev/null 2>&1";
    if (std::system(command.c_str()) != 0) {
      state.SkipWithError(("failed: " + command).c_str());
      return;
    }
  }
  // The longest of the run's episodes.
  std::string id;
  size_t steps = 0;
  for (const auto& entry : std::filesystem::directory_iterator(run / "episodes")) {
    const EpisodeRecord r = load_record(entry.path());
    if (r.steps.size() > steps) steps = r.steps.size(), id = entry.path().filename().string();
  }
  const std::string command = self + " render " + run.string() + " --episode " + id + " --preset " +
                              settings.preset + " --crf 23 --out " + (dir / "out").string() +
                              " > /dev/null 2>&1";
  double seconds = 0;
  for (auto _ : state) {
    const std::optional<double> elapsed = time_command(state, command);
    if (!elapsed) return;
    seconds += *elapsed;
  }
  // The limit: the same frames, drawn first, then encoded alone.
  const HouseSet houses(dir / "houses");
  const EpisodeRecord record = load_record(run / "episodes" / id);
  Composer composer(houses.get(record.episode.scene_id), record);
  Rasterizer rasterizer;
  std::vector<Image> images;
  for (int i = 0; i < composer.frame_count(); ++i)
    images.push_back(rasterizer.draw(composer.describe(i)));
  const auto start = std::chrono::steady_clock::now();
  {
    VideoWriter video(dir / "alone.mp4", images[0].width, images[0].height, settings);
    for (const Image& image : images) video.write(image);
    video.close();
  }
  const double alone =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double frames = static_cast<double>(images.size());
  state.counters["frames"] = frames;
  state.counters["fps"] = frames * static_cast<double>(state.iterations()) / seconds;
  state.counters["x264_alone_fps"] = frames / alone;
  state.counters["ratio"] = state.counters["fps"] / state.counters["x264_alone_fps"];
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_RenderCommand)
    ->ArgNames({"medium"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(3);

// The web viewer's on-demand frame at the default scale: describe, rasterise and PNG-encode
// one frame of a recorded episode, jumping around its steps as a user scrubbing would.
void BM_ViewerFrame(benchmark::State& state) {
  const BenchHouse bench("viewer");
  const auto episodes = generate_episodes(bench.houses(), {bench.id()}, 1, 4);
  const EpisodeRecord record =
      run_episode(bench.house(), episodes[0], {"shortest-path", "oracle"}, 0);
  Composer composer(bench.house(), record);
  Rasterizer rasterizer;
  Rng rng(3);
  double png_bytes = 0;
  for (auto _ : state) {
    const int frame = rng.uniform_int(0, composer.frame_count() - 1);
    png_bytes += static_cast<double>(encode_png(rasterizer.draw(composer.describe(frame))).size());
  }
  state.counters["png_KiB"] = png_bytes / 1024 / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ViewerFrame)->Unit(benchmark::kMillisecond);

// Synthetic trajectories for the training benchmarks: the cost of a step does not depend on
// what the images and crops show.
TrainingData synthetic_trajectories(int episodes, int steps) {
  Rng rng(5);
  TrainingData data;
  data.has_geometry = true;
  for (int e = 0; e < episodes; ++e) {
    Trajectory t;
    t.house_id = "bench";
    t.episode_id = std::to_string(e);
    t.target = static_cast<RoomType>(e % kNumTargetTypes);
    t.goal = {rng.uniform(-8, 8), rng.uniform(-8, 8)};
    for (int k = 0; k < steps; ++k) {
      TrainingStep s;
      s.rgb.resize(kModelImageSize * kModelImageSize * 3);
      for (uint8_t& v : s.rgb) v = static_cast<uint8_t>(rng.next() & 255);
      s.previous_action = k == 0 ? -1 : rng.uniform_int(1, 3);
      s.gps = {0.25 * k, 0};
      for (auto& crop : s.crops) {
        crop.resize(kCropCells * kCropCells);
        for (uint8_t& v : crop) v = static_cast<uint8_t>(rng.uniform_int(0, 2));
      }
      s.geometry.resize(kCropCells * kCropCells);
      for (uint8_t& v : s.geometry) v = static_cast<uint8_t>(rng.uniform_int(0, 2));
      s.colour.resize(kViewColourChannels * kCropCells * kCropCells);
      for (uint8_t& v : s.colour) v = static_cast<uint8_t>(rng.next() & 255);
      t.steps.push_back(std::move(s));
    }
    data.trajectories.push_back(std::move(t));
  }
  return data;
}

std::string bench_model(const std::string& name) {
  static const std::string dir = [] {
    const std::string d =
        (std::filesystem::temp_directory_path() / ("unscene-bench-" + std::to_string(::getpid())))
            .string();
    make_directories(d);
    return d;
  }();
  return dir + "/" + name;
}

// One epoch of mapper training at the default sizes on one core, in the shipped recipe (the
// paper's LSTM with map input and the aligned path, 8-step windows, batches of 8 episodes;
// 8 episodes of 40 steps); items per second = training samples per second.
void BM_TrainMapper(benchmark::State& state) {
  const TrainingData data = synthetic_trajectories(8, 40);
  MapperTrainSettings s;
  s.out = bench_model("mapper.pt");
  s.epochs = 1;
  s.batch = 8;
  s.aligned = true;
  s.window = 8;
  s.teacher_forcing = 0;
  s.threads = 1;
  for (auto _ : state) benchmark::DoNotOptimize(train_mapper(data, data, s).train_loss);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(data.step_count()));
}
BENCHMARK(BM_TrainMapper)->Unit(benchmark::kMillisecond)->Iterations(1);

// One epoch of point-predictor training (ground-truth maps) on one core.
void BM_TrainPoint(benchmark::State& state) {
  const TrainingData data = synthetic_trajectories(8, 40);
  PointTrainSettings s;
  s.out = bench_model("point.pt");
  s.maps = "gt";
  s.epochs = 1;
  s.batch = 64;
  s.threads = 1;
  for (auto _ : state) benchmark::DoNotOptimize(train_point(data, data, s).train_loss);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(data.step_count()));
}
BENCHMARK(BM_TrainPoint)->Unit(benchmark::kMillisecond)->Iterations(1);

// A random 256 x 256 view (depth 0.5-6 m), as the per-step benchmarks feed their agents.
Observation random_view() {
  Observation o;
  o.width = o.height = 256;
  o.rgb.resize(256 * 256 * 3);
  o.depth.resize(256 * 256);
  Rng rng(2);
  for (uint8_t& v : o.rgb) v = static_cast<uint8_t>(rng.next() & 255);
  for (float& d : o.depth) d = static_cast<float>(rng.uniform(0.05, 0.6));
  o.previous_action = Action::move_forward;
  return o;
}

// Times a mapper's update and the point predictor on its maps per step; counters split
// the two. The agent walks on 0.25 m a step, so a map that accumulates keeps growing.
void time_mapper_and_point(benchmark::State& state, Mapper& mapper, PointPredictor& point) {
  mapper.reset();
  Observation o = random_view();
  double map_ms = 0, point_ms = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    const BeliefMaps maps = mapper.update(o);
    map_ms += elapsed_ms(t0);
    t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(point.predict(o, &maps));
    point_ms += elapsed_ms(t0);
    o.gps.x() += 0.25;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["mapper_ms"] = map_ms / n;
  state.counters["point_ms"] = point_ms / n;
}

// Per-step inference of the paper's agent at the default sizes on one core (run after the
// training benchmarks, whose models it loads).
void BM_LearnedStep(benchmark::State& state) {
  if (!std::filesystem::exists(bench_model("mapper.pt")) ||
      !std::filesystem::exists(bench_model("point.pt"))) {
    state.SkipWithError("run with BM_TrainMapper and BM_TrainPoint, which write the models");
    return;
  }
  LearnedMapper mapper(bench_model("mapper.pt"), 1);
  LearnedPointPredictor point(bench_model("point.pt"));
  time_mapper_and_point(state, mapper, point);
}
BENCHMARK(BM_LearnedStep)->Unit(benchmark::kMillisecond);

// Per-step inference of the anticipation preset on one core, with the shipped models: the
// mapper's update (segmentation, projection into the evidence map, the egocentric crop and
// the completion U-Net) and the point predictor on its maps.
void BM_AnticipationStep(benchmark::State& state) {
  AgentOptions options("anticipation+pointpred+pointnav", "planner");
  const PresetModels models = preset_models(options);
  if (!std::filesystem::exists(models.mapper) || !std::filesystem::exists(models.point)) {
    state.SkipWithError("the shipped anticipation models are missing (unscene train all)");
    return;
  }
  AnticipationMapper mapper(models.mapper);
  LearnedPointPredictor point(models.point);
  time_mapper_and_point(state, mapper, point);
}
BENCHMARK(BM_AnticipationStep)->Unit(benchmark::kMillisecond);

// One step of the classical depth planner (projection, mapping, A*) on a 256 x 256 depth
// image of a wall 3 m ahead, with the goal 8 m beyond it.
void BM_DepthPlannerStep(benchmark::State& state) {
  Observation o;
  o.width = o.height = 256;
  o.depth.assign(256 * 256, 0.3f);
  DepthPlanner planner;
  for (auto _ : state) benchmark::DoNotOptimize(planner.act(o, {8, 0.5}));
}
BENCHMARK(BM_DepthPlannerStep)->Unit(benchmark::kMillisecond);

// One step of the shipped point-goal policy (`--nav policy`): the depth of a 256 x 256
// observation averaged to 64 x 64, the encoder, the 2-layer LSTM and the greedy action, on one
// LibTorch thread.
void BM_PolicyStep(benchmark::State& state) {
  AgentOptions options("gtpoint+pointnav", "policy");
  const std::string model = preset_models(options).policy;
  if (!std::filesystem::exists(model)) {
    state.SkipWithError("the shipped point-goal policy is missing (unscene train policy)");
    return;
  }
  PolicyNavigator navigator(model);
  Observation o;
  o.width = o.height = 256;
  o.depth.assign(256 * 256, 0.3f);
  o.previous_action = Action::move_forward;
  navigator.reset();
  for (auto _ : state) benchmark::DoNotOptimize(navigator.act(o, {8, 0.5}));
}
BENCHMARK(BM_PolicyStep)->Unit(benchmark::kMillisecond);

// `unscene train policy` as a user starts it, with 1 and 2 DD-PPO workers on 4 generated
// houses: frames per second over the updates after the first (the log's own clock, so that
// starting LibTorch and generating episodes do not count), and the scaling against one worker.
void BM_TrainPolicy(benchmark::State& state) {
  const int workers = static_cast<int>(state.range(0));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("unscene-bench-policy-" + std::to_string(::getpid()));
  if (!std::filesystem::exists(dir / "houses")) {
    make_directories(dir / "houses");
    for (int i = 0; i < 4; ++i) {
      const HousePlan plan = generate_house(Split::train, 3, i);
      save_house_plan(plan, dir / "houses" / (plan.id + ".house.json"));
    }
  }
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string out = (dir / ("policy-" + std::to_string(workers) + ".pt")).string();
  const int frames = 8 * 128 * 8 * workers;  // 8 updates of 8 environments a worker
  const std::string command = self + " train policy --houses " + (dir / "houses").string() +
                              " --episodes 40 --frames " + std::to_string(frames) +
                              " --imitation-frames " + std::to_string(frames / 2) +
                              " --workers " + std::to_string(workers) + " --out " + out +
                              " > /dev/null 2>&1";
  double rate = 0;
  for (auto _ : state) {
    std::filesystem::remove(out + ".ckpt");
    std::filesystem::remove(out + ".log.jsonl");
    const std::optional<double> elapsed = time_command(state, command);
    if (!elapsed) return;
    std::istringstream log(read_file(out + ".log.jsonl"));
    std::vector<std::pair<double, double>> updates;  // seconds and frames so far
    for (std::string line; std::getline(log, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);
      updates.emplace_back(j["seconds"].get<double>(), j["frames"].get<double>());
    }
    if (updates.size() < 2) {
      state.SkipWithError(("too few updates in " + out + ".log.jsonl").c_str());
      return;
    }
    rate = (updates.back().second - updates.front().second) /
           std::max(1e-9, updates.back().first - updates.front().first);
  }
  static double single = 0;
  if (workers == 1) single = rate;
  state.counters["frames_per_s"] = rate;
  if (single > 0) state.counters["scaling"] = rate / single;
}
BENCHMARK(BM_TrainPolicy)
    ->ArgNames({"workers"})
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);

// Whole runs of `unscene run` as a user starts them, over ranks (mpirun) and threads: items per
// second are episodes per second, and "efficiency" is that over ranks x threads times the one
// process, one thread rate of the same preset in this session (registered first).
void BM_RunScaling(benchmark::State& state) {
  const int ranks = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  const bool paper_model = state.range(2) == 1;
  const std::string preset = paper_model ? "mapgen+pointpred+pointnav" : "shortest-path";
  const int episodes = paper_model ? 16 : 64;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("unscene-bench-scaling-" + std::to_string(::getpid()));
  if (!std::filesystem::exists(dir / "episodes.json.gz")) {
    make_directories(dir / "houses");
    std::vector<std::string> ids;
    for (int i = 0; i < 4; ++i) {
      const HousePlan plan = generate_house(Split::val, 7, i);
      save_house_plan(plan, dir / "houses" / (plan.id + ".house.json"));
      ids.push_back(plan.id);
    }
    save_episodes(generate_episodes(HouseSet(dir / "houses"), ids, 64, 5),
                  dir / "episodes.json.gz");
  }
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::string launcher;
  if (ranks > 1) {
    if (std::system("command -v mpirun > /dev/null 2>&1") != 0) {
      state.SkipWithError("no mpirun on PATH (install openmpi-bin)");
      return;
    }
    launcher = "mpirun -np " + std::to_string(ranks) + " --oversubscribe " +
               (::geteuid() == 0 ? "--allow-run-as-root " : "");
  }
  const std::string out = (dir / ("run-" + std::to_string(ranks) + "x" + std::to_string(threads) +
                                  (paper_model ? "-paper" : "-oracle")))
                              .string();
  const std::string command = launcher + self + " run --houses " + (dir / "houses").string() +
                              " --episodes " + (dir / "episodes.json.gz").string() + " --agent " +
                              preset + " --max-episodes " + std::to_string(episodes) +
                              " --threads " + std::to_string(threads) + " --force --out " + out +
                              " > /dev/null 2>&1";
  double seconds = 0, inside = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    const std::optional<double> elapsed = time_command(state, command);
    if (!elapsed) return;
    seconds += *elapsed;
    // The run's own clock: from its start (houses loaded, models read) to its last file.
    inside +=
        nlohmann::json::parse(read_file(out + "/run.json"))["timing"]["wall_seconds"].get<double>();
  }
  const double n = episodes * static_cast<double>(state.iterations());
  const double rate = n / seconds, run_rate = n / inside;
  // Episodes/s of one process and one thread, per preset and clock.
  static std::map<bool, std::pair<double, double>> single;
  if (ranks == 1 && threads == 1) single[paper_model] = {rate, run_rate};
  state.counters["episodes_per_s"] = rate;
  state.counters["in_run_per_s"] = run_rate;
  if (single.count(paper_model)) {
    state.counters["efficiency"] = rate / (single[paper_model].first * ranks * threads);
    state.counters["in_run_efficiency"] = run_rate / (single[paper_model].second * ranks * threads);
  }
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_RunScaling)
    ->ArgNames({"ranks", "threads", "paper"})
    ->ArgsProduct({{1, 2}, {1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand("bench", "Timed benchmarks of each stage (Google Benchmark)");
  cmd->add_option("benchmark_args", *args,
                  "arguments passed to Google Benchmark, e.g. --benchmark_filter=HousePipeline");
  cmd->allow_extras();
  cmd->callback([args, cmd] {
    std::vector<std::string> all = {"unscene bench"};
    all.insert(all.end(), args->begin(), args->end());
    for (const std::string& extra : cmd->remaining()) all.push_back(extra);
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    int argc = static_cast<int>(argv.size());
    benchmark::Initialize(&argc, argv.data());
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  });
}

}  // namespace unscene
