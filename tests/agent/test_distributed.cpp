#include <gtest/gtest.h>

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <optional>
#include <thread>

#include <torch/torch.h>

#include "agent/distributed.h"
#include "sim/error.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

using namespace std::chrono_literals;

using testing::error_of;

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// Sets (or, given no value, unsets) an environment variable for a scope, then restores it.
class ScopedVariable {
 public:
  ScopedVariable(const std::string& name, const std::optional<std::string>& value) : name_(name) {
    if (const char* old = std::getenv(name.c_str())) old_ = old;
    set(value);
  }
  ~ScopedVariable() { set(old_); }
  ScopedVariable(const ScopedVariable&) = delete;
  ScopedVariable& operator=(const ScopedVariable&) = delete;

 private:
  void set(const std::optional<std::string>& value) {
    if (value)
      ::setenv(name_.c_str(), value->c_str(), 1);
    else
      ::unsetenv(name_.c_str());
  }
  std::string name_;
  std::optional<std::string> old_;
};

// world_from_environment() with exactly these rendezvous variables set.
WorldInfo world_with(const std::map<std::string, std::string>& variables) {
  std::vector<std::unique_ptr<ScopedVariable>> scope;
  for (const char* name : {"RANK", "WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT",
                           "OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"}) {
    const auto it = variables.find(name);
    scope.push_back(std::make_unique<ScopedVariable>(
        name, it == variables.end() ? std::nullopt : std::optional<std::string>(it->second)));
  }
  return world_from_environment();
}

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  const bool ok = fd >= 0 &&
                  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0;
  if (fd >= 0) ::close(fd);
  return ok ? ntohs(address.sin_port) : 0;
}

TEST(DistributedWorld, TorchNamesComeFirst) {
  const WorldInfo world = world_with({{"RANK", "2"},
                                      {"WORLD_SIZE", "4"},
                                      {"MASTER_ADDR", "10.0.0.7"},
                                      {"MASTER_PORT", "1234"},
                                      {"OMPI_COMM_WORLD_RANK", "0"},
                                      {"OMPI_COMM_WORLD_SIZE", "8"}});
  EXPECT_EQ(world.rank, 2);
  EXPECT_EQ(world.size, 4);
  EXPECT_EQ(world.master_addr, "10.0.0.7");
  EXPECT_EQ(world.master_port, 1234);
  EXPECT_TRUE(world.distributed());
}

TEST(DistributedWorld, MpirunNamesWithDefaultMaster) {
  const WorldInfo world =
      world_with({{"OMPI_COMM_WORLD_RANK", "1"}, {"OMPI_COMM_WORLD_SIZE", "3"}});
  EXPECT_EQ(world.rank, 1);
  EXPECT_EQ(world.size, 3);
  EXPECT_EQ(world.master_addr, "127.0.0.1");
  EXPECT_EQ(world.master_port, 29500);

  const WorldInfo with_port = world_with(
      {{"OMPI_COMM_WORLD_RANK", "0"}, {"OMPI_COMM_WORLD_SIZE", "2"}, {"MASTER_PORT", "4000"}});
  EXPECT_EQ(with_port.master_port, 4000);
}

TEST(DistributedWorld, NothingSetIsAWorldOfOne) {
  const WorldInfo world = world_with({});
  EXPECT_EQ(world.rank, 0);
  EXPECT_EQ(world.size, 1);
  EXPECT_FALSE(world.distributed());
  // A world of one needs no master.
  EXPECT_FALSE(world_with({{"RANK", "0"}, {"WORLD_SIZE", "1"}}).distributed());
}

