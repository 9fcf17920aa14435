#include "agent/presets.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "agent/anticipation.h"
#include "agent/depth_planner.h"
#include "agent/exec_agent.h"
#include "agent/geodesic_follower.h"
#include "agent/learned.h"
#include "agent/oracle_navigator.h"
#include "agent/policy.h"
#include "agent/random_agent.h"
#include "agent/room_nav_agent.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/error.h"

namespace unscene {
namespace {

// Oracle: follows the geodesic to the aim point and stops on entering the target region.
class ShortestPathAgent : public Agent {
 public:
  explicit ShortestPathAgent(const GroundTruth& truth) : truth_(truth), follower_(truth) {}
  void reset(const Observation&) override { follower_.reset(); }
  Action act(const Observation&) override {
    if (truth_.in_target_region(truth_.pose().position)) return Action::stop;
    // The aim lies inside the region, so the follower's own STOP (on arriving) cannot
    // come first; it is honoured all the same.
    return follower_.next(truth_.pose(), truth_.aim_position());
  }
  AgentDebug debug() const override {
    AgentDebug d;
    d.predicted_point =
        EpisodeFrame(truth_.episode().start_pose()).from_world(truth_.aim_position());
    return d;
  }

 private:
  const GroundTruth& truth_;
  GeodesicFollower follower_;
};

struct PresetParts {
  std::string mapper;  // "", "gt" or a model file name
  std::string point;   // "gt" or a model file name
  PointSchedule schedule = {};
  StopCheck stop_check = {};
  DepthPlannerSettings planner = {};
};

// The anticipation agent keeps predicting its point to the end: its maps of rooms it has not
// seen are guesses that walking there corrects (the paper's K = 60 fixes the point while
// its mapper still knows little of the house). An agent stuck on one spot for 48 steps keeps
// its point for the next 30 (PointSchedule::hold_steps).
PointSchedule replan_to_the_end() {
  PointSchedule s{6, EnvSettings().max_steps};
  s.hold_steps = 30;
  return s;
}
// It also checks its stops against its maps (agent/room_nav_agent.h), and makes them 0.75 m
// inside the room its maps draw.
StopCheck checked_stops() {
  StopCheck check;
  check.enabled = true;
  check.inside_margin = 0.75;
  return check;
}
// Its planner takes a point moved by less than a metre for the same goal (the jitter of
// predicting again every 6 steps; depth_planner.h).
DepthPlannerSettings steady_goal() {
  DepthPlannerSettings s;
  s.same_goal = 1.0;
  return s;
}

// The parts of the RoomNav presets; model names are files in the models directory.
const std::vector<std::pair<std::string, PresetParts>>& room_nav_presets() {
  static const std::vector<std::pair<std::string, PresetParts>> presets = {
      {"gtpoint+pointnav", {"", "gt"}},
      {"pointpred+pointnav", {"", "point-nomaps.pt"}},
      {"mapgen+pointpred+pointnav", {"mapper-lstm.pt", "point-predmaps.pt"}},
      {"gtmaps+pointpred+pointnav", {"gt", "point-gtmaps.pt"}},
      {"mapgen-cnn+pointpred+pointnav", {"mapper-cnn.pt", "point-predmaps.pt"}},
      {"mapgen-nomaps+pointpred+pointnav", {"mapper-lstm-nomaps.pt", "point-predmaps.pt"}},
      {"anticipation+pointpred+pointnav",
       {"mapper-anticipation.pt", "point-anticipation.pt", replan_to_the_end(), checked_stops(),
        steady_goal()}},
      // The paper's model and its no-map baseline searching as the anticipation agent does
      // (beyond the paper); without maps there is no stop to check.
      {"mapgen+pointpred+pointnav+search",
       {"mapper-lstm.pt", "point-predmaps.pt", replan_to_the_end(), checked_stops(),
        steady_goal()}},
      {"pointpred+pointnav+search",
       {"", "point-nomaps.pt", replan_to_the_end(), {}, steady_goal()}},
      // The same search with ground-truth maps, which make its stop checks exact. Its point
      // predictor learns P_GT itself, the paper's label: the checked stops walk inside.
      {"gtmaps+pointpred+pointnav+search",
       {"gt", "point-gtmaps-goal.pt", replan_to_the_end(), checked_stops(), steady_goal()}},
  };
  return presets;
}

// The room-navigation policies (agent/policy.h): a policy model and the mapper, if any, whose
// maps it takes.
struct PolicyParts {
  std::string policy;
  std::string mapper;  // "", "gt" or a model file name
};
const std::vector<std::pair<std::string, PolicyParts>>& policy_presets() {
  static const std::vector<std::pair<std::string, PolicyParts>> presets = {
      {"vanilla-policy", {"policy-vanilla.pt", ""}},
      {"mapgen+policy", {"policy-mapgen.pt", "mapper-anticipation.pt"}},
      {"gtmaps+policy", {"policy-gtmaps.pt", "gt"}},
  };
  return presets;
}

const PolicyParts* policy_parts_of(const std::string& preset) {
  for (const auto& [name, parts] : policy_presets())
    if (name == preset) return &parts;
  return nullptr;
}

// The point-goal policy of `--nav policy`.
constexpr const char* kPointNavPolicy = "policy-pointnav.pt";

const PresetParts* parts_of(const std::string& preset) {
  for (const auto& [name, parts] : room_nav_presets())
    if (name == preset) return &parts;
  return nullptr;
}

std::string model_path(const AgentOptions& o, const std::string& name) {
  const std::string dir = o.models_dir.empty() ? default_models_dir() : o.models_dir;
  return dir + "/" + name;
}

void check_any_mapper(const std::string& path) {
  if (is_anticipation_model(path))
    check_anticipation_model(path);
  else
    check_model_file(path, "mapper");
}

// A preset's mapper: none, the ground truth's (`spec` "gt") or the model of `models`.
std::unique_ptr<Mapper> preset_mapper(const std::string& spec, const PresetModels& models,
                                      const GroundTruth& truth, uint64_t episode_seed) {
  if (spec == "gt") return std::make_unique<GroundTruthMapper>(truth);
  if (!models.mapper.empty()) return make_model_mapper(models.mapper, episode_seed);
  return nullptr;
}
// A RoomNav preset's point predictor.
std::unique_ptr<PointPredictor> preset_point_predictor(const PresetParts& parts,
                                                       const PresetModels& models,
                                                       const GroundTruth& truth) {
  if (parts.point == "gt") return std::make_unique<OraclePointPredictor>(truth);
  return std::make_unique<LearnedPointPredictor>(models.point);
}

}  // namespace

std::vector<std::string> preset_names() {
  std::vector<std::string> names = {"random", "shortest-path"};
  for (const auto& preset : room_nav_presets()) names.push_back(preset.first);
  for (const auto& preset : policy_presets()) names.push_back(preset.first);
  return names;
}

std::string default_models_dir() {
  if (const char* env = std::getenv("UNSCENE_MODELS"); env && *env) return env;
  return UNSCENE_SOURCE_DIR "/assets/models";
}

PresetModels preset_models(const AgentOptions& o) {
  PresetModels m;
  if (const PolicyParts* policy = policy_parts_of(o.preset)) {
    m.policy = o.policy.empty() ? model_path(o, policy->policy) : o.policy;
    if (!policy->mapper.empty() && policy->mapper != "gt")
      m.mapper = o.mapper.empty() ? model_path(o, policy->mapper) : o.mapper;
    return m;
  }
  const PresetParts* parts = parts_of(o.preset);
  if (!parts) return m;
  if (o.nav == "policy") m.policy = o.policy.empty() ? model_path(o, kPointNavPolicy) : o.policy;
  if (!parts->mapper.empty() && parts->mapper != "gt")
    m.mapper = o.mapper.empty() ? model_path(o, parts->mapper) : o.mapper;
  if (parts->point != "gt") m.point = o.point.empty() ? model_path(o, parts->point) : o.point;
  return m;
}

void check_agent_options(const AgentOptions& o) {
  if (o.preset.rfind(kExecPrefix, 0) == 0) {
    if (!is_exec_preset(o.preset))
      throw UsageError("--agent exec: needs a command, e.g. exec:\"python3 agent.py\"");
    if (!(o.exec_timeout_s > 0 && o.exec_timeout_s <= 3600))
      throw UsageError("--agent-timeout must lie in (0, 3600] seconds");
    return;
  }
  const auto names = preset_names();
  if (std::find(names.begin(), names.end(), o.preset) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw UsageError("unknown agent preset '" + o.preset + "' (known: " + list + ")");
  }
  if (o.nav != "oracle" && o.nav != "planner" && o.nav != "policy")
    throw UsageError("--nav must be planner, policy or oracle, not '" + o.nav + "'");
  const PresetModels models = preset_models(o);
  if (const PolicyParts* policy = policy_parts_of(o.preset)) {
    const PolicyInputs inputs = check_policy_model(models.policy, "roomnav");
    if (inputs.maps != !policy->mapper.empty())
      throw Error(models.policy + ": a policy " +
                  (inputs.maps ? "that takes maps" : "without maps") + ", but " + o.preset +
                  (inputs.maps ? " has no mapper" : " gives it maps"));
    if (!models.mapper.empty()) check_any_mapper(models.mapper);
    return;
  }
  if (!models.policy.empty()) check_policy_model(models.policy, "pointnav");
  if (!models.mapper.empty()) check_any_mapper(models.mapper);
  if (!models.point.empty()) {
    check_model_file(models.point, "point");
    const PresetParts& parts = *parts_of(o.preset);
    const bool has_maps = !parts.mapper.empty();
    if (point_model_uses_maps(models.point) != has_maps)
      throw Error(models.point + ": a point model " +
                  (has_maps ? "without maps, but " : "that needs maps, but ") + o.preset +
                  (has_maps ? " gives it maps" : " has no mapper"));
  }
}

bool preset_uses_navigator(const std::string& preset) { return parts_of(preset) != nullptr; }

bool agent_needs_images(const AgentOptions& o) {
  if (is_exec_preset(o.preset)) return true;  // it may look; it is sent what the sensors see
  if (policy_parts_of(o.preset)) return true;
  const PresetParts* parts = parts_of(o.preset);
  if (!parts) return false;
  const PresetModels models = preset_models(o);
  return o.nav != "oracle" || !models.mapper.empty() || !models.point.empty();
}

std::unique_ptr<Mapper> make_model_mapper(const std::string& path, uint64_t episode_seed) {
  if (is_anticipation_model(path)) return std::make_unique<AnticipationMapper>(path);
  return std::make_unique<LearnedMapper>(path, episode_seed);
}

std::unique_ptr<Agent> make_agent(const AgentOptions& o, const GroundTruth& truth,
                                  uint64_t episode_seed) {
  check_agent_options(o);
  if (o.preset == "random") return std::make_unique<RandomAgent>(episode_seed);
  if (o.preset == "shortest-path") return std::make_unique<ShortestPathAgent>(truth);
  if (is_exec_preset(o.preset))  // the episode's ids only: no ground truth leaves this process
    return std::make_unique<ExecAgent>(o.preset.substr(std::strlen(kExecPrefix)), o.exec_timeout_s,
                                       truth.episode().episode_id, truth.episode().scene_id);
  const PresetModels models = preset_models(o);
  if (const PolicyParts* policy = policy_parts_of(o.preset)) {
    return std::make_unique<PolicyAgent>(models.policy,
                                         preset_mapper(policy->mapper, models, truth, episode_seed),
                                         PolicyActing{o.policy_sample, episode_seed});
  }
  const PresetParts& parts = *parts_of(o.preset);
  std::unique_ptr<Mapper> mapper = preset_mapper(parts.mapper, models, truth, episode_seed);
  std::unique_ptr<PointPredictor> point = preset_point_predictor(parts, models, truth);
  std::unique_ptr<Navigator> nav;
  if (o.nav == "oracle")
    nav = std::make_unique<OracleNavigator>(truth);
  else if (o.nav == "policy")
    nav = std::make_unique<PolicyNavigator>(models.policy,
                                            PolicyActing{o.policy_sample, episode_seed});
  else
    nav = std::make_unique<DepthPlanner>(parts.planner);
  return std::make_unique<RoomNavAgent>(std::move(mapper), std::move(point), std::move(nav),
                                        parts.schedule, parts.stop_check);
}

std::unique_ptr<PointTracker> make_point_tracker(const AgentOptions& o, const GroundTruth& truth,
                                                 uint64_t episode_seed) {
  const PresetParts* parts = parts_of(o.preset);
  if (!parts)
    throw UsageError(o.preset + " predicts no point: a RoomNav preset with a navigator is needed");
  check_agent_options(o);
  const PresetModels models = preset_models(o);
  return std::make_unique<PointTracker>(preset_mapper(parts->mapper, models, truth, episode_seed),
                                        preset_point_predictor(*parts, models, truth),
                                        parts->schedule);
}

std::string paper_label(const std::string& preset) {
  static const std::vector<std::pair<std::string, std::string>> labels = {
      {"random", "Baseline: Random"},
      {"vanilla-policy", "Baseline: Vanilla Room Navigation Policy"},
      {"mapgen+policy", "Baseline: Map Generation + Room Navigation Policy"},
      {"gtmaps+policy", "Oracle: GT Maps + Room Navigation Policy"},
      {"pointpred+pointnav", "Baseline: Point prediction + PointNav"},
      {"mapgen+pointpred+pointnav", "Ours: Map generation + Point prediction + PointNav"},
      {"mapgen-cnn+pointpred+pointnav", "Ablation: CNN mapper + Point prediction + PointNav"},
      {"mapgen-nomaps+pointpred+pointnav",
       "Ablation: LSTM (no maps) mapper + Point prediction + PointNav"},
      {"gtmaps+pointpred+pointnav", "Oracle: GT maps + Point prediction + PointNav"},
      {"gtpoint+pointnav", "Oracle: GT point selection + PointNav"},
      {"anticipation+pointpred+pointnav",
       "Ours (beyond the paper): Anticipation mapper + Point prediction + PointNav"},
      {"mapgen+pointpred+pointnav+search",
       "Ours, searching (beyond the paper): Map generation + Point prediction + PointNav"},
      {"pointpred+pointnav+search",
       "Baseline, searching (beyond the paper): Point prediction + PointNav"},
      {"gtmaps+pointpred+pointnav+search",
       "Oracle, searching (beyond the paper): GT maps + Point prediction + PointNav"},
      {"shortest-path", "Oracle: shortest path"}};
  for (const auto& [name, label] : labels)
    if (name == preset) return label;
  return preset;
}

}  // namespace unscene
