#include "agent/presets.h"

#include <algorithm>

#include "agent/geodesic_follower.h"
#include "agent/random_agent.h"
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
    const Action a = follower_.next(truth_.pose(), truth_.aim_position());
    // Arrived at the aim point without entering the region cannot happen (the aim lies
    // inside it); a STOP from the follower is honoured all the same.
    return a;
  }
  AgentDebug debug() const override {
    AgentDebug d;
    d.predicted_point = truth_.aim_position();
    return d;
  }

 private:
  const GroundTruth& truth_;
  GeodesicFollower follower_;
};

// A point-goal navigator given a point; the oracle navigator uses the navmesh.
class PointNavAgent : public Agent {
 public:
  PointNavAgent(const GroundTruth& truth, Vec3 point)
      : truth_(truth), follower_(truth), point_(point) {}
  void reset(const Observation&) override { follower_.reset(); }
  Action act(const Observation&) override { return follower_.next(truth_.pose(), point_); }
  AgentDebug debug() const override {
    AgentDebug d;
    d.predicted_point = point_;
    return d;
  }

 private:
  const GroundTruth& truth_;
  GeodesicFollower follower_;
  Vec3 point_;
};

}  // namespace

std::vector<std::string> preset_names() { return {"random", "shortest-path", "gtpoint+pointnav"}; }

void check_agent_options(const AgentOptions& o) {
  const auto names = preset_names();
  if (std::find(names.begin(), names.end(), o.preset) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw UsageError("unknown agent preset '" + o.preset + "' (known: " + list + ")");
  }
  if (o.nav != "oracle" && o.nav != "planner" && o.nav != "policy")
    throw UsageError("--nav must be planner, policy or oracle, not '" + o.nav + "'");
  if (o.preset == "gtpoint+pointnav" && o.nav != "oracle")
    throw Error("--nav " + o.nav + " is not available yet: only the oracle point navigator exists");
}

std::unique_ptr<Agent> make_agent(const AgentOptions& o, const GroundTruth& truth,
                                  uint64_t episode_seed) {
  check_agent_options(o);
  if (o.preset == "random") return std::make_unique<RandomAgent>(episode_seed);
  if (o.preset == "shortest-path") return std::make_unique<ShortestPathAgent>(truth);
  return std::make_unique<PointNavAgent>(truth, truth.aim_position());
}

}  // namespace unscene
