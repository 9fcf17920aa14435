#include "viewer/cli/train_command.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
#include <thread>

#include "agent/presets.h"
#include "agent/training.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house_plan.h"
#include "sim/io.h"
#include "sim/random.h"
#include "viewer/cli/progress.h"
#include "viewer/cli/train_all_command.h"
#include "viewer/cli/train_anticipation_command.h"
#include "viewer/cli/train_policy_command.h"
#include "viewer/cli/train_support.h"
#include "viewer/run/mpi_world.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

struct CollectOptions {
  std::string houses;
  std::string split = "train";
  int episodes = 100;
  uint64_t seed = 1;
  std::string out;
  std::string renderer = "gl";
  int resolution = 256;
  int threads = 1;
  std::string mapper;  // a mapper model whose maps are recorded at every step
  std::string agent;   // an agent preset that drives `agent_share` of the episodes
  double agent_share = 0.5;
  std::string models;  // the directory the agent's models come from (assets/models)
  std::string point;   // a point model file in place of the agent preset's
};

// Whether the agent drives episode `index` (about `share` of them, spread over the houses).
bool agent_drives(uint64_t seed, size_t index, double share) {
  const double u = static_cast<double>(mix64(mix64(seed) ^ index) >> 11) * 0x1.0p-53;
  return u < share;
}

// Hands trajectories to a writer in `order` as soon as those before them are in, so that a
// collection holds only the ones recorded ahead of their turn, never the whole data set.
class OrderedSink {
 public:
  OrderedSink(TrainingDataWriter& writer, std::vector<size_t> order, size_t episodes)
      : writer_(writer), order_(std::move(order)), pending_(episodes) {}

  // Thread-safe; writes under the lock, so the other recorders wait while it compresses.
  void put(size_t index, Trajectory trajectory) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.at(index) = std::move(trajectory);
    for (; next_ < order_.size() && pending_[order_[next_]]; ++next_) {
      writer_.add(*pending_[order_[next_]]);
      pending_[order_[next_]].reset();
    }
  }

 private:
  std::mutex mutex_;
  TrainingDataWriter& writer_;
  std::vector<size_t> order_;
  std::vector<std::optional<Trajectory>> pending_;  // by episode index
  size_t next_ = 0;                                 // into order_
};

