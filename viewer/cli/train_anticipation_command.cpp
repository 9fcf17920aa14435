#include "viewer/cli/train_anticipation_command.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <sstream>
#include <thread>

#include "agent/anticipation.h"
#include "render/renderer.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house_generator.h"
#include "sim/house_plan.h"
#include "viewer/cli/train_support.h"

namespace unscene {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Runs `work(i)` for i in [0, count) on `threads` workers; the first failure is rethrown.
template <typename Work>
void parallel_for(size_t count, int threads, Progress& progress, Work work) {
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    try {
      for (size_t i = next++; i < count; i = next++) {
        work(i);
        progress.advance();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = count;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  progress.finish();
}

void write_card(const std::string& model, const std::string& title, const std::string& command,
                const json& settings, const std::string& data_md, double seconds,
                double epoch_seconds, const std::string& metrics_md) {
  std::ostringstream md;
  md << "# " << title << "\n\n"
     << "Written by `unscene train` when it finished; do not edit by hand.\n\n"
     << "- Command: `" << command << "`\n"
     << "- Settings: `" << settings.dump() << "`\n"
     << data_md << "- Training time: " << percent(epoch_seconds / 60)
     << " minutes of epochs (every run in the log); this run, data included: "
     << percent(seconds / 60) << " minutes; " << std::thread::hardware_concurrency()
     << " hardware threads\n\n"
     << "## Validation metrics\n\n"
     << metrics_md;
  write_file_atomic(
      model.substr(0, model.size() - (fs::path(model).extension() == ".pt" ? 3 : 0)) + ".md",
      md.str());
}

// --- train segmentation ---------------------------------------------------------------

struct SegmentationOptions {
  std::string houses, val_houses;
  int episodes = 60, val_episodes = 20;
  int every = 2;
  std::string renderer = "gl";
  int collect_threads = 2;
};

// Renders `count` shortest-path episodes in the `split` houses of `dir` and keeps what
// `record(house, episode, sensors)` makes of each.
template <typename Record>
auto render_episodes(const std::string& dir, Split split, int count, uint64_t seed,
                     const std::string& renderer, int threads, const std::string& label,
                     Record record) {
  using Samples = decltype(record(std::declval<const House&>(), std::declval<const Episode&>(),
                                  std::declval<Sensors&>()));
  const HouseSet houses(dir);
  std::vector<std::string> ids;
  for (const std::string& id : houses.ids())
    if (load_house_plan(houses.dir() / (id + ".house.json")).split == split) ids.push_back(id);
  if (ids.empty()) throw Error(dir + ": no " + label + " houses");
  const std::vector<Episode> episodes = generate_episodes(houses, ids, count, seed);
  std::vector<Samples> per_episode(episodes.size());
  Progress progress("render " + label, static_cast<long>(episodes.size()));
  const CameraSettings camera;
  parallel_for(episodes.size(), threads, progress, [&](size_t i) {
    const House& house = houses.get(episodes[i].scene_id);
    RendererSensors sensors(make_renderer(renderer, house.scene, camera));
    per_episode[i] = record(house, episodes[i], sensors);
  });
  Samples out;
  for (auto& samples : per_episode)
    for (auto& s : samples) out.push_back(std::move(s));
  return out;
}

std::vector<SegmentationSample> render_samples(const std::string& dir, Split split, int count,
                                               uint64_t seed, const SegmentationOptions& o,
                                               const std::string& label) {
  return render_episodes(dir, split, count, seed, o.renderer, o.collect_threads, label,
                         [&](const House& h, const Episode& e, Sensors& sensors) {
                           return record_segmentation(h, e, sensors, o.every);
                         });
}

void train_segmentation_command(const SegmentationOptions& o, SegmentationTrainSettings s,
                                const std::string& out, const std::string& command) {
  s.out = out;
  require(o.episodes >= 1 && o.val_episodes >= 1,
          "--episodes and --val-episodes must be at least 1");
  require(o.every >= 1, "--every must be at least 1");
  require(o.collect_threads >= 1 && o.collect_threads <= 64,
          "--collect-threads must be in [1, 64]");
  const auto start = std::chrono::steady_clock::now();
  const auto train = render_samples(o.houses, Split::train, o.episodes, s.seed, o, "train");
  const auto val = render_samples(o.val_houses, Split::val, o.val_episodes, s.seed + 1, o, "val");
  const SegmentationMetrics prior = evaluate_segmentation_prior(train, val);
  std::printf(
      "%zu training views, %zu validation views; majority class: pixel accuracy %.2f%%, mIoU "
      "%.2f%%\n",
      train.size(), val.size(), prior.pixel_accuracy, prior.mean_iou);
  EpochLog log(out, s.resume);
  EpochBar bar;
  TrainHooks hooks;
  hooks.progress = bar.hook();
  hooks.epoch_done = [&](const EpochReport& r) {
    bar.finish();
    std::printf(
        "epoch %d/%d  loss %.4f  val loss %.4f  val pixel accuracy %.2f%%  mIoU %.2f%%  %.0f "
        "samples/s\n",
        r.epoch, r.epochs, r.train_loss, r.val_loss, r.map.mean_accuracy, r.map.miou,
        r.samples_per_second);
    std::fflush(stdout);
    log.add({{"epoch", r.epoch},
             {"train_loss", r.train_loss},
             {"val_loss", r.val_loss},
             {"val_pixel_accuracy", r.map.mean_accuracy},
             {"val_miou", r.map.miou},
             {"samples_per_second", r.samples_per_second},
             {"seconds", r.seconds}});
  };
  const SegmentationMetrics m = train_segmentation(train, val, s, hooks);
  std::ostringstream md;
  md << "| | pixel accuracy (%) | mean IoU over the 7 evidence classes (%) |\n|---|---:|---:|\n"
     << "| this model | " << percent(m.pixel_accuracy) << " | " << percent(m.mean_iou) << " |\n"
     << "| no learning: the majority-class prior (every pixel the class most frequent in the "
        "training views) | "
     << percent(prior.pixel_accuracy) << " | " << percent(prior.mean_iou) << " |\n\n"
     << "Classes: bathroom, bedroom, dining room, kitchen, living room, any other room, no room. "
        "Labels: the room under each pixel's depth point (agent/anticipation.h).\n";
  std::ostringstream data;
  data << "- Training data: " << train.size() << " views (every " << o.every << " steps of "
       << o.episodes << " shortest-path episodes in the train houses of `" << o.houses << "`, "
       << o.renderer << " renderer)\n"
       << "- Validation data: " << val.size() << " views of " << o.val_episodes
       << " episodes in the val houses of `" << o.val_houses << "`\n";
  write_card(out,
             "Room-type segmentation (perception of the anticipation mapper): " +
                 fs::path(out).filename().string(),
             command,
             {{"width", s.width},
              {"context", s.context},
              {"mirror", s.mirror},
              {"depth", s.depth},
              {"epochs", s.epochs},
              {"seed", s.seed},
              {"lr", s.learning_rate},
              {"batch", s.batch},
              {"threads", s.threads}},
             data.str(), seconds_since(start), log.epoch_seconds(), md.str());
}

// --- train completion -----------------------------------------------------------------

struct CompletionOptions {
  int train_houses = 600, val_houses = 40;
  uint64_t house_seed = 11;
  int collect_threads = 2;
  bool measured_noise = true;  // draw evidence noise from the segmenter's val confusion
  SyntheticViewSettings view;
};

std::vector<CompletionSample> synthesize(Split split, int count, uint64_t seed,
                                         const CompletionOptions& o, const std::string& label) {
  std::vector<std::vector<CompletionSample>> per_house(static_cast<size_t>(count));
  Progress progress("houses " + label, count);
  parallel_for(per_house.size(), o.collect_threads, progress, [&](size_t i) {
    const auto house = House::build(generate_house(split, seed, static_cast<int>(i)));
    Rng rng(mix64(house_seed(split, seed, static_cast<int>(i)) ^ 0xC0FFEEull));
    synthesize_completion_samples(*house, o.view, rng, per_house[i]);
  });
  std::vector<CompletionSample> out;
  for (auto& samples : per_house)
    for (auto& s : samples) out.push_back(std::move(s));
  return out;
}

std::string table2_row(const std::string& name, const MapMetrics& m) {
  return "| " + name + " | " + percent(m.miou) + " | " + percent(m.class_iou[0]) + " | " +
         percent(m.class_iou[1]) + " | " + percent(m.class_iou[2]) + " | " +
         percent(m.class_accuracy[0]) + " / " + percent(m.class_accuracy[1]) + " / " +
         percent(m.class_accuracy[2]) + " | " + percent(m.here_precision) + " / " +
         percent(m.here_recall) + " |\n";
}

// A row the completion net is compared with on the same validation samples.
struct Reference {
  std::string key;    // in the log
  std::string label;  // on the card
  MapMetrics metrics;
};

struct CompletionResult {
  EpochReport last;
  std::string table_md;  // this model and the references, one row each
  double epoch_seconds = 0;
};

// Trains the completion net with a line and a log entry per epoch (the references in each)
// and returns the card's metrics table.
CompletionResult train_completion_reported(const std::vector<CompletionSample>& train,
                                           const std::vector<CompletionSample>& val,
                                           const CompletionTrainSettings& s,
                                           const std::vector<Reference>& references) {
  for (const Reference& r : references)
    std::printf("%-18s %s\n", (r.key + ":").c_str(), map_line(r.metrics).c_str());
  std::fflush(stdout);
  EpochLog log(s.out, s.resume);
  EpochBar bar;
  TrainHooks hooks;
  hooks.progress = bar.hook();
  hooks.epoch_done = [&](const EpochReport& r) {
    bar.finish();
    std::printf("epoch %d/%d  loss %.4f  val loss %.4f  val %s  %.0f samples/s  %.0f s\n", r.epoch,
                r.epochs, r.train_loss, r.val_loss, map_line(r.map).c_str(), r.samples_per_second,
                r.seconds);
    std::fflush(stdout);
    json line = {{"epoch", r.epoch},
                 {"train_loss", r.train_loss},
                 {"val_loss", r.val_loss},
                 {"val", map_json(r.map)},
                 {"samples_per_second", r.samples_per_second},
                 {"seconds", r.seconds}};
    for (const Reference& ref : references) line[ref.key] = map_json(ref.metrics);
    log.add(line);
  };
  CompletionResult result;
  result.last = train_completion(train, val, s, hooks);
  if (result.last.train_loss == 0) {
    // Nothing was left to train: the losses are the last logged epoch's.
    const json last = log.last();
    result.last.train_loss = last.value("train_loss", 0.0);
    result.last.val_loss = last.value("val_loss", 0.0);
  }
  std::ostringstream md;
  md << "| | mIoU | IoU 1 | IoU 2 | IoU 3 (room) | pixel accuracy | room here (precision / "
        "recall) |\n|---|---:|---:|---:|---:|---|---|\n"
     << table2_row("this model", result.last.map);
  for (const Reference& r : references) md << table2_row(r.label, r.metrics);
  md << "\nFinal training loss " << result.last.train_loss << ", validation loss "
     << result.last.val_loss << " (class-weighted cross-entropy per cell).";
  result.table_md = md.str();
  result.epoch_seconds = log.epoch_seconds();
  return result;
}

// What the columns of the completion cards' table say.
const char kCardColumns[] =
    "percent; IoU per class: outside, house but not type r, type r; room here: whether the maps "
    "give the target type 0.5 under the agent, as the stop check asks, docs/cli.md";
const char kPriorLabel[] = "no learning: per-cell frequency prior";
const char kObservedLabel[] = "no learning: the truth where observed, the prior elsewhere";

void train_completion_command(const CompletionOptions& o, CompletionTrainSettings s,
                              const std::string& out, const std::string& command) {
  s.out = out;
  require(o.train_houses >= 1 && o.train_houses <= 100000, "--train-houses must be in [1, 100000]");
  require(o.val_houses >= 1 && o.val_houses <= 100000, "--val-houses must be in [1, 100000]");
  require(o.collect_threads >= 1 && o.collect_threads <= 64,
          "--collect-threads must be in [1, 64]");
  require(o.view.trajectories_per_house >= 1 && o.view.samples_per_trajectory >= 1,
          "--trajectories and --samples must be at least 1");
  const auto start = std::chrono::steady_clock::now();
  CompletionOptions options = o;
  if (o.measured_noise) options.view.confusion = segmentation_confusion(s.segmenter);
  const auto train = synthesize(Split::train, o.train_houses, o.house_seed, options, "train");
  const auto val = synthesize(Split::val, o.val_houses, o.house_seed, options, "val");
  std::printf("%zu training samples from %d houses, %zu validation samples from %d houses\n",
              train.size(), o.train_houses, val.size(), o.val_houses);
  const CompletionResult r = train_completion_reported(
      train, val, s,
      {{"prior", kPriorLabel, evaluate_completion_prior(train, val)},
       {"observed_region", kObservedLabel, evaluate_observed_ceiling(train, val)}});
  std::ostringstream md;
  md << "On synthetic partial maps of the held-out val houses (" << kCardColumns << "):\n\n"
     << r.table_md << " The perception net bundled with it: `" << s.segmenter
     << "`. Its metrics in rendered episodes are in docs/results.md (Table 2).\n";
  std::ostringstream data;
  data << "- Training data: " << train.size() << " synthetic samples ("
       << o.view.trajectories_per_house << " trajectories x " << o.view.samples_per_trajectory
       << " steps) in " << o.train_houses << " generated train houses (house seed " << o.house_seed
       << "), no rendering\n"
       << "- Validation data: " << val.size() << " samples in " << o.val_houses
       << " generated val houses\n";
  write_card(
      out,
      "Anticipation mapper (perception + completion U-Net): " + fs::path(out).filename().string(),
      command,
      {{"width", s.width},
       {"room_weight", s.room_weight},
       {"segmenter", s.segmenter},
       {"train_houses", o.train_houses},
       {"val_houses", o.val_houses},
       {"house_seed", o.house_seed},
       {"trajectories", o.view.trajectories_per_house},
       {"samples", o.view.samples_per_trajectory},
       {"measured_noise", o.measured_noise},
       {"room_mislabel", o.view.room_mislabel},
       {"point_noise", o.view.point_noise},
       {"epochs", s.epochs},
       {"seed", s.seed},
       {"lr", s.learning_rate},
       {"batch", s.batch},
       {"threads", s.threads}},
      data.str(), seconds_since(start), r.epoch_seconds, md.str());
}

// --- train finetune --------------------------------------------------------------------

struct FinetuneOptions {
  std::string houses, val_houses;
  int episodes = 150, val_episodes = 30;
  int every = 3;
  std::string renderer = "gl";
  int collect_threads = 2;
};

void train_finetune_command(const FinetuneOptions& o, CompletionTrainSettings s,
                            const std::string& out, const std::string& command) {
  s.out = out;
  require(!s.init.empty(), "--init is required: the anticipation model to fine-tune");
  require(fs::absolute(s.init) != fs::absolute(out), "--out must not be the --init model");
  require(o.episodes >= 1 && o.val_episodes >= 1,
          "--episodes and --val-episodes must be at least 1");
  require(o.every >= 1, "--every must be at least 1");
  require(o.collect_threads >= 1 && o.collect_threads <= 64,
          "--collect-threads must be in [1, 64]");
  check_anticipation_model(s.init);
  const auto start = std::chrono::steady_clock::now();
  const std::string init = s.init;
  if (!s.segmenter.empty()) {
    // A new segmenter under the init's completion net: the rendered samples must show what
    // the new one sees, so they are recorded with the two together, written beside --out.
    s.init = out + ".start.pt";
    replace_segmenter(init, s.segmenter, s.init);
  }
  auto record = [&](const House& h, const Episode& e, Sensors& sensors) {
    return record_completion_samples(h, e, sensors, s.init, o.every);
  };
  const auto train = render_episodes(o.houses, Split::train, o.episodes, s.seed, o.renderer,
                                     o.collect_threads, "train", record);
  const auto val = render_episodes(o.val_houses, Split::val, o.val_episodes, s.seed + 1, o.renderer,
                                   o.collect_threads, "val", record);
  std::printf("%zu rendered training samples, %zu validation samples\n", train.size(), val.size());
  const CompletionResult r = train_completion_reported(
      train, val, s,
      {{"before",
        "before fine-tuning (`" + init + "`" +
            (s.segmenter.empty() ? "" : " with the segmenter `" + s.segmenter + "`") + ")",
        evaluate_completion(s.init, val)},
       {"prior", kPriorLabel, evaluate_completion_prior(train, val)},
       {"observed_region", kObservedLabel, evaluate_observed_ceiling(train, val)}});
  std::ostringstream md;
  md << "On rendered shortest-path episodes of the held-out val houses, as the mapper sees them "
        "(its own segmenter's labels projected with depth; "
     << kCardColumns << "):\n\n"
     << r.table_md << " It starts from `" << init
     << "` (trained on synthetic partial maps; its card is beside it) and "
     << (s.segmenter.empty()
             ? "keeps its segmenter"
             : "replaces its segmenter with `" + s.segmenter + "` (its card is beside it)")
     << ".\n";
  std::ostringstream data;
  data << "- Training data: " << train.size() << " rendered steps (every " << o.every << " of "
       << o.episodes << " shortest-path episodes in the train houses of `" << o.houses << "`, "
       << o.renderer << " renderer)\n"
       << "- Validation data: " << val.size() << " steps of " << o.val_episodes
       << " episodes in the val houses of `" << o.val_houses << "`\n";
  write_card(
      out,
      "Anticipation mapper, fine-tuned on rendered views: " + fs::path(out).filename().string(),
      command,
      {{"init", init},
       {"segmenter", s.segmenter},
       {"room_weight", s.room_weight},
       {"episodes", o.episodes},
       {"every", o.every},
       {"epochs", s.epochs},
       {"seed", s.seed},
       {"lr", s.learning_rate},
       {"batch", s.batch},
       {"threads", s.threads}},
      data.str(), seconds_since(start), r.epoch_seconds, md.str());
}

void add_settings(CLI::App* cmd, std::string& out, TrainSettings& s) {
  cmd->add_option("--out", out, "the model file to write, MODEL.pt")->required();
  cmd->add_option("--epochs", s.epochs, "passes over the data")->capture_default_str();
  cmd->add_option("--seed", s.seed, "seed of weights, shuffling and sampling")
      ->capture_default_str();
  cmd->add_option("--lr", s.learning_rate, "Adam learning rate")->capture_default_str();
  cmd->add_option("--batch", s.batch, "samples per batch")->capture_default_str();
  cmd->add_option("--threads", s.threads, "LibTorch threads (1: the fastest on 2 busy cores)")
      ->capture_default_str();
  cmd->add_flag("--resume", s.resume, "continue from MODEL.pt.ckpt if it exists");
}

}  // namespace

void add_anticipation_train_commands(CLI::App* train, const std::string& command_line) {
  auto so = std::make_shared<SegmentationOptions>();
  auto ss = std::make_shared<SegmentationTrainSettings>();
  auto sout = std::make_shared<std::string>();
  ss->epochs = 8;
  ss->batch = 32;
  ss->learning_rate = 2e-3;
  ss->threads = 1;
  CLI::App* seg = train->add_subcommand(
      "segmentation", "Train the anticipation mapper's per-pixel room-type net on rendered views");
  seg->add_option("--houses", so->houses, "plans whose train houses give the training views")
      ->required();
  seg->add_option("--val-houses", so->val_houses,
                  "plans whose val houses give the validation views")
      ->required();
  seg->add_option("--episodes", so->episodes, "training episodes to render")->capture_default_str();
  seg->add_option("--val-episodes", so->val_episodes, "validation episodes to render")
      ->capture_default_str();
  seg->add_option("--every", so->every, "keep every N-th step's view")->capture_default_str();
  seg->add_option("--renderer", so->renderer, "gl or embree")->capture_default_str();
  seg->add_option("--collect-threads", so->collect_threads, "episodes rendered in parallel")
      ->capture_default_str();
  seg->add_option("--width", ss->width, "first-layer channels")->capture_default_str();
  seg->add_option("--context", ss->context,
                  "1: the image-wide context layer; 0: the net of the first shipped segmenter")
      ->capture_default_str();
  seg->add_option("--mirror", ss->mirror, "1: mirror half the training views")
      ->capture_default_str();
  seg->add_option("--depth", ss->depth,
                  "1: depth as a fourth input channel; 0: RGB only, as the first shipped ones")
      ->capture_default_str();
  add_settings(seg, *sout, *ss);
  seg->callback(
      [so, ss, sout, command_line] { train_segmentation_command(*so, *ss, *sout, command_line); });

  auto fo = std::make_shared<FinetuneOptions>();
  auto fs_ = std::make_shared<CompletionTrainSettings>();
  auto fout = std::make_shared<std::string>();
  fs_->epochs = 3;
  fs_->batch = 16;
  fs_->learning_rate = 3e-4;
  fs_->threads = 1;
  CLI::App* ft = train->add_subcommand(
      "finetune",
      "Fine-tune the anticipation mapper's completion net on rendered views, as it sees them");
  ft->add_option("--init", fs_->init, "the anticipation model to start from")->required();
  ft->add_option("--houses", fo->houses, "plans whose train houses give the training episodes")
      ->required();
  ft->add_option("--val-houses", fo->val_houses,
                 "plans whose val houses give the validation episodes")
      ->required();
  ft->add_option("--episodes", fo->episodes, "training episodes to render")->capture_default_str();
  ft->add_option("--val-episodes", fo->val_episodes, "validation episodes to render")
      ->capture_default_str();
  ft->add_option("--every", fo->every, "keep every N-th step")->capture_default_str();
  ft->add_option("--renderer", fo->renderer, "gl or embree")->capture_default_str();
  ft->add_option("--collect-threads", fo->collect_threads, "episodes rendered in parallel")
      ->capture_default_str();
  ft->add_option("--room-weight", fs_->room_weight, "loss weight of the room-of-type-r class")
      ->capture_default_str();
  ft->add_option("--segmenter", fs_->segmenter,
                 "a segmentation model to use instead of the init's (default: keep the init's)");
  add_settings(ft, *fout, *fs_);
  ft->callback(
      [fo, fs_, fout, command_line] { train_finetune_command(*fo, *fs_, *fout, command_line); });

  auto co = std::make_shared<CompletionOptions>();
  auto cs = std::make_shared<CompletionTrainSettings>();
  auto cout = std::make_shared<std::string>();
  cs->epochs = 6;
  cs->batch = 16;
  cs->learning_rate = 1e-3;
  cs->threads = 1;
  CLI::App* comp = train->add_subcommand("completion",
                                         "Train the anticipation mapper's completion U-Net on "
                                         "partial maps of generated houses (no rendering)");
  comp->add_option("--train-houses", co->train_houses, "generated train houses")
      ->capture_default_str();
  comp->add_option("--val-houses", co->val_houses, "generated val houses")->capture_default_str();
  comp->add_option("--house-seed", co->house_seed, "the houses' generator seed")
      ->capture_default_str();
  comp->add_option("--trajectories", co->view.trajectories_per_house, "trajectories per house")
      ->capture_default_str();
  comp->add_option("--samples", co->view.samples_per_trajectory, "samples per trajectory")
      ->capture_default_str();
  comp->add_option("--room-mislabel", co->view.room_mislabel,
                   "with --uniform-noise: probability that a room's evidence is wrong")
      ->capture_default_str();
  comp->add_option("--point-noise", co->view.point_noise,
                   "probability that a point's evidence is drawn on its own")
      ->capture_default_str();
  comp->add_option("--collect-threads", co->collect_threads, "houses built in parallel")
      ->capture_default_str();
  comp->add_flag("--uniform-noise{false}", co->measured_noise,
                 "perception noise from --room-mislabel and --point-noise, not the segmenter's "
                 "measured confusion");
  comp->add_option("--segmenter", cs->segmenter, "the segmentation model to bundle")->required();
  comp->add_option("--width", cs->width, "the U-Net's first-level channels")->capture_default_str();
  comp->add_option("--room-weight", cs->room_weight, "loss weight of the room-of-type-r class")
      ->capture_default_str();
  add_settings(comp, *cout, *cs);
  comp->callback(
      [co, cs, cout, command_line] { train_completion_command(*co, *cs, *cout, command_line); });
}

}  // namespace unscene
