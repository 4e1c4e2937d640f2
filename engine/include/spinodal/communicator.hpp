// The collective operations one run needs across processes, behind one small interface.
// This class itself is a single process, for which every operation is the identity; a
// run across MPI ranks uses mpi/communicator.hpp.
#pragma once

#include <vector>

namespace spinodal {

enum class Reduction { sum, min, max };

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int size() const { return 1; }
  virtual int rank() const { return 0; }
  // values[0..count) reduced over every rank, in place (collective).
  virtual void reduce(double* /*values*/, int /*count*/, Reduction /*op*/) const {}
  // Every rank's `values` end to end on rank 0, in rank order; empty on the other ranks
  // (collective).
  virtual std::vector<double> gather(std::vector<double> values) const { return values; }
  // True when `flag` is true on any rank (collective).
  bool any(bool flag) const {
    double v = flag ? 1.0 : 0.0;
    reduce(&v, 1, Reduction::sum);
    return v > 0.0;
  }
};

}  // namespace spinodal
