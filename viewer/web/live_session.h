// Live episodes (`unscene view --live`): an agent stepped from the browser one action at a
// time, the keyboard taking over and handing back, and one component of the agent's stack
// swapped mid-episode. No HTTP here: the web server (viewer/web/web_server.cpp) maps its
// /api/live/ routes onto LiveSessions, and tests drive it directly.
//
// A session plays episodes of one episodes file, one at a time, and records them as an
// ordinary run directory (RunRecorder: every file written to a temporary name and renamed,
// an episode's files when it ends), so `unscene render`, compare and the viewer's pages read
// it like any other run. Every step is one agent decision: the agent sees every observation
// and proposes an action; the action taken is its own ("agent") or the keyboard's, recorded
// as the step's scalar `keyboard` (1 for the keyboard). A swap makes a new agent of the
// changed stack and replays the episode's actions into it on a second Env, so that it has
// seen what the old one saw (its mapper's memory, its planner's grid), then hands it the
// episode; the step's scalar `stack` counts the swaps, and the session lists them as events.
//
// Sessions are bounded in number, closed after an idle time (their run completed; a later
// request is told so), and serialised: one request at a time per session, each answered
// with the step it leaves the session at, and a request may name the step it expects
// (`expect`), so that two clients of one session never act on a state they have not seen.
// A fork, instead of a swap, keeps the session and makes a second one from its step with the
// component changed, so that the two continuations can be compared on one map.
#pragma once

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "agent/presets.h"
#include "sim/episode.h"
#include "sim/error.h"
#include "sim/house.h"

namespace unscene {

struct LiveOptions {
  std::filesystem::path houses;
  std::filesystem::path episodes;
  std::filesystem::path out;        // each session's run directory is made in it
  std::vector<std::string> agents;  // the presets offered; the first is the default
  std::string nav = "planner";      // the point navigator new sessions start with
  std::string models_dir;           // the shipped weights unless set
  int resolution = 256;             // of the agent's sensors
  int max_sessions = 4;             // open at once
  double idle_timeout_s = 900;      // a session untouched this long is closed
  bool reaper = true;               // a thread closing idle sessions; else call reap()
};

// A refused request: an HTTP status (400 bad input, 404 no such session or episode, 409 a
// step other than the one expected or an episode still open, 410 a session closed, 503 too
// many sessions) and a one-line message.
class LiveError : public Error {
 public:
  LiveError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

// One swappable part of a session's stack: its name, its value and the values it may take.
struct LiveComponent {
  std::string name;  // mapper, point or nav
  std::string value;
  std::vector<std::string> options;
};
// The swappable components of a stack (preset and navigator): for the RoomNav presets the
// mapper (mapgen, mapgen-cnn, mapgen-nomaps, gtmaps, anticipation, none; each with the point
// predictor trained on its maps), the point (pointpred, or gtpoint: the ground-truth point)
// and the navigator (planner, oracle); none for the other presets.
std::vector<LiveComponent> live_components(const AgentOptions& stack);
// The stack with one component swapped; `before` is the stack's preset before its point was
// swapped to gtpoint (so that swapping back restores its mapper), or empty. Throws LiveError
// 400 for an unknown component or value, naming the ones there are.
AgentOptions swap_component(const AgentOptions& stack, const std::string& component,
                            const std::string& value, const std::string& before = {});

class LiveSessions {
 public:
  // Loads the episodes file; throws Error when it, the houses or the presets are unusable.
  explicit LiveSessions(LiveOptions options);
  ~LiveSessions();
  LiveSessions(const LiveSessions&) = delete;
  LiveSessions& operator=(const LiveSessions&) = delete;

  // Called with each new session's run directory (run.json written); returns the index the
  // web server serves it under, shown in the session's state as `run`.
  std::function<std::optional<size_t>(const std::filesystem::path&)> on_new_run;

  // Every answer is a JSON object of one line. The session's state (`state`) holds: session,
  // run, dir, episode_id, scene_id, target_room_type, geodesic_distance, t (the actions
  // taken), frames, done, position, yaw_deg, distance_to_target, collided, stack {preset,
  // nav}, components, last {action, by}, events [{t, text}], metrics (once done),
  // episodes_recorded, idle_timeout_s.