void collect(const CollectOptions& o, const std::string& command_line) {
  const auto split = parse_split(o.split);
  if (!split) throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.episodes < 1) throw UsageError("--episodes must be at least 1");
  if (o.threads < 1) throw UsageError("--threads must be at least 1");
  if (o.agent.empty() && !(o.models.empty() && o.point.empty()))
    throw UsageError("--models and --point are the --agent's: give an --agent");
  if (o.renderer != "gl" && o.renderer != "embree")
    throw UsageError("--renderer must be gl or embree, not '" + o.renderer + "'");
  CameraSettings camera;
  camera.width = camera.height = o.resolution;
  check_camera(camera);
  const HouseSet houses(o.houses);
  std::vector<std::string> ids;
  for (const std::string& id : houses.ids())
    if (load_house_plan(houses.dir() / (id + ".house.json")).split == *split) ids.push_back(id);
  if (ids.empty()) throw Error(o.houses + ": no " + o.split + " houses");
  const std::vector<Episode> episodes = generate_episodes(houses, ids, o.episodes, o.seed);
  if (!o.mapper.empty()) make_model_mapper(o.mapper, 0);  // a bad file fails before any work
  AgentOptions agent(o.agent, "planner");
  agent.models_dir = o.models;
  agent.point = o.point;
  if (!o.agent.empty()) {
    if (!(o.agent_share >= 0 && o.agent_share <= 1))
      throw UsageError("--agent-share must lie in [0, 1]");
    check_agent_options(agent);
    std::error_code ec;
    const std::string own = preset_models(agent).mapper;
    if (!o.mapper.empty() && (own.empty() || !fs::equivalent(own, o.mapper, ec)))
      throw UsageError("--agent " + o.agent + " has " +
                       (own.empty() ? "no mapper" : "the mapper " + own) +
                       ", not the --mapper whose maps the other episodes record, " + o.mapper);
  }
  const auto driven = [&](size_t i) {
    return !o.agent.empty() && agent_drives(o.seed, i, o.agent_share);
  };

  // Under mpirun each rank records 1/N of the episodes, grouped by house (share_out), and hands
  // them to rank 0 through a part file beside the output; rank 0 writes the data one process would.
  const MpiWorld& world = MpiWorld::get();
  const std::vector<size_t> mine = share_of(episodes, world.size(), world.rank());
  const auto part_dir = [&](int rank) {
    return fs::path(o.out + ".rank-" + std::to_string(rank) + "-of-" +
                    std::to_string(world.size()));
  };

  TrainingFlags flags;
  flags.has_maps = !o.mapper.empty();
  flags.has_geometry = true;  // both recorders project every view's depth
  flags.has_step_points = !o.agent.empty();
  // Rank 0 writes every episode in order; another rank its own share, into its part file.
  TrainingDataWriter writer(world.root() ? fs::path(o.out) : part_dir(world.rank()), flags,
                            world.root() ? episodes.size() : mine.size());
  std::vector<size_t> order = mine;
  if (world.root()) {
    order.resize(episodes.size());
    std::iota(order.begin(), order.end(), size_t{0});
  }
  OrderedSink sink(writer, order, episodes.size());
  Progress progress("collect", static_cast<long>(episodes.size()), world.root());
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    try {
      for (size_t k = next++; k < mine.size(); k = next++) {
        const size_t i = mine[k];
        const House& house = houses.get(episodes[i].scene_id);
        RendererSensors sensors(make_renderer(o.renderer, house.scene, camera));
        if (driven(i)) {
          sink.put(i, record_agent_episode(house, episodes[i], sensors, agent, mix64(o.seed + i),
                                           flags.has_maps));
        } else {
          std::unique_ptr<Mapper> mapper;
          if (!o.mapper.empty()) mapper = make_model_mapper(o.mapper, mix64(o.seed + i));
          sink.put(i, record_shortest_path(house, episodes[i], sensors, mapper.get()));
        }
        progress.advance(world.size());
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = mine.size();
    }
  };
  std::vector<std::thread> threads;
  for (int i = 0; i < o.threads; ++i) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  if (!failure && !world.root()) {
    try {
      writer.finish("{}");
    } catch (...) {
      failure = std::current_exception();
    }
  }
  const bool every_rank_ran = world.all(!failure);
  if (failure) std::rethrow_exception(failure);
  if (!every_rank_ran) throw FailedOnAnotherRank();
  if (!world.root()) return;
  for (int rank = 1; rank < world.size(); ++rank) {
    TrainingData part = read_training_data(part_dir(rank));
    const std::vector<size_t> theirs = share_of(episodes, world.size(), rank);
    require(part.trajectories.size() == theirs.size(),
            part_dir(rank).string() + ": not the trajectories of rank " + std::to_string(rank));
    for (size_t k = 0; k < theirs.size(); ++k) sink.put(theirs[k], std::move(part.trajectories[k]));
    fs::remove_all(part_dir(rank));
  }
  progress.finish();

  json manifest = {
      {"format", flags.has_step_points ? "unscene-trajectories/4" : "unscene-trajectories/3"},
      {"command", command_line},
      {"houses", fs::absolute(o.houses).string()},
      {"house_ids", ids},
      {"split", o.split},
      {"episodes", episodes.size()},
      {"steps", writer.steps()},
      {"seed", o.seed},
      {"renderer", o.renderer},
      {"resolution", o.resolution},
      {"image_size", kModelImageSize},
      {"crop_cells", kCropCells}};
  if (!o.agent.empty()) {
    size_t count = 0;
    for (size_t i = 0; i < episodes.size(); ++i) count += driven(i) ? 1 : 0;
    manifest["agent"] = o.agent;
    manifest["agent_share"] = o.agent_share;
    const PresetModels models = preset_models(agent);
    for (const auto& [key, file] :
         {std::pair{"agent_mapper", models.mapper}, {"agent_point", models.point}})
      if (!file.empty()) manifest[key] = fs::absolute(file).string();
    manifest["agent_episodes"] = count;
  }
  if (!o.mapper.empty()) {
    manifest["mapper"] = fs::absolute(o.mapper).string();
    manifest["mapper_sha256"] = sha256_hex(read_file(o.mapper));
  }
  writer.finish(manifest.dump(2) + "\n");
  std::printf("wrote %zu trajectories, %zu steps, from %zu %s houses to %s\n", episodes.size(),
              writer.steps(), ids.size(), o.split.c_str(), o.out.c_str());
}

