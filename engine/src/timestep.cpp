#include "spinodal/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace spinodal {

TimeStepLimits next_time_step(const Particles& p, const Params& params) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  double courant = inf, accel = inf, cond = inf;
  const bool momentum = params.physics.momentum;
  const bool conduction = params.physics.conduction && params.kappa0 > 0.0;
  // (min is exact, so the reduction gives the same bits with any thread count.)
#pragma omp parallel for schedule(static) reduction(min : courant, accel, cond)
  for (std::size_t i = 0; i < p.n; ++i) {
    const double h = p.h[i];
    if (momentum) {
      courant = std::min(courant, params.courant * h / p.vsig[i]);
      const double ax = p.acc.x()[i], ay = p.acc.y()[i], az = p.acc.z()[i];
      const double a = std::sqrt(ax * ax + ay * ay + az * az);
      if (a > 0.0) accel = std::min(accel, params.acceleration_factor * std::sqrt(h / a));
    }
    // Explicit diffusion: the thermal diffusivity is kappa / (rho c_v) = kappa0 / k_b.
    if (conduction)
      cond = std::min(cond, params.conduction_factor * h * h * params.eos.k_b / params.kappa0);
  }
  const double dt = std::min({params.dt_max, courant, accel, cond});
  return {dt, courant, accel, cond};
}

}  // namespace spinodal
