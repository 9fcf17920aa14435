#include "agent/distributed.h"

// ProcessGroupGloo.hpp declares nothing unless the build says Gloo is there (libtorch_cpu.so
// holds the symbols); LibTorch's CMake package may already say so.
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO
#endif
#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>

#include "agent/model_header.h"
#include "sim/error.h"

extern char** environ;

namespace unscene {
namespace {

// --- The environment's rendezvous ---------------------------------------------------------

std::string quoted(const char* value) { return std::string("\"") + value + "\""; }

int integer_variable(const char* name, const char* value) {
  int result = 0;
  const char* end = value + std::strlen(value);
  const auto [stop, error] = std::from_chars(value, end, result);
  require(error == std::errc() && stop == end && stop != value,
          std::string(name) + "=" + quoted(value) + " is not an integer");
  return result;
}

// `name`, which must be set because `partner` is.
int required_integer_variable(const char* name, const char* partner) {
  const char* value = std::getenv(name);
  require(value != nullptr, std::string(name) + " is not set (" + partner + " is)");
  return integer_variable(name, value);
}

// --- Collectives ----------------------------------------------------------------------------

// Runs `collective` on one flat tensor per dtype holding all of `tensors` (in their order, so
// that the workers' flat tensors line up), then copies the results back into them: one
// collective per dtype rather than one per tensor.
void flat_collective(const std::vector<torch::Tensor>& tensors,
                     const std::function<void(torch::Tensor&)>& collective) {
  std::vector<torch::ScalarType> dtypes;
  for (const torch::Tensor& t : tensors)
    if (std::find(dtypes.begin(), dtypes.end(), t.scalar_type()) == dtypes.end())
      dtypes.push_back(t.scalar_type());
  for (const torch::ScalarType dtype : dtypes) {
    std::vector<torch::Tensor> members, parts;
    for (const torch::Tensor& t : tensors) {
      if (t.scalar_type() != dtype) continue;
      members.push_back(t);
      parts.push_back(t.reshape(-1));
    }
    torch::Tensor flat = torch::cat(parts);
    collective(flat);
    int64_t offset = 0;
    for (torch::Tensor& t : members) {
      t.copy_(flat.slice(0, offset, offset + t.numel()).view_as(t));
      offset += t.numel();
    }
  }
}

std::vector<torch::Tensor> parameters_and_buffers(torch::nn::Module& net) {
  std::vector<torch::Tensor> tensors = net.parameters();
  for (const torch::Tensor& b : net.buffers()) tensors.push_back(b);
  return tensors;
}

// Loopback when every worker is on this machine (no hostname to resolve, which a sandbox may
// not allow); the interface the user names, as torch.distributed does; else the address of
// this machine's hostname, which Gloo falls back from to loopback.
std::shared_ptr<::gloo::transport::Device> gloo_device(const std::string& master_addr) {
  if (const char* interface = std::getenv("GLOO_SOCKET_IFNAME"); interface && *interface)
    return c10d::ProcessGroupGloo::createDeviceForInterface(interface);
  if (master_addr == "127.0.0.1" || master_addr == "localhost")
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

// --- Worker processes ----------------------------------------------------------------------

class Socket {
 public:
  Socket() : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {}
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_;
};

// A port that was free a moment ago: the kernel's pick for a socket bound to port 0.
int free_tcp_port() {
  Socket socket;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  require(socket.fd() >= 0 &&
              ::bind(socket.fd(), reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
              ::getsockname(socket.fd(), reinterpret_cast<sockaddr*>(&address), &length) == 0,
          std::string("spawning workers: cannot find a free TCP port: ") + std::strerror(errno));
  return ntohs(address.sin_port);
}

// A status as a shell reports it.
int exit_code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

void signal_all(const std::vector<pid_t>& pids, int signal) {
  for (const pid_t pid : pids) ::kill(pid, signal);
}

void reap_all(const std::vector<pid_t>& pids) {
  for (const pid_t pid : pids)
    while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
}

}  // namespace

WorldInfo world_from_environment() {
  WorldInfo world;
  const bool torch_names = std::getenv("RANK") || std::getenv("WORLD_SIZE");
  const bool mpi_names = std::getenv("OMPI_COMM_WORLD_RANK") || std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!torch_names && !mpi_names) return world;
  const char* rank_name = torch_names ? "RANK" : "OMPI_COMM_WORLD_RANK";
  const char* size_name = torch_names ? "WORLD_SIZE" : "OMPI_COMM_WORLD_SIZE";

  world.size = required_integer_variable(size_name, rank_name);
  require(world.size >= 1, std::string(size_name) + "=" + quoted(std::getenv(size_name)) +
                               " is not a positive integer");
  world.rank = required_integer_variable(rank_name, size_name);
  require(0 <= world.rank && world.rank < world.size,
          std::string(rank_name) + "=" + quoted(std::getenv(rank_name)) + " is outside [0, " +
              std::to_string(world.size) + ") (" + size_name + ")");

  // torch.distributed's launchers always say where the master is; mpirun knows nothing of it.
  const bool master_required = torch_names && world.size > 1;
  const std::string because =
      std::string(" is not set (") + size_name + " is " + std::to_string(world.size) + ")";
  if (const char* addr = std::getenv("MASTER_ADDR")) {
    require(*addr != '\0', "MASTER_ADDR is empty");
    world.master_addr = addr;
  } else {
    require(!master_required, "MASTER_ADDR" + because);
  }
  if (const char* port = std::getenv("MASTER_PORT")) {
    world.master_port = integer_variable("MASTER_PORT", port);
    require(1 <= world.master_port && world.master_port <= 65535,
            "MASTER_PORT=" + quoted(port) + " is outside [1, 65535]");
  } else {
    require(!master_required, "MASTER_PORT" + because);
  }
  return world;
}

struct GradientGroup::Impl {
  // The store outlives the process group, which was built on it.
  c10::intrusive_ptr<c10d::TCPStore> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
  std::string worker;  // "worker 1 of 4", for messages

