// Density by summation (eq. 5) with adaptive smoothing lengths and grad-h factors.
//
// h_i is solved so that the kernel volume holds N_ngb particle masses,
// (4 pi / 3) h_i^3 rho_i = N_ngb m_i, with rho_i = sum_j m_j W(r_ij, h_i) (self term
// included), by safeguarded Newton iteration. Then f_i = [1 + h_i/(3 rho_i) drho_i/dh_i]^-1
// (eq. 7).
//
// Since h is predicted from the continuity equation, the sums at the predicted h almost
// always satisfy the criterion already: they are taken first in one pair-symmetric pass
// (every pair once), and only the particles that miss the tolerance are solved, one by
// one. A kernel may be wider than half the box (a dilute vapour at small N): it then
// sums over several periodic images of a neighbour, and of the particle itself.
#pragma once

#include "spinodal/cell_grid.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

struct DensityStats {
  long newton_iterations = 0;  // summed over particles
  long wide_searches = 0;      // particles whose h outgrew the first search radius
  long too_wide = -1;          // index of a particle whose h would exceed the box, or -1
};

// Requires particles in cell order with `grid` built on them and p.h holding a guess.
// With velocity_gradient, also fills p.div_v and p.curl_v (balsara.hpp) from p.vel_pred
// at the final h: in the pair-symmetric pass, and again, from the Newton solve's
// candidates, for the particles it moves.
// `ghost` (optional, one flag per particle): copies of other ranks' particles (halo.hpp),
// which enter the sums of the others but whose own h and density come from their owner.
DensityStats compute_density(Particles& p, const CellGrid& grid, int n_ngb, double h_tolerance,
                             bool velocity_gradient = false, const unsigned char* ghost = nullptr);

}  // namespace spinodal
