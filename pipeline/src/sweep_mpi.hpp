#pragma once
// The few MPI calls a sweep needs, behind a small interface so that mpi.h is
// seen by sweep_mpi.cpp only (MPI stays private to the sweep library).
//
// MPI is initialised only when the process was started by mpirun (OpenMPI's
// OMPI_COMM_WORLD_SIZE, or PMI/PMIx variables are set): a plain
// `selfcharge sweep` never touches MPI, so it runs where no MPI runtime can
// start (no network, no launcher).
#include <cstdint>
#include <string>
#include <vector>

namespace selfcharge::pipeline {

class SweepComm {
 public:
  SweepComm();   // MPI_Init when launched by mpirun
  ~SweepComm();  // MPI_Finalize, except while an exception unwinds (mpirun then ends the job)
  SweepComm(const SweepComm&) = delete;
  SweepComm& operator=(const SweepComm&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool mpi() const { return mpi_; }
  void barrier() const;
  // Rank 0's values to every rank.
  void broadcast(std::vector<std::uint64_t>& v) const;
  void broadcast(std::string& s) const;
  // Sum of v over ranks, on every rank.
  std::uint64_t sum(std::uint64_t v) const;

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

}  // namespace selfcharge::pipeline
