#include "spinodal/mpi/communicator.hpp"

#include <chrono>

#include "spinodal/decomposition.hpp"

namespace spinodal {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

MPI_Comm mpi_world() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) {
    // Python drives the engine from one thread.
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  }
  return MPI_COMM_WORLD;
}

void finalize_mpi() {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Finalize();
}

void abort_mpi(int code) {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Abort(MPI_COMM_WORLD, code);
}

MpiCommunicator::MpiCommunicator(MPI_Comm comm, double* seconds) : comm_(comm), seconds_(seconds) {
  MPI_Comm_size(comm, &size_);
  MPI_Comm_rank(comm, &rank_);
}

void MpiCommunicator::reduce(double* values, int count, Reduction op) const {
  const auto t0 = Clock::now();
  const MPI_Op mpi_op = op == Reduction::sum ? MPI_SUM : op == Reduction::min ? MPI_MIN : MPI_MAX;
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, mpi_op, comm_);
  *seconds_ += seconds_since(t0);
}

std::vector<double> MpiCommunicator::gather(std::vector<double> values) const {
  const auto t0 = Clock::now();
  int count = static_cast<int>(values.size());
  std::vector<int> counts(size_), displ(size_);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  std::vector<double> all;
  if (rank_ == 0) {
    long total = 0;
    for (int r = 0; r < size_; ++r) {
      displ[r] = static_cast<int>(total);
      total += counts[r];
    }
    all.resize(static_cast<std::size_t>(total));
  }
  MPI_Gatherv(values.data(), count, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE,
              0, comm_);
  *seconds_ += seconds_since(t0);
  return all;
}

}  // namespace spinodal