json manifest_of(const std::string& dir) {
  const fs::path path = fs::path(dir) / "manifest.json";
  try {
    return json::parse(read_file(path));
  } catch (const json::exception& e) {
    throw Error(path.string() + ": not JSON (" + e.what() + ")");
  }
}

struct TrainCommon {
  std::string data;
  std::string val;
  std::string out;
};

void add_common(CLI::App* cmd, TrainCommon& c, TrainSettings& s) {
  cmd->add_option("--data", c.data, "training data from `unscene train collect`")->required();
  cmd->add_option("--val", c.val, "validation data, collected in other (held-out) houses")
      ->required();
  cmd->add_option("--out", c.out, "the model file to write, MODEL.pt")->required();
  cmd->add_option("--epochs", s.epochs, "passes over the data")->capture_default_str();
  cmd->add_option("--seed", s.seed, "seed of weights, shuffling and sampling")
      ->capture_default_str();
  cmd->add_option("--lr", s.learning_rate, "Adam learning rate")->capture_default_str();
  cmd->add_option("--batch", s.batch, "episodes (mapper) or steps (point) per batch")
      ->capture_default_str();
  cmd->add_option("--threads", s.threads, "LibTorch threads")->capture_default_str();
  cmd->add_flag("--resume", s.resume, "continue from MODEL.pt.ckpt if it exists");
}

// "600 shortest-path episodes", or with `collect --agent`, "600 episodes, 300 of them driven
// by PRESET and the rest on the shortest path".
std::string episodes_phrase(const json& data) {
  const std::string episodes = std::to_string(data.value("episodes", 0));
  if (!data.contains("agent")) return episodes + " shortest-path episodes";
  return episodes + " episodes, " + std::to_string(data.value("agent_episodes", 0)) +
         " of them driven by " + data.value("agent", "") + " and the rest on the shortest path";
}

// The model card, MODEL.md: written by the command that trained the model.
void write_model_card(const std::string& model, const std::string& title,
                      const std::string& command, const json& settings, const json& data,
                      const json& val, double seconds, const std::string& metrics_md) {
  std::ostringstream md;
  md << "# " << title << "\n\n"
     << "Written by `unscene train` when it finished; do not edit by hand.\n\n"
     << "- Command: `" << command << "`\n"
     << "- Settings: `" << settings.dump() << "`\n"
     << "- Training data: " << episodes_phrase(data) << ", " << data.value("steps", 0)
     << " steps, in " << data["house_ids"].size() << " " << data.value("split", "") << " houses (`"
     << data.value("command", "") << "`)\n"
     << "- Validation data: " << val.value("episodes", 0) << " episodes, " << val.value("steps", 0)
     << " steps, in " << val["house_ids"].size() << " " << val.value("split", "") << " houses (`"
     << val.value("command", "") << "`)\n"
     << "- Training time: " << static_cast<int>(seconds + 0.5) << " s on this machine ("
     << std::thread::hardware_concurrency() << " hardware threads)\n"
     << "- File: " << fs::file_size(model) << " bytes (half-precision weights)\n\n"
     << "## Metrics (last epoch, validation)\n\n"
     << metrics_md << "\n";
  write_file_atomic(fs::path(model).replace_extension(".md"), md.str());
}

