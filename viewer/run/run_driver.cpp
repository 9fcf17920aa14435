#include "viewer/run/run_driver.h"

#include <nlohmann/json.hpp>

extern "C" {
#include <libavutil/mem.h>
#include <libavutil/sha.h>
}
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <system_error>
#include <thread>

#include "agent/exec_agent.h"
#include "code_hash.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "sim/random.h"
#include "sim/rounding.h"
#include "viewer/cli/progress.h"
#include "viewer/run/mpi_world.h"
#include "viewer/run/record.h"
#include "viewer/run/recorder.h"
#include "viewer/run/run_files.h"
#include "viewer/video/render_episode.h"
#include "viewer/video/video_writer.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// More threads than this is a typing mistake, not a machine: thread creation would fail
// part way (std::terminate, before this check).
constexpr int kMaxThreads = 256;
// Presets that never consult a point navigator: --nav changes nothing for them.
RunBinding make_binding(const RunConfig& c, const std::string& renderer,
                        const std::vector<Episode>& episodes, const HouseSet& houses) {
  const PresetModels models = preset_models(c.agent);
  auto file_hash = [](const std::string& path) {
    return path.empty() ? std::string("none") : sha256_hex(read_file(path));
  };
  // The plans the episodes use, by id and content: other plans in the folder change nothing.
  std::set<std::string> scenes;
  for (const Episode& e : episodes) scenes.insert(e.scene_id);
  std::string plans;
  for (const std::string& id : scenes) {
    plans += id;
    const auto files = houses.has(id) ? houses.source_files(id)
                                      : std::vector<fs::path>{houses.dir() / (id + ".house.json")};
    for (const fs::path& file : files) plans += " " + sha256_hex(read_file(file));
    plans += "\n";
  }
  RunBinding b;
  b.fields = {{"agent", c.agent.preset},
              {"nav", preset_uses_navigator(c.agent.preset) ? c.agent.nav : "none"},
              {"mapper_sha256", file_hash(models.mapper)},
              {"point_sha256", file_hash(models.point)},
              {"renderer", renderer},
              {"resolution", renderer == "none" ? "none" : std::to_string(c.resolution)},
              {"episodes_sha256", sha256_hex(read_file(c.episodes))},
              {"houses_sha256", sha256_hex(plans)},
              {"seed", std::to_string(c.seed)},
              {"record_version", std::to_string(kRunVersion)},
              {"code_sha256", code_sha256()}};
  // A policy's weights bind the run where one acts (older runs, without, keep their binding).
  if (!models.policy.empty()) {
    b.fields.emplace_back("policy_sha256", file_hash(models.policy));
    b.fields.emplace_back("policy_actions", c.agent.policy_sample ? "sampled" : "greedy");
  }
  // A shard holds other episodes than the whole run and than the other shards.
  if (c.shard_count > 1)
    b.fields.emplace_back("shard",
                          std::to_string(c.shard_index) + "/" + std::to_string(c.shard_count));
  return b;
}

json binding_json(const RunBinding& b) {
  json j = json::object();
  for (const auto& [field, value] : b.fields) j[field] = value;
  return j;
}

std::string shown(const std::string& field, const std::string& value) {
  const bool hash = field.size() > 6 && field.compare(field.size() - 6, 6, "sha256") == 0;
  return "'" + (hash && value.size() > 12 ? value.substr(0, 12) : value) + "'";
}

// The first field in which the run in `run_json` differs from `b`, described; or nullopt.
std::optional<std::string> binding_difference(const fs::path& run_json, const RunBinding& b) {
  RunFile stored;
  try {
    stored = parse_run_file(read_file(run_json), run_json.string());
  } catch (const Error& e) {
    return std::string("its run.json is unreadable (") + e.what() + ")";
  }
  if (!stored.binding)
    return std::string("its run.json has no configuration binding (an older unscene's run)");
  for (const auto& [field, value] : b.fields) {
    const auto there = std::find_if(
        stored.binding->begin(), stored.binding->end(),
        [&field = field](const auto& stored_field) { return stored_field.first == field; });
    if (there == stored.binding->end())
      return field + " is missing there, " + shown(field, value) + " here";
    if (there->second != value)
      return field + " is " + shown(field, there->second) + " there, " + shown(field, value) +
             " here";
  }
  return std::nullopt;
}

// `inner` is `outer` or lies below it (both made absolute and free of symlinks and dots).
bool within(const fs::path& inner, const fs::path& outer) {
  const fs::path i = fs::weakly_canonical(fs::absolute(inner)),
                 o = fs::weakly_canonical(fs::absolute(outer));
  const auto [end, _] = std::mismatch(o.begin(), o.end(), i.begin(), i.end());
  return end == o.end() || (std::next(end) == o.end() && end->empty());  // "dir/" is "dir"
}