TEST(DistributedWorld, MalformedValuesNameTheirVariable) {
  const std::map<std::string, std::string> good = {
      {"RANK", "1"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "127.0.0.1"}, {"MASTER_PORT", "29501"}};
  struct Case {
    std::string variable;
    std::optional<std::string> value;  // none: unset
  };
  for (const Case& c :
       {Case{"RANK", "one"}, Case{"RANK", "1x"}, Case{"RANK", ""}, Case{"RANK", "2"},
        Case{"RANK", "-1"}, Case{"WORLD_SIZE", "0"}, Case{"WORLD_SIZE", "2.5"},
        Case{"WORLD_SIZE", std::nullopt}, Case{"RANK", std::nullopt}, Case{"MASTER_PORT", "0"},
        Case{"MASTER_PORT", "65536"}, Case{"MASTER_PORT", "http"},
        Case{"MASTER_PORT", std::nullopt}, Case{"MASTER_ADDR", std::nullopt},
        Case{"MASTER_ADDR", ""}}) {
    std::map<std::string, std::string> variables = good;
    if (c.value)
      variables[c.variable] = *c.value;
    else
      variables.erase(c.variable);
    const std::string error = error_of([&] { world_with(variables); });
    EXPECT_TRUE(starts_with(error, c.variable))
        << c.variable << "=" << c.value.value_or("(unset)") << ": \"" << error << "\"";
  }
  const std::string error = error_of([] {
    world_with({{"OMPI_COMM_WORLD_RANK", "5"}, {"OMPI_COMM_WORLD_SIZE", "4"}});
  });
  EXPECT_TRUE(starts_with(error, "OMPI_COMM_WORLD_RANK")) << error;
}

TEST(DistributedGroup, AWorldOfOneChangesNothing) {
  GradientGroup group{WorldInfo{}};
  EXPECT_EQ(group.rank(), 0);
  EXPECT_EQ(group.size(), 1);
  torch::manual_seed(5);
  torch::nn::Linear net(3, 2);
  const torch::Tensor weight = net->weight.detach().clone();
  net->weight.mutable_grad() = torch::full_like(net->weight, 3.0);
  group.broadcast_parameters(*net);
  group.average_gradients(*net);
  EXPECT_TRUE(torch::equal(net->weight, weight));
  EXPECT_TRUE(torch::equal(net->weight.grad(), torch::full_like(net->weight, 3.0)));
  EXPECT_FALSE(net->bias.grad().defined());
  EXPECT_EQ(group.sum({1.5, -2.0}), (std::vector<double>{1.5, -2.0}));
  EXPECT_EQ(group.rollouts_done(0), 0);
  group.rollout_done(0);
  EXPECT_EQ(group.rollouts_done(0), 1);
  EXPECT_EQ(group.rollouts_done(1), 0);
  group.barrier();
}

// c10d's client retries once a second, so that a timeout of 1 s gives up at the first refusal.
TEST(DistributedGroup, AWorkerAloneIsAnErrorWithinTheTimeout) {
  const auto start = std::chrono::steady_clock::now();
  const std::string no_master = error_of([] {
    GradientGroup group(WorldInfo{1, 2, "127.0.0.1", free_port()}, 1s);
  });
  EXPECT_TRUE(starts_with(no_master, "distributed rendezvous at 127.0.0.1:")) << no_master;
  const std::string no_workers = error_of([] {
    GradientGroup group(WorldInfo{0, 2, "127.0.0.1", free_port()}, 1s);
  });
  EXPECT_TRUE(starts_with(no_workers, "distributed rendezvous at 127.0.0.1:")) << no_workers;
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
}

// One worker of the two-process test: the first failed check, or "" when all pass.
std::string run_worker(int rank, int port) {
  GradientGroup group(WorldInfo{rank, 2, "127.0.0.1", port}, 20s);
  if (group.rank() != rank || group.size() != 2) return "rank() or size() is wrong";

  // A buffer beside the parameters, with a dtype of its own (num_batches_tracked).
  torch::manual_seed(rank + 1);
  torch::nn::Sequential net(torch::nn::Linear(3, 2), torch::nn::BatchNorm1d(2));
  auto* linear = net[0]->as<torch::nn::Linear>();
  auto* norm = net[1]->as<torch::nn::BatchNorm1d>();
  norm->running_mean.fill_(rank + 1.0);
  norm->num_batches_tracked.fill_(rank + 10);
  group.broadcast_parameters(*net);
  torch::manual_seed(1);
  torch::nn::Linear rank0_linear(3, 2);
  if (!torch::equal(linear->weight, rank0_linear->weight) ||
      !torch::equal(linear->bias, rank0_linear->bias))
    return "broadcast_parameters did not copy rank 0's parameters";
  if (!torch::equal(norm->running_mean, torch::ones(2)) ||
      norm->num_batches_tracked.item<int64_t>() != 10)
    return "broadcast_parameters did not copy rank 0's buffers";

  // Rank 0's bias has a gradient and rank 1's none: the mean is half of rank 0's.
  linear->weight.mutable_grad() = torch::full_like(linear->weight, rank == 0 ? 1.0 : 2.0);
  if (rank == 0) linear->bias.mutable_grad() = torch::full_like(linear->bias, 4.0);
  group.average_gradients(*net);
  if (!torch::allclose(linear->weight.grad(), torch::full_like(linear->weight, 1.5)))
    return "average_gradients: weight gradient is not the mean";
  if (!linear->bias.grad().defined() ||
      !torch::allclose(linear->bias.grad(), torch::full_like(linear->bias, 2.0)))
    return "average_gradients: bias gradient is not the mean";

  if (group.sum({1.0, double(rank), 0.25}) != std::vector<double>{2.0, 1.0, 0.5})
    return "sum is not the sum";

  if (rank == 1) group.rollout_done(7);
  group.barrier();
  if (group.rollouts_done(7) != 1 || group.rollouts_done(8) != 0)
    return "rollouts_done after one worker";
  group.barrier();
  if (rank == 0) group.rollout_done(7);
  group.barrier();
  const int both = group.rollouts_done(7);
  // Rank 0 serves the store: no one may leave while the other still reads it.
  group.barrier();
  if (both != 2) return "rollouts_done after both workers";
  return "";
}