void train_mapper_command(const TrainCommon& c, MapperTrainSettings s, const std::string& command) {
  s.out = c.out;
  const json data_manifest = manifest_of(c.data), val_manifest = manifest_of(c.val);
  const TrainingData train = read_training_data(c.data), val = read_training_data(c.val);
  const auto start = std::chrono::steady_clock::now();
  const MapMetrics prior = evaluate_frequency_prior(train, val);
  std::printf("frequency prior on validation: %s\n", map_line(prior).c_str());
  std::fflush(stdout);  // a log file is block-buffered: show the baseline before the epochs
  EpochLog log(c.out, s.resume);
  EpochBar bar;
  TrainHooks hooks;
  hooks.progress = bar.hook();
  hooks.epoch_done = [&](const EpochReport& r) {
    bar.finish();
    std::printf("epoch %d/%d  loss %.4f  val loss %.4f  val %s  %.0f samples/s  %.0f s\n", r.epoch,
                r.epochs, r.train_loss, r.val_loss, map_line(r.map).c_str(), r.samples_per_second,
                r.seconds);
    std::fflush(stdout);
    log.add({{"epoch", r.epoch},
             {"train_loss", r.train_loss},
             {"val_loss", r.val_loss},
             {"val", map_json(r.map)},
             {"samples_per_second", r.samples_per_second},
             {"seconds", r.seconds}});
  };
  const EpochReport last = train_mapper(train, val, s, hooks);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream md;
  const auto row = [](const std::string& name, const MapMetrics& m) {
    return "| " + name + " | " + percent(m.miou) + " | " + percent(m.class_accuracy[0]) + " | " +
           percent(m.class_accuracy[1]) + " | " + percent(m.class_accuracy[2]) + " | " +
           percent(m.mean_accuracy) + " | " + percent(m.class_iou[2]) + " |\n";
  };
  md << "| | mIoU | class 1 (outside) | class 2 (inside, other) | class 3 (in room) | avg | "
        "class-3 IoU |\n"
     << "|---|---|---|---|---|---|---|\n"
     << row("this mapper (" + s.variant + (s.aligned ? ", aligned" : "") + ")", last.map)
     << row("per-class frequency prior", prior) << "\n"
     << "Percentages over " << last.map.cells << " crop cells; epochs " << last.epochs
     << ", final training loss " << last.train_loss << ", validation loss " << last.val_loss
     << ".\n";
  write_model_card(c.out, "Mapper `" + s.variant + "`: " + fs::path(c.out).filename().string(),
                   command,
                   {{"variant", s.variant},
                    {"width", s.width},
                    {"feature", s.feature},
                    {"fuse", s.fuse},
                    {"hidden", s.hidden},
                    {"epochs", s.epochs},
                    {"seed", s.seed},
                    {"lr", s.learning_rate},
                    {"batch", s.batch},
                    {"teacher_forcing", s.teacher_forcing},
                    {"prior_init", s.prior_init},
                    {"aligned", s.aligned},
                    {"window", s.window},
                    {"threads", s.threads}},
                   data_manifest, val_manifest, seconds, md.str());
}

json point_json(const PointMetrics& m) {
  return {{"point_error_m", m.error_m}, {"relative_error", m.relative_error}};
}

std::string point_row(const std::string& name, const PointMetrics& m) {
  return "| " + name + " | " + percent(m.error_m) + " | " + percent(m.relative_error) + " |\n";
}

// The training seconds of every epoch in a model's log, so that a run resumed from its
// checkpoint reports the time of all its epochs.
double logged_seconds(const std::string& model) {
  double seconds = 0;
  std::istringstream lines(read_file(model + ".log.jsonl"));
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) seconds += json::parse(line).value("seconds", 0.0);
  return seconds;
}

