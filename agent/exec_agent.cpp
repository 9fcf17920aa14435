#include "agent/exec_agent.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <thread>

extern char** environ;

namespace unscene {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr size_t kMaxReply = 1 << 20;  // a reply line longer than this is garbage

std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  return text.size() > 120 ? text.substr(0, 117) + "..." : text;
}

}  // namespace

bool is_exec_preset(const std::string& preset) {
  return preset.rfind(kExecPrefix, 0) == 0 && preset.size() > std::strlen(kExecPrefix);
}

// One agent process with a pipe to its stdin and one from its stdout; its stderr is ours.
// Its own process group, so that a hanging agent and whatever it started are killed together.
class AgentProcess {
 public:
  explicit AgentProcess(const std::string& command) {
    // A write to an agent that exited must fail with EPIPE, not end this process.
    static const bool ignored = [] { return ::signal(SIGPIPE, SIG_IGN) != SIG_ERR; }();
    (void)ignored;
    int to_child[2], from_child[2];
    if (::pipe2(to_child, O_CLOEXEC) != 0) throw AgentError("cannot make a pipe: " + errno_text());
    if (::pipe2(from_child, O_CLOEXEC) != 0) {
      ::close(to_child[0]), ::close(to_child[1]);
      throw AgentError("cannot make a pipe: " + errno_text());
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, to_child[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, from_child[1], STDOUT_FILENO);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attributes, 0);
    const char* argv[] = {"sh", "-c", command.c_str(), nullptr};
    const int spawned = posix_spawn(&pid_, "/bin/sh", &actions, &attributes,
                                    const_cast<char* const*>(argv), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    ::close(to_child[0]), ::close(from_child[1]);
    to_ = to_child[1], from_ = from_child[0];
    if (spawned != 0) {
      ::close(to_), ::close(from_);
      throw AgentError("cannot start '" + command + "': " + std::strerror(spawned));
    }
    ::fcntl(to_, F_SETFL, ::fcntl(to_, F_GETFL) | O_NONBLOCK);
    ::fcntl(from_, F_SETFL, ::fcntl(from_, F_GETFL) | O_NONBLOCK);
  }

  // Closes its stdin (a well-behaved agent exits on end of input), waits a second, then kills.
  ~AgentProcess() {
    ::close(to_);
    ::close(from_);
    for (int i = 0; i < 50 && !reaped(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!reaped()) {
      ::kill(-pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  AgentProcess(const AgentProcess&) = delete;
  AgentProcess& operator=(const AgentProcess&) = delete;

  void kill() {
    ::kill(-pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    exited_ = true;
  }

  void write_all(const std::string& bytes, Clock::time_point deadline) {
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(to_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && errno == EPIPE) throw AgentError("the agent exited" + exit_text());
      if (n < 0 && errno != EAGAIN && errno != EINTR)
        throw AgentError("cannot write to the agent: " + errno_text());
      wait_for(to_, POLLOUT, deadline, "read its input");
    }
  }

  std::string read_line(Clock::time_point deadline) {
    for (;;) {
      if (const size_t end = buffer_.find('\n'); end != std::string::npos) {
        std::string line = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        return line;
      }
      if (buffer_.size() > kMaxReply)
        throw AgentError("a reply longer than 1 MiB without a newline");
      char chunk[65536];
      const ssize_t n = ::read(from_, chunk, sizeof chunk);
      if (n > 0) {
        buffer_.append(chunk, static_cast<size_t>(n));
      } else if (n == 0) {
        throw AgentError("the agent exited" + exit_text() + " before replying");
      } else if (errno == EAGAIN || errno == EINTR) {
        wait_for(from_, POLLIN, deadline, "reply");
      } else {
        throw AgentError("cannot read from the agent: " + errno_text());
      }
    }
  }

 private:
  static std::string errno_text() { return std::strerror(errno); }

  void wait_for(int fd, short events, Clock::time_point deadline, const char* what) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    pollfd p{fd, events, 0};
    if (left <= 0 || ::poll(&p, 1, static_cast<int>(left)) == 0)
      throw AgentError(std::string("the agent did not ") + what + " within the timeout");
  }

  bool reaped() {
    if (exited_) return true;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) exited_ = true, status_ = status;
    return exited_;
  }

  // " (exit status N)" or " (signal N)" once the process is gone; empty while it runs.
  std::string exit_text() {
    for (int i = 0; i < 10 && !reaped(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!exited_) return "";
    if (WIFEXITED(status_)) return " (exit status " + std::to_string(WEXITSTATUS(status_)) + ")";
    if (WIFSIGNALED(status_)) return " (signal " + std::to_string(WTERMSIG(status_)) + ")";
    return "";
  }

  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string buffer_;
};

namespace {

// The agent processes of this worker thread, one per command, kept across its episodes.
std::map<std::string, std::unique_ptr<AgentProcess>>& thread_processes() {
  thread_local std::map<std::string, std::unique_ptr<AgentProcess>> processes;
  return processes;
}

json point_json(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

std::optional<Eigen::Vector2d> read_point(const json& reply, const char* field) {
  if (!reply.contains(field) || reply[field].is_null()) return std::nullopt;
  const json& p = reply[field];
  if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
      !std::isfinite(p[0].get<double>()) || !std::isfinite(p[1].get<double>()))
    throw AgentError(std::string("field '") + field + "' must be [forward, right] in metres");
  return Eigen::Vector2d(p[0].get<double>(), p[1].get<double>());
}

Action read_action(const json& reply) {
  if (!reply.contains("action")) throw AgentError("a reply without 'action'");
  const json& a = reply["action"];
  if (a.is_number_integer()) {
    const int id = a.get<int>();
    if (id >= 0 && id <= 3) return static_cast<Action>(id);
  } else if (a.is_string()) {
    std::string name = a.get<std::string>();
    for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (const auto action = parse_action(name)) return *action;
  }
  throw AgentError("unknown action " + one_line(a.dump()) +
                   " (STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT, or 0 to 3)");
}

}  // namespace

ExecAgent::ExecAgent(std::string command, double timeout_s, std::string episode_id,
                     std::string scene_id)
    : command_(std::move(command)),
      timeout_s_(timeout_s),
      episode_id_(std::move(episode_id)),
      scene_id_(std::move(scene_id)) {}

ExecAgent::~ExecAgent() = default;

AgentProcess& ExecAgent::process() {
  auto& slot = thread_processes()[command_];
  if (!slot) slot = std::make_unique<AgentProcess>(command_);
  return *slot;
}

std::string ExecAgent::exchange(const std::string& header, const std::string& payload, bool reply) {
  const auto deadline =
      Clock::now() + std::chrono::microseconds(static_cast<int64_t>(timeout_s_ * 1e6));
  try {
    AgentProcess& p = process();
    p.write_all(header + "\n" + payload, deadline);
    return reply ? p.read_line(deadline) : std::string();
  } catch (const AgentError&) {
    drop();
    throw;
  }
}

void ExecAgent::drop() {
  auto& slot = thread_processes()[command_];
  if (slot) slot->kill();
  slot.reset();
}

void ExecAgent::reset(const Observation& first) {
  debug_ = {};
  const json header = {{"type", "reset"},
                       {"episode_id", episode_id_},
                       {"scene_id", scene_id_},
                       {"target", std::string(name_of(first.target))}};
  exchange(header.dump(), "", false);
}

Action ExecAgent::act(const Observation& o) {
  const size_t pixels = static_cast<size_t>(o.width) * o.height;
  const bool images = !o.rgb.empty() && o.depth.size() == pixels;
  json header = {
      {"type", "act"},
      {"episode_id", episode_id_},
      {"step", o.step},
      {"target", std::string(name_of(o.target))},
      {"gps", point_json(o.gps)},
      {"compass", o.compass},
      {"previous_action",
       o.previous_action ? json(std::string(name_of(*o.previous_action))) : json(nullptr)},
      {"width", images ? o.width : 0},
      {"height", images ? o.height : 0},
      {"rgb_bytes", images ? o.rgb.size() : 0},
      {"depth_bytes", images ? o.depth.size() * sizeof(float) : 0}};
  std::string payload;
  if (images) {
    payload.assign(reinterpret_cast<const char*>(o.rgb.data()), o.rgb.size());
    payload.append(reinterpret_cast<const char*>(o.depth.data()), o.depth.size() * sizeof(float));
  }
  const std::string line = exchange(header.dump(), payload, true);
  try {
    return read_reply(line);
  } catch (const AgentError&) {
    drop();  // a process out of step with the protocol serves no other episode
    throw;
  }
}

Action ExecAgent::read_reply(const std::string& line) {
  json reply;
  try {
    reply = json::parse(line);
  } catch (const json::exception&) {
    throw AgentError("a reply that is not JSON: '" + one_line(line) + "'");
  }
  if (!reply.is_object()) throw AgentError("a reply that is not a JSON object: " + one_line(line));
  const Action action = read_action(reply);
  debug_ = {};
  debug_.predicted_point = read_point(reply, "predicted_point");
  debug_.waypoint = read_point(reply, "waypoint");
  if (reply.contains("plan") && !reply["plan"].is_null()) {
    if (!reply["plan"].is_array()) throw AgentError("field 'plan' must be a list of points");
    for (const json& p : reply["plan"]) {
      const auto point = read_point(json{{"plan point", p}}, "plan point");
      if (!point) throw AgentError("field 'plan' must be a list of points");
      debug_.plan.push_back(*point);
    }
  }
  return action;
}

}  // namespace unscene