// A run directory may neither lie among its inputs nor hold them: replacing it (--force,
// or a fresh run of the same configuration) removes it whole.
void check_out_location(const RunConfig& c) {
  const std::string out = "--out " + c.out.string();
  if (within(c.out, c.houses))
    throw Error(out + " lies inside the houses directory " + c.houses.string());
  if (within(c.houses, c.out))
    throw Error(out + " holds the houses directory " + c.houses.string());
  const PresetModels models = preset_models(c.agent);
  for (const std::string& input : {c.episodes.string(), models.mapper, models.point, models.policy})
    if (!input.empty() && within(input, c.out))
      throw Error(out + " holds " + input + ", an input of the run");
}

enum class Target { fresh, resume, replace };

RunSummary run_into(const RunConfig& c, const fs::path& work, Target target,
                    const std::vector<Episode>& episodes, const HouseSet& houses, json& run,
                    std::chrono::steady_clock::time_point started);

// Where the run goes: into an empty or absent directory, on into a run of the same
// configuration (--resume), or in place of a run (the same configuration without --resume,
// or another one with --force). Anything else is refused before any work.
Target choose_target(const RunConfig& c, const RunBinding& b) {
  std::error_code ec;
  if (!fs::exists(c.out, ec)) return Target::fresh;
  if (!fs::is_directory(c.out, ec)) throw Error(c.out.string() + ": not a directory");
  if (fs::is_empty(c.out, ec)) return Target::fresh;
  if (!fs::is_regular_file(c.out / "run.json", ec))
    throw Error(c.out.string() +
                ": not empty and not a run directory (no run.json); choose another --out");
  if (const auto difference = binding_difference(c.out / "run.json", b)) {
    if (!c.force)
      throw Error(c.out.string() + ": holds a run of another configuration: " + *difference +
                  " (--force replaces it, or choose another --out)");
    return Target::replace;
  }
  return c.resume && !c.force ? Target::resume : Target::replace;
}

// `dir` as an absolute path without a trailing separator, whose filename is the run's name.
fs::path run_location(const fs::path& dir) {
  fs::path d = fs::absolute(dir);
  if (d.filename().empty()) d = d.parent_path();
  return d;
}

}  // namespace

fs::path run_sibling(const fs::path& dir, const char* what) {
  const fs::path d = run_location(dir);
  return d.parent_path() /
         ("." + d.filename().string() + "." + what + "-" + std::to_string(::getpid()));
}

namespace {

void remove_tree(const fs::path& dir) {
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot remove: " + ec.message());
}

}  // namespace

void replace_run_directory(const fs::path& work, const fs::path& out) {
  const fs::path old = run_sibling(out, "old");
  remove_tree(old);
  std::error_code ec;
  fs::rename(out, old, ec);
  if (ec) throw Error(out.string() + ": cannot move the old run aside: " + ec.message());
  fs::rename(work, out, ec);
  if (ec) {
    std::error_code back;
    fs::rename(old, out, back);
    throw Error(out.string() + ": cannot move the new run into place: " + ec.message());
  }
  remove_tree(old);
}