// Reaps a forked child, killing it first if the test ends before it does.
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  int wait() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_;
};

TEST(DistributedGroup, TwoProcessesShareWeightsGradientsSumsAndRolloutCounts) {
  const int port = free_port();
  ASSERT_NE(port, 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Other tests have started LibTorch's threads, which the fork left behind: stay serial.
    torch::set_num_threads(1);
    std::string failure;
    try {
      failure = run_worker(1, port);
    } catch (const std::exception& e) {
      failure = e.what();
    }
    if (!failure.empty()) std::fprintf(stderr, "rank 1: %s\n", failure.c_str());
    ::_exit(failure.empty() ? 0 : 1);  // never back into the test runner
  }
  ASSERT_GT(pid, 0);
  Child child(pid);
  EXPECT_EQ(run_worker(0, port), "") << "rank 0";
  EXPECT_EQ(child.wait(), 0) << "rank 1 failed (its message is on stderr)";
}

TEST(DistributedGroup, WorkersMayStartBeforeTheMaster) {
  const int port = free_port();
  ASSERT_NE(port, 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    torch::set_num_threads(1);
    int code = 1;
    try {
      GradientGroup group(WorldInfo{1, 2, "127.0.0.1", port}, 20s);
      code = group.sum({1.0})[0] == 2.0 ? 0 : 1;
      group.barrier();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "rank 1: %s\n", e.what());
    }
    ::_exit(code);
  }
  ASSERT_GT(pid, 0);
  Child child(pid);
  std::this_thread::sleep_for(1500ms);
  GradientGroup group(WorldInfo{0, 2, "127.0.0.1", port}, 20s);
  EXPECT_EQ(group.sum({1.0}), std::vector<double>{2.0});
  group.barrier();
  EXPECT_EQ(child.wait(), 0);
}

// Not a test: the body of the workers that the spawn_workers tests below start (this test
// binary again, filtered to this test); skipped in an ordinary run.
TEST(DistributedSpawnedWorker, Run) {
  const char* role = std::getenv("UNSCENE_TEST_SPAWNED_WORKER");
  if (role == nullptr) GTEST_SKIP() << "only a worker of spawn_workers";
  const WorldInfo world = world_from_environment();
  if (std::string(role) == "fail") {
    if (world.rank == 1) std::_Exit(3);
    std::this_thread::sleep_for(60s);  // until spawn_workers ends it
    return;
  }
  GradientGroup group(world, 20s);
  EXPECT_EQ(group.sum({1.0})[0], double(world.size));
  group.barrier();
}

int spawn_as(const std::string& role, int workers) {
  ScopedVariable marker("UNSCENE_TEST_SPAWNED_WORKER", role);
  return spawn_workers(workers, {"--gtest_filter=DistributedSpawnedWorker.Run", "--gtest_brief=1"});
}

TEST(DistributedSpawn, WorkersMeetThroughTheirEnvironment) { EXPECT_EQ(spawn_as("sum", 2), 0); }

TEST(DistributedSpawn, OneFailureEndsTheOthersAndIsReturned) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(spawn_as("fail", 2), 3);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 20s);  // not the survivor's 60 s
}

}  // namespace
}  // namespace unscene
