// Agent presets: the rows of the paper's Table 1 (docs/paper.md).
//  - random: uniform actions, STOP after 60 (the paper's random baseline).
//  - shortest-path: the oracle geodesic follower towards the aim point, calling STOP as
//    soon as it stands inside the target region (it knows the room).
//  - gtpoint+pointnav: the ground-truth point (the episode's aim point) and a point
//    navigator (the paper's "GT point selection" oracle).
//  - pointpred+pointnav: the point predictor without maps (the paper's baseline).
//  - mapgen+pointpred+pointnav: the paper's model: the learned mapper's belief maps, the
//    point predictor on them, the point navigator.
//  - gtmaps+pointpred+pointnav: ground-truth maps for the point predictor (an oracle).
//  - mapgen-cnn+pointpred+pointnav, mapgen-nomaps+pointpred+pointnav: the paper's model
//    with the Table 2 mapper ablations in place of its mapper.
//  - anticipation+pointpred+pointnav: the project's own anticipation mapper
//    (agent/anticipation.h) and a point predictor trained on its own maps (recorded along
//    shortest paths by `train collect --mapper`). It searches: its point is predicted again
//    to the end of the episode, its planner keeps a goal that moved less than 1 m, and its
//    stops are checked against its maps and made 0.75 m inside the room they draw.
//  - mapgen+pointpred+pointnav+search, pointpred+pointnav+search: the paper's model and its
//    no-map baseline searching so (the latter without a stop check: it has no maps).
//  - gtmaps+pointpred+pointnav+search: the same search with ground-truth maps (an oracle),
//    whose stop checks are exact; its point predictor learns P_GT, the paper's label.
//  - exec:COMMAND: an agent in any language, a process speaking docs/agents.md's protocol
//    (agent/exec_agent.h).
//  - vanilla-policy, mapgen+policy, gtmaps+policy: the paper's room-navigation policies
//    (agent/policy.h): depth and the RGB view, depth and the anticipation mapper's belief
//    maps of the target type, depth and its ground-truth maps.
// `nav` picks the point navigator: planner (the classical depth planner, no ground truth;
// the default), policy (the learned PPO point-goal policy, policy-pointnav.pt) or oracle
// (the navmesh geodesic follower).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "agent/mapper.h"
#include "agent/room_nav_agent.h"
#include "sim/ground_truth.h"

namespace unscene {

struct AgentOptions {
  AgentOptions() = default;
  AgentOptions(std::string preset_name, std::string navigator)
      : preset(std::move(preset_name)), nav(std::move(navigator)) {}

  std::string preset;
  std::string nav = "planner";
  std::string models_dir;  // the shipped weights (assets/models) unless overridden
  std::string mapper;      // a mapper model file in place of the preset's
  std::string point;       // a point model file in place of the preset's
  std::string policy;      // a policy model file in place of the preset's (or --nav policy's)
  // Policies draw their action, seeded by the episode, as habitat-baselines evaluates; false:
  // they take the likeliest (`--policy-greedy`).
  bool policy_sample = true;
  double exec_timeout_s = 30;  // exec:COMMAND agents: the longest wait for one reply
};

std::vector<std::string> preset_names();
// The paper's name for a preset (its Table 1 row), or the preset itself if it has none.
std::string paper_label(const std::string& preset);
// The directory of the shipped weights: $UNSCENE_MODELS, else the source tree's assets/models.
std::string default_models_dir();
// The model files a preset loads (empty paths where it loads none).
struct PresetModels {
  std::string mapper;
  std::string point;
  std::string policy;
};
PresetModels preset_models(const AgentOptions& options);
// Throws Error for an unknown preset or navigator, or a model file that does not load,
// before any episode runs.
void check_agent_options(const AgentOptions& options);
// Whether the preset walks with a point navigator (so that `nav` matters).
bool preset_uses_navigator(const std::string& preset);
// Whether the agent reads the observations' images (learned models, the depth planner).
bool agent_needs_images(const AgentOptions& options);
// The mapper a model file holds: the anticipation mapper or the paper's learned mapper
// (whose first step's random input map `episode_seed` draws).
std::unique_ptr<Mapper> make_model_mapper(const std::string& path, uint64_t episode_seed);
// The points a point-predicting RoomNav preset (one with a navigator) gives along one
// episode, its navigator left out (`train policy --finetune-on`). `truth` is passed to its
// oracle parts only. Throws UsageError for another preset, Error for a model that does not
// load.
std::unique_ptr<PointTracker> make_point_tracker(const AgentOptions& options,
                                                 const GroundTruth& truth, uint64_t episode_seed);

// One agent for one episode. `truth` is passed to oracle presets and oracle navigators only.
std::unique_ptr<Agent> make_agent(const AgentOptions& options, const GroundTruth& truth,
                                  uint64_t episode_seed);

}  // namespace unscene
