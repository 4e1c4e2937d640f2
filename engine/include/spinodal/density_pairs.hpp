// The pair-symmetric part of the density pass (density.hpp): rho_i(h_i) and drho_i/dh_i
// (eq. 5) at the present h of every particle, every pair once (pair_pass.hpp). It serves
// almost every step, since h was predicted from continuity; the Newton solve of
// density.cpp then moves only the particles that miss the tolerance.
#pragma once

#include <algorithm>
#include <vector>

#include "spinodal/cell_grid.hpp"
#include "spinodal/mpi/ghost_cells.hpp"
#include "spinodal/particles.hpp"
#include "spinodal/select_path.hpp"

namespace spinodal {

// (1 + 5q)(1 - q)^5_+: the kernel gradient factor F = (dW/dr)/r in units of
// -norm (56/3) h^-5 (kernel.hpp), branch-free.
inline double gradient_shape(double q) {
  const double t = std::max(1.0 - q, 0.0);
  const double t2 = t * t;
  return (1.0 + 5.0 * q) * t2 * t2 * t;
}

// The kernel sums of one pair from q = r/h: w(q) and 3 w + q dw/dq, in units of
// norm h^-3 and -norm h^-4 (kernel.hpp), branch-free (zero for q >= 1).
struct KernelSums {
  double w, dh;
};
inline KernelSums kernel_sums(double q) {
  const double t = std::max(1.0 - q, 0.0);
  const double t2 = t * t;
  const double t5 = t2 * t2 * t;
  const double w = t5 * t * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
  return {w, 3.0 * w - (56.0 / 3.0) * q * q * (1.0 + 5.0 * q) * t5};
}

// Writes p.rho and drho_dh (n values); with velocity_gradient also p.div_v and p.curl_v
// (balsara.hpp), in the same pass, its sums in `slots` slots (slot_sums.hpp). Uses
// p.scratch_pf for 1/h and p.scratch_slot_sums.
void density_at_present_h(Particles& p, const CellGrid& grid, std::vector<double>& drho_dh,
                          bool velocity_gradient, const GhostCells& ghost_cells, int slots,
                          SelectPath path);

}  // namespace spinodal
