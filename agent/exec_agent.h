// An agent in any language: `--agent exec:COMMAND` starts COMMAND (through /bin/sh) and speaks
// the protocol of docs/agents.md over its stdin and stdout. Each message to the agent is one
// JSON line, with the observation's images as raw bytes after it. Each reply is one JSON line
// with the action and, optionally, the debug fields a built-in agent records (predicted point,
// waypoint, plan). One process serves every episode a worker thread runs, and a process that
// failed is started again for the next episode. A reply that is late, not JSON, or names
// an unknown action throws AgentError, as does an agent that exits. The run driver then ends
// the episode as `agent_error` and goes on with the next one.
#pragma once

#include <memory>
#include <string>

#include "agent/agent.h"
#include "sim/error.h"

namespace unscene {

// The agent process failed the protocol; the message says how, in one line.
struct AgentError : Error {
  using Error::Error;
};

// The prefix of an external agent's preset name.
constexpr const char* kExecPrefix = "exec:";
bool is_exec_preset(const std::string& preset);

class AgentProcess;

class ExecAgent : public Agent {
 public:
  // `command` runs under /bin/sh -c; `timeout_s` bounds the wait for each reply.
  ExecAgent(std::string command, double timeout_s, std::string episode_id, std::string scene_id);
  ~ExecAgent() override;

  void reset(const Observation& first) override;
  Action act(const Observation& observation) override;
  AgentDebug debug() const override { return debug_; }

 private:
  AgentProcess& process();
  // Sends one message and returns the reply line, or throws AgentError (the process is then
  // dropped, so that the next episode starts a fresh one).
  std::string exchange(const std::string& header, const std::string& payload, bool reply);
  Action read_reply(const std::string& line);
  // Kills and forgets this thread's process of the command.
  void drop();

  std::string command_;
  double timeout_s_;
  std::string episode_id_, scene_id_;
  AgentDebug debug_;
};

}  // namespace unscene
