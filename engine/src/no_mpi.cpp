// An engine built without MPI (SPINODAL_MPI=OFF): one process per run.
#include <stdexcept>

#include "spinodal/decomposition.hpp"

namespace spinodal {

std::unique_ptr<Decomposition> make_distributed(Particles&, const std::array<double, 3>&,
                                                const Params&, Timers&) {
  throw std::invalid_argument("this engine was built without MPI (SPINODAL_MPI=OFF)");
}

void finalize_mpi() {}
void abort_mpi(int) {}

}  // namespace spinodal