  // Runs one step of c10d, turning its failures (a worker gone, a timeout) into Error.
  template <typename Step>
  auto guarded(const char* operation, Step step) {
    try {
      return step();
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(std::string("distributed ") + operation + " failed on " + worker + " (" +
                  model_file::first_line(e.what()) + ")");
    }
  }

  void allreduce(torch::Tensor& t, c10d::ReduceOp op = c10d::ReduceOp::SUM) {
    guarded("allreduce", [&] {
      std::vector<torch::Tensor> tensors{t};
      c10d::AllreduceOptions options;
      options.reduceOp = op;
      gloo->allreduce(tensors, options)->wait();
    });
  }

  static std::string rollout_key(int64_t update) {
    return "rollouts_done/" + std::to_string(update);
  }
};

GradientGroup::GradientGroup(const WorldInfo& world, std::chrono::seconds timeout) : world_(world) {
  require(world.size >= 1 && 0 <= world.rank && world.rank < world.size,
          "distributed: rank " + std::to_string(world.rank) + " is outside a world of " +
              std::to_string(world.size));
  if (!world.distributed()) return;
  require(
      1 <= world.master_port && world.master_port <= 65535,
      "distributed: master port " + std::to_string(world.master_port) + " is outside [1, 65535]");

  auto impl = std::make_unique<Impl>();
  impl->worker = "worker " + std::to_string(world.rank) + " of " + std::to_string(world.size);
  const std::string master = world.master_addr + ":" + std::to_string(world.master_port);
  try {
    c10d::TCPStoreOptions options;
    options.port = static_cast<std::uint16_t>(world.master_port);
    options.isServer = world.rank == 0;
    options.numWorkers = static_cast<std::size_t>(world.size);
    options.waitWorkers = true;
    options.timeout = timeout;
    impl->store = c10::make_intrusive<c10d::TCPStore>(world.master_addr, options);
  } catch (const std::exception& e) {
    throw Error("distributed rendezvous at " + master + ": " + impl->worker +
                " did not meet the others within " + std::to_string(timeout.count()) + " s (" +
                model_file::first_line(e.what()) + ")");
  }
  try {
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    options->devices.push_back(gloo_device(world.master_addr));
    impl->gloo =
        c10::make_intrusive<c10d::ProcessGroupGloo>(impl->store, world.rank, world.size, options);
  } catch (const std::exception& e) {
    throw Error("distributed rendezvous at " + master + ": " + impl->worker +
                " cannot connect Gloo to the others (" + model_file::first_line(e.what()) + ")");
  }
  impl_ = std::move(impl);
}

GradientGroup::~GradientGroup() = default;

void GradientGroup::broadcast_parameters(torch::nn::Module& net) {
  if (!impl_) return;
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> tensors = parameters_and_buffers(net);

  // Modules that differ would make the broadcasts below mismatch (garbage, or a hang until the
  // timeout): compare every worker's counts first, so that all of them throw together.
  int64_t elements = 0;
  for (const torch::Tensor& t : tensors) elements += t.numel();
  const auto count = static_cast<int64_t>(tensors.size());
  torch::Tensor extremes = torch::tensor({elements, -elements, count, -count}, torch::kLong);
  impl_->allreduce(extremes, c10d::ReduceOp::MAX);
  const auto e = extremes.accessor<int64_t, 1>();
  require(e[0] == elements && -e[1] == elements && e[2] == count && -e[3] == count,
          "distributed: the workers' networks differ (" + impl_->worker + " has " +
              std::to_string(count) + " tensors of " + std::to_string(elements) +
              " elements; the others have up to " + std::to_string(e[2]) + " tensors of " +
              std::to_string(e[0]) + " elements)");

  flat_collective(tensors, [&](torch::Tensor& flat) {
    impl_->guarded("broadcast", [&] {
      std::vector<torch::Tensor> one{flat};
      c10d::BroadcastOptions options;
      options.rootRank = 0;
      impl_->gloo->broadcast(one, options)->wait();
    });
  });
}

void GradientGroup::average_gradients(torch::nn::Module& net) {
  if (!impl_) return;
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> gradients;
  for (torch::Tensor& p : net.parameters()) {
    if (!p.requires_grad()) continue;
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    gradients.push_back(p.grad());
  }
  flat_collective(gradients, [&](torch::Tensor& flat) {
    impl_->allreduce(flat);
    flat.div_(world_.size);
  });
}

std::vector<double> GradientGroup::sum(const std::vector<double>& values) {
  if (!impl_ || values.empty()) return values;
  torch::Tensor t = torch::tensor(values, torch::kDouble);
  impl_->allreduce(t);
  const double* data = t.data_ptr<double>();
  return std::vector<double>(data, data + t.numel());
}

void GradientGroup::rollout_done(int64_t update) {
  if (!impl_) {
    last_rollout_done_ = update;
    return;
  }
  impl_->guarded("rollout count", [&] { impl_->store->add(Impl::rollout_key(update), 1); });
}

int GradientGroup::rollouts_done(int64_t update) {
  if (!impl_) return last_rollout_done_ == update ? 1 : 0;
  return impl_->guarded("rollout count", [&] {
    return static_cast<int>(impl_->store->add(Impl::rollout_key(update), 0));
  });
}

void GradientGroup::barrier() {
  if (!impl_) return;
  impl_->guarded("barrier", [&] { impl_->gloo->barrier()->wait(); });
}

int spawn_workers(int workers, const std::vector<std::string>& args) {
  require(workers >= 1, "spawning workers: need at least 1 worker, not " + std::to_string(workers));
  const int port = free_tcp_port();

  // Everything the children need is built before the first fork: between fork and execve a
  // child of a threaded process may only make async-signal-safe calls, so no allocation.
  // They run /proc/self/exe, which is this executable even if its file has been replaced
  // since; their argv[0] is its path, for their messages.
  const char* const executable = "/proc/self/exe";
  std::error_code no_link;
  std::string self = std::filesystem::read_symlink(executable, no_link).string();
  if (no_link) self = executable;
  std::vector<char*> argv{self.data()};
  std::vector<std::string> arg_storage = args;
  for (std::string& a : arg_storage) argv.push_back(a.data());
  argv.push_back(nullptr);

  const char* const ours[] = {"RANK=", "WORLD_SIZE=", "MASTER_ADDR=", "MASTER_PORT="};
  std::vector<std::string> inherited;
  for (char** variable = environ; *variable; ++variable) {
    const std::string_view v(*variable);
    if (std::none_of(std::begin(ours), std::end(ours),
                     [&](const char* o) { return v.rfind(o, 0) == 0; }))
      inherited.emplace_back(v);
  }
  std::vector<std::vector<std::string>> environments(workers, inherited);
  std::vector<std::vector<char*>> envps(workers);
  for (int rank = 0; rank < workers; ++rank) {
    std::vector<std::string>& e = environments[rank];
    e.push_back("RANK=" + std::to_string(rank));
    e.push_back("WORLD_SIZE=" + std::to_string(workers));
    e.push_back("MASTER_ADDR=127.0.0.1");
    e.push_back("MASTER_PORT=" + std::to_string(port));
    for (std::string& variable : e) envps[rank].push_back(variable.data());
    envps[rank].push_back(nullptr);
  }

  const pid_t launcher = ::getpid();
  std::vector<pid_t> running;
  for (int rank = 0; rank < workers; ++rank) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      // A worker whose launcher is gone would wait for its peers until the timeout.
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != launcher) ::_exit(128 + SIGTERM);
      ::execve(executable, argv.data(), envps[rank].data());
      ::_exit(127);  // as a shell reports a command it cannot run
    }
    if (pid < 0) {
      const int error = errno;
      signal_all(running, SIGTERM);
      reap_all(running);
      throw Error("spawning workers: cannot start worker " + std::to_string(rank) + ": " +
                  std::strerror(error));
    }
    running.push_back(pid);
  }

  // Polls rather than waiting for any child, which could reap a child that is not ours.
  using Clock = std::chrono::steady_clock;
  constexpr auto kGrace = std::chrono::seconds(10);
  int failure = 0;
  Clock::time_point kill_at;
  while (!running.empty()) {
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t done = ::waitpid(*it, &status, WNOHANG);
      if (done == 0 || (done < 0 && errno == EINTR)) {
        ++it;
        continue;
      }
      // done < 0 otherwise: someone else reaped it, and its status is lost.
      const int code = done < 0 ? 1 : exit_code(status);
      it = running.erase(it);
      if (code != 0 && failure == 0) {
        failure = code;
        signal_all(running, SIGTERM);
        kill_at = Clock::now() + kGrace;
      }
    }
    if (failure != 0 && Clock::now() >= kill_at) signal_all(running, SIGKILL);
    if (!running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return failure;
}

}  // namespace unscene
