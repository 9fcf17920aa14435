// Agent presets: the rows of the paper's Table 1 that exist so far.
//  - random: the paper's random baseline (uniform actions, STOP after 60).
//  - shortest-path: the oracle geodesic follower towards the aim point, calling STOP as
//    soon as it stands inside the target region (it knows the room).
//  - gtpoint+pointnav: the ground-truth point (the episode's aim point) handed to a point
//    navigator, which stops within its goal radius of it; `nav` picks the navigator.
//    Only the oracle navigator exists yet (the classical planner and the learned policy
//    arrive with the paper's agent).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "sim/ground_truth.h"

namespace unscene {

struct AgentOptions {
  std::string preset;
  std::string nav = "oracle";
};

std::vector<std::string> preset_names();
// Throws Error for an unknown preset or navigator, before any episode runs.
void check_agent_options(const AgentOptions& options);
// One agent for one episode. `truth` is passed to oracle presets only.
std::unique_ptr<Agent> make_agent(const AgentOptions& options, const GroundTruth& truth,
                                  uint64_t episode_seed);

}  // namespace unscene
