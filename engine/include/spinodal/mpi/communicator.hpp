// The Communicator (communicator.hpp) of a run across the ranks of an MPI communicator;
// the time spent in its collectives is added to a counter of the caller's.
#pragma once

#include <mpi.h>

#include <vector>

#include "spinodal/communicator.hpp"

namespace spinodal {

// MPI_COMM_WORLD, with MPI initialised first if nothing did (mpi4py, if used, does).
MPI_Comm mpi_world();

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator(MPI_Comm comm, double* seconds);
  int size() const override { return size_; }
  int rank() const override { return rank_; }
  void reduce(double* values, int count, Reduction op) const override;
  std::vector<double> gather(std::vector<double> values) const override;
  MPI_Comm mpi() const { return comm_; }

 private:
  MPI_Comm comm_;
  int size_ = 1, rank_ = 0;
  double* seconds_;
};

}  // namespace spinodal
