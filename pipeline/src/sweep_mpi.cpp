// MPI for the sweep (sweep_mpi.hpp): the only translation unit with mpi.h.
#include "sweep_mpi.hpp"

#include <mpi.h>

#include <cstdlib>
#include <exception>
#include <string>

#include "selfcharge/core/error.hpp"

namespace selfcharge::pipeline {

namespace {
bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}
}  // namespace

SweepComm::SweepComm() {
  if (!launched_by_mpirun()) {
    // Several tasks of one srun step without an MPI wire-up would each run
    // every point, into the same directories.
    const char* n = std::getenv("SLURM_STEP_NUM_TASKS");
    if (n && std::atoi(n) > 1)
      throw InputError("sweep: started as " + std::string(n) +
                       " Slurm tasks without MPI (no PMI/PMIx); use srun --mpi=pmix or mpirun, or one task per "
                       "shard with {shard}");
    return;
  }
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized && MPI_Init(nullptr, nullptr) != MPI_SUCCESS)
    throw RuntimeError("sweep: MPI_Init failed (started by mpirun, but the MPI runtime did not come up)");
  mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

SweepComm::~SweepComm() {
  if (!mpi_) return;
  // While an exception unwinds the other ranks may be waiting in a
  // collective; finalising would hang. Exiting with the error code makes
  // mpirun end the whole job instead.
  if (std::uncaught_exceptions() > 0) return;
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

void SweepComm::barrier() const {
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
}

void SweepComm::broadcast(std::vector<std::uint64_t>& v) const {
  if (!mpi_) return;
  unsigned long long n = v.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  v.resize(n);
  if (n) MPI_Bcast(v.data(), static_cast<int>(n), MPI_UINT64_T, 0, MPI_COMM_WORLD);
}

void SweepComm::broadcast(std::string& s) const {
  if (!mpi_) return;
  unsigned long long n = s.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  s.resize(n);
  if (n) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
}

std::uint64_t SweepComm::sum(std::uint64_t v) const {
  if (!mpi_) return v;
  unsigned long long in = v, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  return out;
}

}  // namespace selfcharge::pipeline