  // The episodes of the file, the houses (`houses`: their ids), the presets offered and the
  // limits.
  std::string catalogue() const;
  // A house of --houses to make an episode in by a click: scene_id, the target types it has
  // (`targets`), and the grid of its map (`grid {origin_x, origin_z, metres_per_cell, rows,
  // cols}`, one pixel of house_map_png a cell, rows along +z). 404 for another id.
  std::string house(const std::string& house_id);
  // The house's top-down map as PNG: rooms in their floor colours, obstacles darker.
  std::string house_map_png(const std::string& house_id);
  // The open sessions: session, run (on_new_run's index), episode_id, t, idle_s.
  std::string list();
  // A new session on an episode of the file, with a preset (empty: the first offered) and a
  // navigator (empty: the options').
  std::string create(const std::string& episode_id, const std::string& preset = {},
                     const std::string& nav = {});
  // A new session on an episode made from a click on a house's map (make_episode,
  // sim/episode_generator.h): the start at (x, z), heading yaw_deg (0 faces -z, 90 faces -x),
  // and the target type. Refused with 400 naming the rule when the episode breaks one (the
  // start off the navmesh, a target type the house lacks, ...). Its episode id is click-N.
  std::string create_at(const std::string& house_id, double x, double z, double yaw_deg,
                        const std::string& target, const std::string& preset = {},
                        const std::string& nav = {});
  std::string state(const std::string& session);
  // One step: `action` is agent (the agent's own choice) or forward, left, right, stop (or
  // their MOVE_FORWARD, TURN_LEFT, TURN_RIGHT, STOP names). `expect`: the step the client
  // believes the session is at; another is refused with 409.
  std::string step(const std::string& session, const std::string& action,
                   std::optional<int> expect = std::nullopt);
  std::string swap(const std::string& session, const std::string& component,
                   const std::string& value, std::optional<int> expect = std::nullopt);
  // A new session (its own run) on the same episode with one component swapped: the new stack
  // from the start, walked through this session's actions (each such step recorded with the
  // scalar `replayed`), then on its own from the same step. Both sessions list the fork; once
  // both episodes have ended, the compare page shows the two paths on one map. Answers the
  // new session's state.
  std::string fork(const std::string& session, const std::string& component,
                   const std::string& value, std::optional<int> expect = std::nullopt);
  // The next episode, once the one before has ended.
  std::string next_episode(const std::string& session, const std::string& episode_id);
  // Closes the session: its run directory is completed (an episode not ended is not kept).
  std::string close(const std::string& session);
  // Frame N of the session's episode as PNG (the composer's, at the default scale); the
  // latest step when `frame` is empty.
  std::string frame_png(const std::string& session, std::optional<int> frame = std::nullopt);

  // Closes the sessions idle longer than the options allow; returns how many.
  int reap();
  int open_sessions();

  struct Session;  // one session's state (live_session.cpp)

 private:
  std::shared_ptr<Session> find(const std::string& session);
  // A new session on an episode: the stack checked, the session registered and started.
  std::string open_session(const Episode& e, const std::string& preset, const std::string& nav);
  const House& house_of(const std::string& house_id);
  // A new session in the map (the bound checked), busy until its maker clears it.
  std::shared_ptr<Session> register_session();
  void unregister(Session& s);
  // Sensors, Env, agent and recorder of a registered session on an episode; under its lock.
  void start_session(Session& s, const Episode& e, const AgentOptions& stack);
  // One action taken: the Env's step, the record's, the agent's next proposal, the episode's
  // end. `replayed`: a forked session's walk through its parent's actions.
  void take(Session& s, Action action, bool by_agent, bool replayed = false);
  std::string state_of(Session& s);
  void close_session(Session& s, const std::string& why);

  LiveOptions options_;
  std::vector<Episode> episodes_;
  HouseSet houses_;
  std::mutex mutex_;  // sessions_, closed_, next_number_
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::map<std::string, std::string> closed_;  // session -> why, for the clear error afterwards
  int next_number_ = 1;
  int next_click_ = 1;  // click-N, the episodes made by a click
  bool stopping_ = false;
  std::condition_variable wake_;
  std::thread reaper_;
};

}  // namespace unscene