// The model card's rows for each decoding of the heatmap.
std::string decoding_rows(const EpochReport& r) {
  const std::map<std::string, std::string> names = {
      {"argmax", "its heatmap's argmax cell"},
      {"mean", "its heatmap's mean"},
      {"median", "its heatmap's median (the likely cell nearest the others on average)"}};
  std::string rows;
  for (const auto& [decode, m] : r.point_by_decode) rows += point_row(names.at(decode), m);
  return rows;
}

void train_point_command(const TrainCommon& c, PointTrainSettings s, const std::string& command) {
  s.out = c.out;
  const json data_manifest = manifest_of(c.data), val_manifest = manifest_of(c.val);
  const TrainingData train = read_training_data(c.data), val = read_training_data(c.val);
  const PointMetrics rule = evaluate_nearest_cell_rule(val);
  std::printf("nearest-cell rule (GT crops) on validation: point error %.2f m (%.1f%%)\n",
              rule.error_m, rule.relative_error);
  const PointMetrics prior = evaluate_point_prior(train, val, s.label);
  std::printf("prior (the type's mean training point) on validation: point error %.2f m (%.1f%%)\n",
              prior.error_m, prior.relative_error);
  std::optional<PointMetrics> belief_rule;
  if (val.has_maps) {
    belief_rule = evaluate_belief_rule(val);
    std::printf("belief-map rule (recorded maps) on validation: point error %.2f m (%.1f%%)\n",
                belief_rule->error_m, belief_rule->relative_error);
  }
  std::fflush(stdout);
  EpochLog log(c.out, s.resume);
  EpochBar bar;
  TrainHooks hooks;
  hooks.progress = bar.hook();
  hooks.epoch_done = [&](const EpochReport& r) {
    bar.finish();
    std::string decodings;
    for (const auto& [decode, m] : r.point_by_decode) {
      char part[64];
      std::snprintf(part, sizeof part, ", %s %.2f m %.1f%%", decode.c_str(), m.error_m,
                    m.relative_error);
      decodings += part;
    }
    std::printf(
        "epoch %d/%d  loss %.4f  val loss %.4f  val point error %.2f m (%.1f%%, %s%s; "
        "nearest-cell rule %.2f m %.1f%%; best epoch %d)  %.0f samples/s  %.0f s\n",
        r.epoch, r.epochs, r.train_loss, r.val_loss, r.point.error_m, r.point.relative_error,
        r.point_decode.c_str(), decodings.c_str(), rule.error_m, rule.relative_error, r.best_epoch,
        r.samples_per_second, r.seconds);
    std::fflush(stdout);
    json val_json = point_json(r.point);
    val_json["decode"] = r.point_decode;
    for (const auto& [decode, m] : r.point_by_decode) val_json[decode] = point_json(m);
    log.add({{"epoch", r.epoch},
             {"train_loss", r.train_loss},
             {"val_loss", r.val_loss},
             {"val", val_json},
             {"nearest_cell_rule", point_json(rule)},
             {"samples_per_second", r.samples_per_second},
             {"seconds", r.seconds}});
  };
  EpochReport last = train_point(train, val, s, hooks);
  // A finished run resumed trains nothing: its last epoch's training loss is in the log.
  if (last.epoch == 0 || last.train_loss == 0)
    last.train_loss = log.last().value("train_loss", 0.0);
  const double seconds = logged_seconds(c.out);
  std::ostringstream md;
  md << "| | point error (m) | relative error (%) |\n|---|---|---|\n"
     << point_row("this model (maps: " + s.maps + ", decoding: " + last.point_decode + ")",
                  last.point)
     << decoding_rows(last)
     << point_row("no learning, the prior: the target type's mean training point", prior)
     << point_row("no learning: the nearest target-type cell of the GT crop", rule)
     << (belief_rule ? point_row("no learning: the nearest cell of the recorded maps with "
                                 "P(target type) >= 0.5, else their likeliest",
                                 *belief_rule)
                     : std::string())
     << "\n"
     << "Over " << last.point.samples
     << " validation steps. Relative error: the distance from the predicted to the true P_GT "
        "over the distance from the agent to P_GT (at least 1 m). Epochs "
     << last.epoch << " of " << s.epochs
     << (last.epoch < s.epochs ? " (the --max-minutes budget stopped it)" : "")
     << "; the file holds epoch " << last.best_epoch
     << ", the one with the lowest validation relative error (these metrics are its). Last "
        "epoch's training loss "
     << last.train_loss << ", the file's validation loss " << last.val_loss << ".\n";
  write_model_card(c.out,
                   "Point predictor (maps: " + s.maps + "): " + fs::path(c.out).filename().string(),
                   command,
                   {{"maps", s.maps},
                    {"mapper", s.maps == "recorded" ? data_manifest.value("mapper", "") : s.mapper},
                    {"label", s.label},
                    {"width", s.width},
                    {"image_features", s.resolved_image_features()},
                    {"decode", s.decode},
                    {"mirror", s.mirror},
                    {"relative_loss", s.relative_loss},
                    {"epochs", s.epochs},
                    {"max_minutes", s.max_minutes},
                    {"seed", s.seed},
                    {"lr", s.learning_rate},
                    {"batch", s.batch},
                    {"threads", s.threads}},
                   data_manifest, val_manifest, seconds, md.str());
}

}  // namespace

