// The processes of one job started by an MPI launcher (mpirun, srun --mpi=pmix): `run`,
// `eval` and `train collect` share their episodes out over them, and rank 0 alone writes the
// files that cover every episode (docs/scale.md). Without a launcher (none of its environment
// variables set) the job is this process alone and no MPI call is made, so the same binary
// runs as it always did; a build without MPI (-DUNSCENE_MPI=OFF) refuses to run as one of
// several processes rather than have each do all the work.
#pragma once

#include <string>

#include "sim/error.h"

namespace unscene {

class MpiWorld {
 public:
  // The job this process belongs to; MPI is initialised on the first call under a launcher
  // and finalised at exit. Throws Error from a build without MPI under a launcher of several.
  static const MpiWorld& get();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  // Rank 0's text, returned on every rank (the others' argument is ignored).
  std::string broadcast(const std::string& text) const;
  // Whether every process passed true; every process must call it.
  bool all(bool value) const;

 private:
  MpiWorld();
  int rank_ = 0, size_ = 1;
};

// Thrown on the ranks that did not fail when another one did: that rank reports the error,
// these exit 1 without repeating it.
struct FailedOnAnotherRank : Error {
  FailedOnAnotherRank() : Error("failed on another rank") {}
};

}  // namespace unscene
