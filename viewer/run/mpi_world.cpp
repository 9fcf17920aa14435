#include "viewer/run/mpi_world.h"

#include <cstdlib>
#include <vector>

#ifdef UNSCENE_HAVE_MPI
#include <mpi.h>
#endif

namespace unscene {
namespace {

// The process count a launcher announces in the environment: Open MPI's mpirun, MPICH's
// Hydra and Slurm's PMI-2 set these; under PMIx (srun --mpi=pmix) only the rank is certain,
// and MPI itself then gives the size. 0 when no launcher started this process.
int launched_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* value = std::getenv(name)) return std::max(1, std::atoi(value));
  return std::getenv("PMIX_RANK") ? -1 : 0;  // -1: launched, size unknown
}

}  // namespace

const MpiWorld& MpiWorld::get() {
  static const MpiWorld world;
  return world;
}

#ifdef UNSCENE_HAVE_MPI

MpiWorld::MpiWorld() {
  if (launched_size() == 0) return;
  int provided = 0;
  // Only the main thread calls MPI; episodes run on threads of each process.
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  std::atexit([] {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Finalize();
  });
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

std::string MpiWorld::broadcast(const std::string& text) const {
  if (size_ == 1) return text;
  unsigned long long length = rank_ == 0 ? text.size() : 0;
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  std::string out = rank_ == 0 ? text : std::string(length, '\0');
  if (length > 0) MPI_Bcast(out.data(), static_cast<int>(length), MPI_CHAR, 0, MPI_COMM_WORLD);
  return out;
}

bool MpiWorld::all(bool value) const {
  if (size_ == 1) return value;
  int mine = value ? 1 : 0, every = 0;
  MPI_Allreduce(&mine, &every, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return every == 1;
}

#else

MpiWorld::MpiWorld() {
  const int size = launched_size();
  if (size > 1 || size < 0)
    throw Error(
        "started by an MPI launcher, but this unscene was built without MPI (install "
        "libopenmpi-dev and rebuild with -DUNSCENE_MPI=ON), or run without mpirun");
}

std::string MpiWorld::broadcast(const std::string& text) const { return text; }
bool MpiWorld::all(bool value) const { return value; }

#endif

}  // namespace unscene
