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

#include <algorithm>
#include <cmath>

#include "spinodal/cell_grid.hpp"
#include "spinodal/particles.hpp"
#include "spinodal/select_path.hpp"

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
// `ghost` (optional, one flag per particle): copies of other ranks' particles (mpi/halo.hpp),
// which enter the sums of the others but whose own h and density come from their owner.
// The pair sums in `sum_slots` slots (slot_sums.hpp); `path`: the form of the pair
// selection (select_path.hpp), a concrete one.
DensityStats compute_density(Particles& p, const CellGrid& grid, int n_ngb, double h_tolerance,
                             int sum_slots, SelectPath path, bool velocity_gradient = false,
                             const unsigned char* ghost = nullptr);

// The h of the next step from the continuity equation at fixed N_ngb m_i, h^3 rho = const:
// ln h changes by -1/3 of the change of ln rho over the step dt. g = (drho/dt)/rho now.
// With g_prev, the rate of the step before (of length dt_prev > 0), the change is
// integrated to second order, dt g + dt^2/2 (g - g_prev)/dt_prev: the first-order
// prediction misses the density pass's tolerance of 1e-4 for 53 % of the particles in a
// demixed state (N = 32768, N_ngb = 250), the second-order one for 3-5 %, and each miss
// costs a Newton solve (benchmarks/README.md). The rate's change is used only over a
// step at least half as long as this one: a step cut short to land on an output time
// measures mostly the scatter of g that the h solve's own tolerance leaves, and divided by
// a short dt_prev that scatter made coarse quenches fail (T < 0). For the same reason the
// correction is kept within |g|, at most twice the first-order change. dt_prev = 0: first
// order (no history).
inline double predicted_h(double h, double g, double g_prev, double dt, double dt_prev) {
  double correction = 0.0;
  if (dt_prev > 0.0 && dt_prev >= 0.5 * dt)
    correction = std::clamp(0.5 * dt * (g - g_prev) / dt_prev, -std::abs(g), std::abs(g));
  return h * std::exp(-dt / 3.0 * (g + correction));
}

}  // namespace spinodal