namespace {

// A process id written in decimal, as the temporaries' names carry it; nullopt otherwise.
std::optional<pid_t> parse_pid(const std::string& digits) {
  if (digits.empty() || digits.size() > 9 ||
      digits.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const long pid = std::stol(digits);
  if (pid <= 0) return std::nullopt;
  return static_cast<pid_t>(pid);
}

// The process id a temporary's name carries: `<name>.tmp.<pid>` (sim/io.h) or
// `<name>.tmp.<pid>.mp4` (viewer/video/video_writer.h); nullopt for any other name.
std::optional<pid_t> temporary_owner(const std::string& name) {
  const size_t tag = name.rfind(".tmp.");
  if (tag == std::string::npos || tag == 0) return std::nullopt;
  std::string digits = name.substr(tag + 5);
  if (digits.size() > 4 && digits.compare(digits.size() - 4, 4, ".mp4") == 0)
    digits.resize(digits.size() - 4);
  return parse_pid(digits);
}

// The process id of a sibling of the run `name` (see sibling): `.<name>.new-<pid>` or
// `.<name>.old-<pid>`; nullopt for any other name.
std::optional<pid_t> sibling_owner(const std::string& name, const std::string& entry) {
  for (const char* what : {"new", "old"}) {
    const std::string prefix = "." + name + "." + what + "-";
    if (entry.size() > prefix.size() && entry.compare(0, prefix.size(), prefix) == 0)
      return parse_pid(entry.substr(prefix.size()));
  }
  return std::nullopt;
}

// Whether another process of this id runs (ours is not "another": a temporary named with
// our id before our work started was left by a dead process whose id we were given).
bool another_process_alive(pid_t pid) {
  if (pid == ::getpid()) return false;
  return ::kill(pid, 0) == 0 || errno == EPERM;
}

// Removes the temporaries under a run directory that a killed process left (a video being
// encoded, a file being written): only those whose process is gone, never a live one's.
void remove_dead_temporaries(const fs::path& run) {
  std::error_code ec;
  std::vector<fs::path> dead;
  for (auto it = fs::recursive_directory_iterator(run, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const auto owner = temporary_owner(it->path().filename().string());
    if (owner && !another_process_alive(*owner)) dead.push_back(it->path());
  }
  for (const fs::path& path : dead) {
    fs::remove(path, ec);
    if (ec) throw Error(path.string() + ": cannot remove a dead run's temporary: " + ec.message());
  }
}

// Removes the siblings of the run directory `out` that a killed replacing run left: its
// unfinished replacement `.D.new-<pid>`, or the old run `.D.old-<pid>` it was removing once
// the new one was in place. Only those of dead processes, never a live run's; and only while
// `out` exists, since a process killed between its two renames leaves no `out`, and then
// these two hold the only copies of the old run and of the new one.
void remove_dead_siblings(const fs::path& out) {
  const fs::path d = run_location(out);
  std::error_code ec;
  if (!fs::is_directory(d, ec)) return;
  const std::string name = d.filename().string();
  std::vector<fs::path> dead;
  for (auto it = fs::directory_iterator(d.parent_path(), ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    const auto owner = sibling_owner(name, it->path().filename().string());
    std::error_code type;  // an entry gone meanwhile is not an error of the listing
    if (owner && !another_process_alive(*owner) && it->is_directory(type))
      dead.push_back(it->path());
  }
  for (const fs::path& path : dead) {
    fs::remove_all(path, ec);
    if (ec) throw Error(path.string() + ": cannot remove a dead run's temporary: " + ec.message());
  }
}

uint64_t episode_seed(uint64_t run_seed, const std::string& episode_id) {
  uint64_t h = mix64(run_seed);
  for (char c : episode_id) h = mix64(h ^ static_cast<unsigned char>(c));
  return h;
}

RunSummary summarise(const std::vector<Episode>& episodes,
                     const std::vector<EpisodeMetrics>& metrics) {
  RunSummary s;
  s.per_type.assign(kNumTargetTypes, {});
  s.outcomes.assign(kNumOutcomes, 0);
  s.episodes = static_cast<int>(episodes.size());
  for (size_t i = 0; i < episodes.size(); ++i) {
    const EpisodeMetrics& m = metrics[i];
    s.success += m.success;
    s.spl += m.spl;
    s.path_length += m.path_length;
    s.geodesic_distance += m.geodesic_distance;
    TypeSummary& t = s.per_type[index_of(episodes[i].target)];
    ++t.episodes;
    t.success += m.success;
    t.spl += m.spl;
    ++s.outcomes[static_cast<int>(m.outcome)];
  }
  const double n = std::max(1, s.episodes);
  s.success /= n, s.spl /= n, s.path_length /= n, s.geodesic_distance /= n;
  for (TypeSummary& t : s.per_type)
    if (t.episodes > 0) t.success /= t.episodes, t.spl /= t.episodes;
  return s;
}

json summary_json(const RunSummary& s, const RunConfig& c) {
  json per_type = json::object();
  for (int t = 0; t < kNumTargetTypes; ++t) {
    const TypeSummary& ts = s.per_type[t];
    per_type[std::string(name_of(static_cast<RoomType>(t)))] = {
        {"episodes", ts.episodes},
        {"success", round_to(ts.success, 4)},
        {"spl", round_to(ts.spl, 4)}};
  }
  json outcomes = json::object();
  for (int o = 0; o < kNumOutcomes; ++o)
    outcomes[std::string(name_of(static_cast<Outcome>(o)))] = s.outcomes[o];
  return {{"agent", c.agent.preset},
          {"nav", c.agent.nav},
          {"episodes", s.episodes},
          {"success", round_to(s.success, 4)},
          {"spl", round_to(s.spl, 4)},
          {"mean_path_length", round_to(s.path_length, 4)},
          {"mean_geodesic_distance", round_to(s.geodesic_distance, 4)},
          {"per_target", per_type},
          {"outcomes", outcomes}};
}

std::string summary_markdown(const RunSummary& s, const RunConfig& c) {
  std::ostringstream md;
  char buf[256];
  md << "# Run summary: `" << c.agent.preset << "`";
  if (c.agent.preset != "random" && c.agent.preset != "shortest-path" && !c.agent.nav.empty())
    md << " (`--nav " << c.agent.nav << "`)";
  md << "\n\n";
  std::snprintf(buf, sizeof buf, "%d episodes from `%s`, houses `%s`.\n\n", s.episodes,
                c.episodes.string().c_str(), c.houses.string().c_str());
  md << buf;
  md << "| target | episodes | success | SPL |\n|---|---:|---:|---:|\n";
  for (int t = 0; t < kNumTargetTypes; ++t) {
    const TypeSummary& ts = s.per_type[t];
    std::snprintf(buf, sizeof buf, "| %s | %d | %.3f | %.3f |\n",
                  std::string(name_of(static_cast<RoomType>(t))).c_str(), ts.episodes, ts.success,
                  ts.spl);
    md << buf;
  }
  std::snprintf(buf, sizeof buf, "| **all** | %d | **%.3f** | **%.3f** |\n\n", s.episodes,
                s.success, s.spl);
  md << buf;
  md << "| outcome | episodes | share |\n|---|---:|---:|\n";
  for (int o = 0; o < kNumOutcomes; ++o) {
    std::snprintf(buf, sizeof buf, "| %s | %d | %.3f |\n",
                  std::string(name_of(static_cast<Outcome>(o))).c_str(), s.outcomes[o],
                  s.outcomes[o] / static_cast<double>(std::max(1, s.episodes)));
    md << buf;
  }
  return md.str();
}

// A finished episode's metrics from a previous run, if its completion mark is intact.
std::optional<std::string> finished_line(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / "metrics.json", ec)) return std::nullopt;
  try {
    const std::string text = read_file(dir / "metrics.json");
    metrics_from_json_line(text);
    return text.substr(0, text.find('\n'));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

std::string code_sha256() { return UNSCENE_CODE_SHA256; }

std::vector<int> share_out(const std::vector<Episode>& episodes, int parts) {
  std::map<std::string, size_t> house_order;  // scene id -> rank of its first appearance
  for (const Episode& e : episodes) house_order.emplace(e.scene_id, house_order.size());
  std::vector<size_t> order(episodes.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return house_order[episodes[a].scene_id] < house_order[episodes[b].scene_id];
  });
  std::vector<int> part(episodes.size(), 0);
  const size_t n = episodes.size();
  for (int p = 0; p < parts; ++p)
    for (size_t k = p * n / parts; k < (p + 1) * n / parts; ++k) part[order[k]] = p;
  return part;
}

std::vector<size_t> share_of(const std::vector<Episode>& episodes, int parts, int part) {
  const std::vector<int> owner = share_out(episodes, parts);
  std::vector<size_t> mine;
  for (size_t i = 0; i < episodes.size(); ++i)
    if (owner[i] == part) mine.push_back(i);
  return mine;
}

std::string sha256_hex(const std::string& bytes) {
  std::unique_ptr<AVSHA, void (*)(void*)> sha(av_sha_alloc(), av_free);
  if (!sha) throw Error("out of memory (SHA-256)");
  av_sha_init(sha.get(), 256);
  av_sha_update(sha.get(), reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  uint8_t digest[32];
  av_sha_final(sha.get(), digest);
  static const char* kHex = "0123456789abcdef";
  std::string hex;
  for (uint8_t b : digest) hex += {kHex[b >> 4], kHex[b & 15]};
  return hex;
}

EpisodeRecord run_episode(const House& house, const Episode& e, const AgentOptions& options,
                          uint64_t seed, Sensors* sensors, EpisodePublisher* publisher) {
  Env env(house, sensors);
  Observation obs = env.reset(e);
  auto agent = make_agent(options, env.ground_truth(), seed);
  EpisodeRecorder recorder(house, env);
  // An external agent that breaks the protocol ends its episode, not the run.
  std::optional<std::string> agent_error;
  try {
    agent->reset(obs);
    while (!env.done()) {
      const Action action = agent->act(obs);
      const AgentDebug debug = agent->debug();  // what the agent believed when it acted
      obs = env.step(action);
      recorder.record(debug);
      if (publisher) publisher->publish(recorder.so_far());
    }
  } catch (const AgentError& e) {
    agent_error = "at step " + std::to_string(env.trajectory().size() - 1) + ": " + e.what();
  }
  return recorder.finish(agent_error);
}

std::string resolve_renderer(const std::string& renderer, const AgentOptions& agent) {
  if (renderer != "auto" && renderer != "none" && renderer != "gl" && renderer != "embree")
    throw UsageError("--renderer must be auto, none, gl or embree, not '" + renderer + "'");
  const bool sees = agent_needs_images(agent);
  if (renderer == "auto") return sees ? "gl" : "none";
  if (renderer == "none" && sees)
    throw UsageError("--agent " + agent.preset + (agent.nav == "planner" ? " --nav planner" : "") +
                     " sees images: use --renderer gl or embree");
  return renderer;
}

void check_run_options(const RunConfig& c) {
  if (c.threads < 1 || c.threads > kMaxThreads)
    throw UsageError("--threads must lie in [1, " + std::to_string(kMaxThreads) + "], not " +
                     std::to_string(c.threads));
  if (c.max_episodes == 0 || c.max_episodes < -1)
    throw UsageError("--max-episodes must be at least 1, not " + std::to_string(c.max_episodes));
  const std::string renderer = resolve_renderer(c.renderer, c.agent);
  if (renderer != "none") {
    CameraSettings camera;
    camera.width = camera.height = c.resolution;
    check_camera(camera);
  }
  if (c.shard_count < 1 || c.shard_index < 0 || c.shard_index >= c.shard_count)
    throw UsageError("--shard must be I/N with 0 <= I < N, not " + std::to_string(c.shard_index) +
                     "/" + std::to_string(c.shard_count));
  if (c.video_options.frames && !c.video) throw UsageError("--frames needs --video");
  if (c.video) check_video_options(c.video_options);
}

std::string RunBinding::key() const {
  std::string text;
  for (const auto& [field, value] : fields) text += field + "=" + value + "\n";
  return sha256_hex(text).substr(0, 12);
}

RunBinding bind_run(const RunConfig& config) {
  check_run_options(config);
  check_agent_options(config.agent);
  const HouseSet houses(config.houses);
  const std::vector<Episode> episodes = load_episodes(config.episodes);
  return make_binding(config, resolve_renderer(config.renderer, config.agent), episodes, houses);
}

RunSummary run_episodes(const RunConfig& config) {
  // Every option, input and the directory are checked before anything is written.
  check_run_options(config);
  check_agent_options(config.agent);
  const MpiWorld& world = MpiWorld::get();
  if (world.size() > 1 && config.shard_count > 1)
    throw UsageError(
        "--shard is for schedulers without MPI: under mpirun the ranks share out "
        "the episodes themselves");
  RunConfig c = config;
  c.renderer = resolve_renderer(config.renderer, config.agent);
  const HouseSet houses(c.houses);
  std::vector<Episode> episodes = load_episodes(c.episodes);
  const RunBinding binding = make_binding(c, c.renderer, episodes, houses);
  if (c.max_episodes >= 0 && static_cast<int>(episodes.size()) > c.max_episodes)
    episodes.resize(c.max_episodes);
  if (episodes.empty()) throw Error(c.episodes.string() + ": no episodes to run");
  check_episodes_against_houses(episodes, houses, c.episodes.string());
  if (c.shard_count > 1) {
    std::vector<Episode> shard;
    for (size_t i : share_of(episodes, c.shard_count, c.shard_index)) shard.push_back(episodes[i]);
    if (shard.empty())
      throw Error(c.episodes.string() + ": no episodes for --shard " +
                  std::to_string(c.shard_index) + "/" + std::to_string(c.shard_count) + " (" +
                  std::to_string(episodes.size()) + " in all)");
    episodes = std::move(shard);
  }
  check_out_location(c);

  // Rank 0 alone chooses the directory and prepares it; the other ranks learn where it is.
  Target target = Target::fresh;
  fs::path work;
  std::exception_ptr unprepared;
  if (world.root()) {
    try {
      target = choose_target(c, binding);
      remove_dead_siblings(c.out);
      // A replacement is written beside the old run and moved into place when complete.
      work = target == Target::replace ? run_sibling(c.out, "new") : c.out;
      if (target == Target::replace) remove_tree(work);  // left by a killed run of this pid
      make_directories(work / "episodes");
      // Before any rank writes: those of dead processes only, never a live one's.
      if (target == Target::resume) {
        remove_dead_temporaries(work);
        remove_dead_recordings(work);  // the episodes they were recording run again
      }
    } catch (...) {
      unprepared = std::current_exception();
    }
  }
  if (world.size() > 1) {
    const std::string where = world.broadcast(
        unprepared ? std::string()
                   : std::to_string(static_cast<int>(target)) + "\n" + work.string());
    if (where.empty() && !unprepared) throw FailedOnAnotherRank();
    if (!where.empty()) {
      target = static_cast<Target>(where[0] - '0');
      work = where.substr(2);
    }
  }
  if (unprepared) std::rethrow_exception(unprepared);

  const auto started = std::chrono::steady_clock::now();
  const PresetModels models = preset_models(c.agent);
  json run = {
      {"format", kRunFormat},
      {"version", kRunVersion},
      {"command", c.command},
      {"config",
       {{"houses", fs::absolute(c.houses).string()},
        {"houses_given", c.houses.string()},
        {"episodes", c.episodes.string()},
        {"agent", c.agent.preset},
        {"nav", c.agent.nav},
        {"models", {{"mapper", models.mapper}, {"point", models.point}, {"policy", models.policy}}},
        {"renderer", c.renderer},
        {"resolution", c.resolution},
        {"max_episodes", c.max_episodes},
        {"threads", c.threads},
        {"ranks", world.size()},
        {"shard", {{"index", c.shard_index}, {"count", c.shard_count}}},
        {"resume", c.resume}}},
      {"binding", binding_json(binding)},
      {"versions", {{"unscene", "0.1.0"}, {"house_plan", kHousePlanVersion}}},
      {"seeds", {{"run", std::to_string(c.seed)}}},
      {"episodes_total", static_cast<int>(episodes.size())},
      {"status", "running"}};
  try {
    if (world.root()) write_file_atomic(work / "run.json", run.dump(2) + "\n");
    return run_into(c, work, target, episodes, houses, run, started);
  } catch (const FailedOnAnotherRank&) {
    throw;  // that rank reports it
  } catch (const std::exception& e) {
    if (!world.root()) throw;
    if (work != c.out) {
      std::error_code ec;
      fs::remove_all(work, ec);  // the old run stays as it was
    } else {
      const std::string what = e.what();
      run["status"] = "failed";
      run["error"] = what.substr(0, what.find('\n'));
      try {
        write_file_atomic(work / "run.json", run.dump(2) + "\n");
      } catch (const std::exception&) {
        // The first error is the one to report.
      }
    }
    throw;
  }
}

namespace {

// An episode's metrics line from its completion mark under the run `dir`; throws Error naming
// the episode's directory when it has none.
std::string completion_line(const fs::path& dir, const Episode& e) {
  const fs::path episode_dir = dir / "episodes" / e.episode_id;
  auto line = finished_line(episode_dir);
  if (!line) throw Error(episode_dir.string() + ": no completion mark (metrics.json)");
  return std::move(*line);
}

}  // namespace

RunSummary write_run_summaries(const RunConfig& c, const fs::path& dir,
                               const std::vector<Episode>& episodes,
                               const std::vector<std::string>& lines) {
  std::string jsonl;
  std::vector<EpisodeMetrics> metrics;
  for (const std::string& line : lines) {
    jsonl += line + "\n";
    metrics.push_back(metrics_from_json_line(line));
  }
  write_file_atomic(dir / "metrics.jsonl", jsonl);
  const RunSummary summary = summarise(episodes, metrics);
  write_file_atomic(dir / "summary.json", summary_json(summary, c).dump(2) + "\n");
  write_file_atomic(dir / "summary.md", summary_markdown(summary, c));
  return summary;
}

namespace {

RunSummary run_into(const RunConfig& c, const fs::path& work, Target target,
                    const std::vector<Episode>& episodes, const HouseSet& houses, json& run,
                    std::chrono::steady_clock::time_point started) {
  const MpiWorld& world = MpiWorld::get();
  std::vector<std::string> lines(episodes.size());
  // Resumed or run by this process; one byte each, since worker threads write them.
  std::vector<char> done(episodes.size(), 0);
  int resumed = 0;
  if (target == Target::resume)
    for (size_t i = 0; i < episodes.size(); ++i)
      if (auto line = finished_line(work / "episodes" / episodes[i].episode_id)) {
        lines[i] = *line;
        done[i] = true;
        ++resumed;
      }
  // The episodes left are shared out among the ranks, so every rank must have read the
  // completion marks before any rank writes one.
  std::vector<size_t> left;
  std::vector<Episode> left_episodes;
  for (size_t i = 0; i < episodes.size(); ++i)
    if (!done[i]) left.push_back(i), left_episodes.push_back(episodes[i]);
  std::vector<size_t> mine;
  for (size_t k : share_of(left_episodes, world.size(), world.rank())) mine.push_back(left[k]);
  world.all(true);

  Progress progress("run " + c.agent.preset, static_cast<long>(episodes.size()),
                    c.progress && world.root());
  if (resumed) progress.advance(resumed);
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    try {
      while (true) {
        const size_t k = next++;
        if (k >= mine.size()) return;
        const size_t i = mine[k];
        const Episode& e = episodes[i];
        const House& house = houses.get(e.scene_id);
        std::unique_ptr<RendererSensors> sensors;
        if (c.renderer != "none") {
          CameraSettings camera;
          camera.width = camera.height = c.resolution;
          sensors =
              std::make_unique<RendererSensors>(make_renderer(c.renderer, house.scene, camera));
        }
        const std::string renderer = c.renderer == "none" ? "gl" : c.renderer;
        EpisodePublisher publisher(work, e, renderer, c.publish_interval_s);
        EpisodeRecord record = run_episode(house, e, c.agent, episode_seed(c.seed, e.episode_id),
                                           sensors.get(), &publisher);
        record.renderer = renderer;
        const fs::path dir = work / "episodes" / e.episode_id;
        lines[i] = metrics_to_json_line(e.episode_id, e.scene_id, e.target, record.metrics);
        publisher.save(std::move(record), dir, lines[i]);
        if (c.video) render_episode(work, e.episode_id, c.video_options, &house);
        write_file_atomic(dir / "metrics.json", lines[i] + "\n");
        done[i] = true;
        progress.advance(world.size());  // the others keep about the same pace
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = mine.size();
    }
  };
  std::vector<std::thread> pool;
  const int threads = std::min<int>(c.threads, static_cast<int>(mine.size()));
  try {
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  } catch (const std::system_error& e) {
    // The threads already started stop at their next episode; joined, not abandoned.
    next = mine.size();
    for (auto& t : pool) t.join();
    if (!failure)
      failure = std::make_exception_ptr(
          Error("cannot start " + std::to_string(threads) + " threads: " + e.what()));
  }
  for (auto& t : pool) t.join();
  const bool every_rank_ran = world.all(!failure);
  if (failure) std::rethrow_exception(failure);
  if (!every_rank_ran) throw FailedOnAnotherRank();

  // Rank 0 writes the files that cover every episode, the others' from their completion
  // marks, and moves the run into place; the other ranks wait for it.
  RunSummary summary;
  std::exception_ptr unwritten;
  if (world.root()) {
    try {
      progress.finish();
      for (size_t i = 0; i < episodes.size(); ++i)
        if (!done[i]) lines[i] = completion_line(work, episodes[i]);
      summary = write_run_summaries(c, work, episodes, lines);
      // Every rank's episodes have ended: none is being recorded.
      std::error_code ec;
      fs::remove_all(work / kRecordingDir, ec);
      if (ec) throw Error((work / kRecordingDir).string() + ": cannot remove: " + ec.message());
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      run["status"] = "complete";
      run["timing"] = {{"wall_seconds", wall},
                       {"episodes_run", static_cast<int>(episodes.size()) - resumed},
                       {"episodes_resumed", resumed},
                       {"episodes_per_second", (episodes.size() - resumed) / std::max(wall, 1e-9)}};
      write_file_atomic(work / "run.json", run.dump(2) + "\n");
      if (work != c.out) replace_run_directory(work, c.out);
    } catch (...) {
      unwritten = std::current_exception();
    }
  }
  const bool written = world.all(!unwritten);
  if (unwritten) std::rethrow_exception(unwritten);
  if (!written) throw FailedOnAnotherRank();
  return summary;  // rank 0's; the other ranks' is empty
}

}  // namespace

}  // namespace unscene

namespace unscene {

RunSummary merge_runs(const std::vector<fs::path>& shard_dirs, const fs::path& out) {
  if (shard_dirs.empty()) throw UsageError("merge needs the run directories of the shards");
  struct Shard {
    fs::path dir;
    json run;
    int index = 0, count = 1;
  };
  RunBinding binding;  // the first shard's, without the shard: every shard must hold it
  std::vector<Shard> shards;
  for (const fs::path& dir : shard_dirs) {
    const fs::path path = dir / "run.json";
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      throw Error(dir.string() + ": not a run directory (no run.json)");
    const std::string text = read_file(path);
    const RunFile file = parse_run_file(text, path.string());
    if (!file.binding) throw Error(path.string() + ": no configuration binding (an older run)");
    if (file.status != "complete")
      throw Error(path.string() + ": the shard is " + file.status +
                  ", not complete (finish it with --resume)");
    Shard shard{dir, json::parse(text), 0, 1};
    std::string at;
    for (const auto& [field, value] : *file.binding)
      if (field == "shard")
        at = value;
      else if (shards.empty())
        binding.fields.emplace_back(field, value);
    const size_t slash = at.find('/');
    if (at.empty() || slash == std::string::npos)
      throw Error(dir.string() + ": not a shard (run without --shard I/N)");
    shard.index = std::stoi(at.substr(0, slash));
    shard.count = std::stoi(at.substr(slash + 1));
    shards.push_back(std::move(shard));
  }
  // One configuration, every shard once.
  const Shard& first = shards.front();
  for (const Shard& s : shards) {
    if (const auto difference = binding_difference(s.dir / "run.json", binding))
      throw Error(s.dir.string() + ": a shard of another configuration than " + first.dir.string() +
                  ": " + *difference);
    if (s.count != first.count)
      throw Error(s.dir.string() + ": shard " + std::to_string(s.index) + "/" +
                  std::to_string(s.count) + " of another split than " + first.dir.string() + " (" +
                  std::to_string(first.index) + "/" + std::to_string(first.count) + ")");
  }
  std::vector<const Shard*> by_index(first.count, nullptr);
  for (const Shard& s : shards) {
    const Shard*& slot = by_index.at(s.index);
    if (slot)
      throw Error(slot->dir.string() + " and " + s.dir.string() + " are both shard " +
                  std::to_string(s.index) + "/" + std::to_string(s.count));
    slot = &s;
  }
  for (int i = 0; i < first.count; ++i)
    if (!by_index[i])
      throw Error("shard " + std::to_string(i) + "/" + std::to_string(first.count) +
                  " is missing (given " + std::to_string(shards.size()) + " of " +
                  std::to_string(first.count) + ")");

  // The episodes, from the file the shards ran, unchanged since.
  const json& config = first.run["config"];
  const fs::path episodes_file = config.value("episodes", "");
  const auto bound =
      std::find_if(binding.fields.begin(), binding.fields.end(),
                   [](const auto& field) { return field.first == "episodes_sha256"; });
  if (bound == binding.fields.end() || sha256_hex(read_file(episodes_file)) != bound->second)
    throw Error(episodes_file.string() +
                ": changed since the shards ran (its SHA-256 is not "
                "the one they were bound to)");
  std::vector<Episode> episodes = load_episodes(episodes_file);
  const int max_episodes = config.value("max_episodes", -1);
  if (max_episodes >= 0 && static_cast<int>(episodes.size()) > max_episodes)
    episodes.resize(max_episodes);
  const std::vector<int> part = share_out(episodes, first.count);
  std::map<std::string, int> owner;  // episode id -> the shard that must hold it
  for (size_t i = 0; i < episodes.size(); ++i) owner[episodes[i].episode_id] = part[i];
  for (const Shard& s : shards) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(s.dir / "episodes", ec)) {
      const std::string id = entry.path().filename().string();
      const auto it = owner.find(id);
      if (it == owner.end())
        throw Error(entry.path().string() + ": not an episode of " + episodes_file.string());
      if (it->second != s.index)
        throw Error("episode " + id + " is in both " + s.dir.string() + " and " +
                    by_index[it->second]->dir.string() + " (shards overlap)");
    }
    if (ec) throw Error((s.dir / "episodes").string() + ": cannot list: " + ec.message());
  }
  std::vector<std::string> lines;
  for (size_t i = 0; i < episodes.size(); ++i)
    lines.push_back(completion_line(by_index[part[i]]->dir, episodes[i]));

  // Written beside `out` and moved into place whole.
  std::error_code ec;
  if (fs::exists(out, ec) && !(fs::is_directory(out, ec) && fs::is_empty(out, ec)))
    throw Error(out.string() + ": exists and is not empty; choose another --out");
  for (const Shard& s : shards)
    if (within(out, s.dir) || within(s.dir, out))
      throw Error("--out " + out.string() + " and the shard " + s.dir.string() + " overlap");
  const fs::path work = run_sibling(out, "new");
  remove_tree(work);
  try {
    make_directories(work / "episodes");
    for (size_t i = 0; i < episodes.size(); ++i) {
      const fs::path from = by_index[part[i]]->dir / "episodes" / episodes[i].episode_id;
      fs::copy(from, work / "episodes" / episodes[i].episode_id, fs::copy_options::recursive, ec);
      if (ec) throw Error(from.string() + ": cannot copy: " + ec.message());
    }
    RunConfig c;
    c.agent.preset = config.value("agent", "");
    c.agent.nav = config.value("nav", "");
    c.episodes = episodes_file;
    c.houses = config.value("houses_given", config.value("houses", ""));
    const RunSummary summary = write_run_summaries(c, work, episodes, lines);

    json run = first.run;
    json binding = json::object();
    for (const auto& [field, value] : run["binding"].items())
      if (field != "shard") binding[field] = value;
    run["binding"] = binding;
    run["config"]["shard"] = {{"index", 0}, {"count", 1}};
    double wall = 0;
    int ran = 0, resumed = 0;
    json merged_from = json::array();
    for (const Shard* s : by_index) {
      merged_from.push_back(fs::absolute(s->dir).string());
      const json timing = s->run.value("timing", json::object());
      wall += timing.value("wall_seconds", 0.0);
      ran += timing.value("episodes_run", 0);
      resumed += timing.value("episodes_resumed", 0);
    }
    run["merged_from"] = merged_from;
    run["timing"] = {{"wall_seconds", wall},  // the shards' time added up, not the wall clock
                     {"episodes_run", ran},
                     {"episodes_resumed", resumed},
                     {"episodes_per_second", ran / std::max(wall, 1e-9)}};
    write_file_atomic(work / "run.json", run.dump(2) + "\n");
    if (fs::exists(out, ec)) fs::remove(out, ec);  // empty
    fs::rename(work, out, ec);
    if (ec) throw Error(out.string() + ": cannot move the merged run into place: " + ec.message());
    return summary;
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(work, ignored);
    throw;
  }
}

namespace {

RunFile run_file(const std::filesystem::path& run_dir) {
  const std::filesystem::path path = run_dir / "run.json";
  if (!std::filesystem::is_regular_file(path))
    throw Error(run_dir.string() + ": not a run directory (no run.json)");
  return parse_run_file(read_file(path), path.string());
}

std::string config_string(const std::filesystem::path& run_dir,
                          std::optional<std::string> RunFile::*field, const char* name) {
  const RunFile run = run_file(run_dir);
  if (!(run.*field)) throw Error((run_dir / "run.json").string() + ": no config." + name);
  return *(run.*field);
}

}  // namespace

std::string run_houses_dir(const std::filesystem::path& run_dir) {
  return config_string(run_dir, &RunFile::houses, "houses");
}

std::string run_preset(const std::filesystem::path& run_dir) {
  return config_string(run_dir, &RunFile::agent, "agent");
}

EpisodeRecord load_run_record(const std::filesystem::path& run_dir, const std::string& episode_id) {
  run_file(run_dir);
  const std::filesystem::path episodes = run_dir / "episodes";
  if (!episode_id.empty() && episode_id.find('/') == std::string::npos &&
      std::filesystem::is_regular_file(episodes / episode_id / "episode.json"))
    return load_record(episodes / episode_id);
  std::vector<std::string> ids;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(episodes, ec))
    if (std::filesystem::is_regular_file(entry.path() / "episode.json"))
      ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;  // numeric ids in order
  });
  std::string some;
  for (size_t i = 0; i < std::min<size_t>(ids.size(), 5); ++i) some += (i ? ", " : "") + ids[i];
  if (ids.size() > 5) some += ", ...";
  throw Error(run_dir.string() + ": no episode '" + episode_id + "' (the run has " +
              std::to_string(ids.size()) + (ids.empty() ? "" : ": " + some) + ")");
}

}  // namespace unscene