void add_train_command(CLI::App& app, const std::string& command_line) {
  CLI::App* train = app.add_subcommand(
      "train", "Collect training data and train the mappers, the point predictor and the policies");
  train->require_subcommand(1);
  add_anticipation_train_commands(train, command_line);
  add_policy_train_command(train, command_line);
  add_train_all_command(train);

  auto co = std::make_shared<CollectOptions>();
  CLI::App* collect_cmd = train->add_subcommand(
      "collect",
      "Record trajectories on the shortest path or driven by an --agent (RGB, actions, GT "
      "crops, P_GT)");
  collect_cmd->add_option("--houses", co->houses, "directory of *.house.json plans")->required();
  collect_cmd->add_option("--split", co->split, "use the houses of this split: train, val or test")
      ->capture_default_str();
  collect_cmd->add_option("--episodes", co->episodes, "episodes to generate and record")
      ->capture_default_str();
  collect_cmd->add_option("--seed", co->seed, "episode generation seed")->capture_default_str();
  collect_cmd->add_option("--out", co->out, "data directory")->required();
  collect_cmd->add_option("--renderer", co->renderer, "gl or embree")->capture_default_str();
  collect_cmd->add_option("--resolution", co->resolution, "sensor width and height")
      ->capture_default_str();
  collect_cmd->add_option("--threads", co->threads, "episodes recorded in parallel")
      ->capture_default_str();
  collect_cmd->add_option("--mapper", co->mapper,
                          "a mapper model whose belief maps of the target are recorded at "
                          "every step (for `train point --maps recorded`)");
  collect_cmd->add_option("--agent", co->agent,
                          "an agent preset that drives --agent-share of the episodes, each step "
                          "labelled with the nearest room of the type from where it stands "
                          "(DAgger's data; with --mapper, it must have that mapper)");
  collect_cmd
      ->add_option("--agent-share", co->agent_share,
                   "the share of the episodes the --agent drives; the shortest path the rest")
      ->capture_default_str();
  collect_cmd->add_option("--models", co->models,
                          "directory of the --agent's model files (default: the shipped "
                          "assets/models)");
  collect_cmd->add_option("--point", co->point,
                          "point model file in place of the --agent preset's");
  collect_cmd->callback([co, command_line] { collect(*co, command_line); });

  auto mc = std::make_shared<TrainCommon>();
  auto ms = std::make_shared<MapperTrainSettings>();
  ms->epochs = 6;
  ms->batch = 4;
  ms->learning_rate = 1e-3;
  ms->threads = 1;  // on 2 busy cores, two LibTorch threads fight (docs/performance.md)
  CLI::App* mapper_cmd = train->add_subcommand("mapper", "Train the map generator f_map");
  add_common(mapper_cmd, *mc, *ms);
  mapper_cmd->add_option("--variant", ms->variant, "lstm (the paper's), lstm-nomaps or cnn")
      ->capture_default_str();
  mapper_cmd->add_option("--width", ms->width, "encoders' first-layer channels")
      ->capture_default_str();
  mapper_cmd->add_option("--feature", ms->feature, "image and map feature size")
      ->capture_default_str();
  mapper_cmd->add_option("--fuse", ms->fuse, "LSTM input size")->capture_default_str();
  mapper_cmd->add_option("--hidden", ms->hidden, "LSTM hidden units")->capture_default_str();
  mapper_cmd
      ->add_option("--teacher-forcing", ms->teacher_forcing,
                   "probability of the ground-truth previous map in training")
      ->capture_default_str();
  mapper_cmd->add_flag("--no-prior-init{false}", ms->prior_init,
                       "start the cell prior at zero, not at the crops' log class frequencies");
  mapper_cmd->add_flag("--aligned", ms->aligned,
                       "add the aligned path: the view's depth and the previous maps warped by "
                       "GPS+compass, on the output grid (docs/paper.md, deviation 13); "
                       "--teacher-forcing then defaults to 0");
  mapper_cmd
      ->add_option("--window", ms->window,
                   "truncated backpropagation: an update every N steps (0: per batch)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  mapper_cmd->callback([mc, ms, command_line, mapper_cmd] {
    // Fed the truth, an aligned path learns to copy it, and collapses at inference.
    if (ms->aligned && mapper_cmd->count("--teacher-forcing") == 0) ms->teacher_forcing = 0;
    train_mapper_command(*mc, *ms, command_line);
  });

  auto pc = std::make_shared<TrainCommon>();
  auto ps = std::make_shared<PointTrainSettings>();
  ps->epochs = 6;
  ps->batch = 64;
  ps->learning_rate = 1e-3;
  CLI::App* point_cmd = train->add_subcommand("point", "Train the point predictor f_point");
  add_common(point_cmd, *pc, *ps);
  point_cmd
      ->add_option("--maps", ps->maps,
                   "maps it learns from: predicted (by --mapper), recorded (by the data's "
                   "`collect --mapper`), gt or none")
      ->capture_default_str();
  point_cmd
      ->add_option("--label", ps->label,
                   "the point it learns: aim (P_GT 0.5 m inside its room) or goal (P_GT)")
      ->capture_default_str();
  point_cmd->add_option("--mapper", ps->mapper, "the mapper model that predicts them");
  point_cmd->add_option("--width", ps->width, "channels of the heatmap's convolutions")
      ->capture_default_str();
  point_cmd
      ->add_option("--image-features", ps->image_features,
                   "image features given to every cell; 0 drops the image; -1: 0 with --maps "
                   "gt, else 8")
      ->capture_default_str();
  point_cmd
      ->add_option("--decode", ps->decode,
                   "the point of the heatmap: argmax, mean, median, or auto (the best on --val)")
      ->capture_default_str();
  point_cmd->add_flag("--no-mirror{false}", ps->mirror,
                      "do not flip half of each batch left-right");
  point_cmd->add_flag("--relative-loss", ps->relative_loss,
                      "weigh each step's L1 term by one over its distance to P_GT, as the "
                      "relative error does");
  point_cmd
      ->add_option("--max-minutes", ps->max_minutes,
                   "wall-time budget: start no epoch that would end past it (0: none)")
      ->capture_default_str();
  point_cmd->callback([pc, ps, command_line] { train_point_command(*pc, *ps, command_line); });
}

}  // namespace unscene
