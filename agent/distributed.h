// Data-parallel training across worker processes (DD-PPO): where a worker stands in the world,
// the group through which the workers keep one set of weights (rank 0's at the start, then the
// same averaged gradients at every update), and a launcher that starts the workers on this
// machine. The group hides torch.distributed's c10d (a TCPStore rendezvous and Gloo collectives
// on CPU); a world of one needs neither a network nor a second process. Internal to agent/.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace torch::nn {
class Module;
}

namespace unscene {

struct WorldInfo {
  int rank = 0;
  int size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool distributed() const { return size > 1; }
};

// The rendezvous of the environment: RANK and WORLD_SIZE (torch.distributed's names, which
// then need MASTER_ADDR and MASTER_PORT too when WORLD_SIZE > 1), else OMPI_COMM_WORLD_RANK and
// OMPI_COMM_WORLD_SIZE (under mpirun; MASTER_ADDR then defaults to 127.0.0.1 and MASTER_PORT to
// 29500 unless set), else a world of one. Missing or malformed values (not integers, a size
// below 1, a rank outside [0, size), a port outside [1, 65535], an empty address) throw Error
// naming the variable.
WorldInfo world_from_environment();

// A group of worker processes exchanging gradients. Construction rendezvouses through a
// c10d::TCPStore served by rank 0 at master_addr:master_port and makes a Gloo process group;
// failing to meet every worker within `timeout` is an Error. Every collective is blocking, must
// be called by every worker in the same order, and throws Error when a worker is gone. Gloo
// binds to the loopback interface when the master is 127.0.0.1 or localhost (every worker on
// this machine), to the interface named by GLOO_SOCKET_IFNAME when it is set, else to the
// address of this machine's hostname. Rank 0 serves the store until its group is destroyed:
// end with a barrier() where others may still read rollouts_done().
class GradientGroup {
 public:
  explicit GradientGroup(const WorldInfo& world,
                         std::chrono::seconds timeout = std::chrono::seconds(120));
  ~GradientGroup();
  GradientGroup(const GradientGroup&) = delete;
  GradientGroup& operator=(const GradientGroup&) = delete;

  int rank() const { return world_.rank; }
  int size() const { return world_.size; }

  // Rank 0's parameters and buffers copied into every worker's module. Workers whose modules
  // differ in their number of elements throw Error (all of them).
  void broadcast_parameters(torch::nn::Module& net);
  // Every trainable parameter's .grad() replaced by the mean over the workers, in one flat
  // allreduce; a parameter with no gradient counts as zeros (and gets them). Parameters that
  // do not require gradients are left alone.
  void average_gradients(torch::nn::Module& net);
  // Elementwise sums over the workers (statistics: frames, episodes, SPL sums).
  std::vector<double> sum(const std::vector<double>& values);

  // DD-PPO's preemption: a worker that has collected its whole rollout for update `update`
  // calls rollout_done(update); rollouts_done(update) tells any worker how many have, so that
  // the stragglers stop collecting once a fraction of the workers are done. A counter in the
  // store per update, incremented atomically; the counters are not deleted (a few bytes each).
  void rollout_done(int64_t update);
  int rollouts_done(int64_t update);

  void barrier();

 private:
  struct Impl;
  WorldInfo world_;
  std::unique_ptr<Impl> impl_;      // null in a world of one
  int64_t last_rollout_done_ = -1;  // a world of one's own count
};

// Starts `workers` copies of this executable (/proc/self/exe) with `args` (argv without
// argv[0]) and, added to this process's environment, RANK, WORLD_SIZE, MASTER_ADDR=127.0.0.1
// and a free MASTER_PORT; waits for all of them. Returns 0 when every worker exits 0; when one
// fails, the others are sent SIGTERM (SIGKILL if they linger) and the failed one's status is
// returned (its exit code, or 128 + the signal that killed it). A worker whose launcher dies
// gets SIGTERM. Throws Error when no port or process can be had.
int spawn_workers(int workers, const std::vector<std::string>& args);

}  // namespace unscene
