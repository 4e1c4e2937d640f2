#include "spinodal/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinodal/conduction.hpp"

namespace spinodal {

ParticleLimits particle_limits(const Particles& p, const Params& params) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  double courant = inf, accel = inf, cond = inf, thermal = inf;
  const bool momentum = params.physics.momentum;
  const bool conduction = params.physics.conduction && params.kappa0 > 0.0;
  // (min is exact, so the reduction gives the same bits with any thread count.)
  const double a_vdw = params.eos.a, k_b = params.eos.k_b;
  const double thermal_factor = params.temperature_factor;
#pragma omp parallel for schedule(static) reduction(min : courant, accel, cond, thermal)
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
    // T = (u + a rho)/k_b (eq. 13) changes at (du/dt + a drho/dt)/k_b: a step may take at
    // most this fraction of T. Near the van der Waals liquid a rho is several times k_b T,
    // so a small relative error in u or rho is a large one in T; a weak viscosity
    // (Gadget-2's sound speed, which vanishes where P <= 0) lets it overshoot T = 0
    // within one step of the other limits (docs/accuracy, stability map).
    if (thermal_factor > 0.0) {
      const double dT_dt = (p.dudt[i] + (momentum ? a_vdw * p.drho_dt[i] : 0.0)) / k_b;
      if (dT_dt != 0.0) thermal = std::min(thermal, thermal_factor * p.T[i] / std::abs(dT_dt));
    }
  }
  return {courant, accel, cond, thermal};
}

TimeStepLimits combine_limits(const ParticleLimits& m, const Params& params, bool rkl2_before) {
  const bool conduction = params.physics.conduction && params.kappa0 > 0.0;
  const double cond = m.conduction_explicit;
  // RKL2 (conduction.hpp) takes conduction steps up to (s^2 + s - 2)/4 times the explicit
  // limit in s stages; `automatic` uses it only where the explicit limit would bind.
  const double hydro = std::min({params.dt_max, m.courant, m.acceleration, m.temperature});
  bool rkl2 = false;
  switch (params.conduction_integrator) {
    case ConductionIntegrator::rkl2:
      rkl2 = conduction;
      break;
    case ConductionIntegrator::automatic:
      rkl2 = conduction && hydro > params.conduction_rkl2_ratio * cond;
      break;
    case ConductionIntegrator::in_force_pass:
      break;
  }
  double cond_limit = rkl2 ? rkl2_max_step(cond, params.conduction_max_stages) : cond;
  if (rkl2 && !rkl2_before) cond_limit = std::min(cond_limit, 2.0 * cond);
  const double dt = std::min(hydro, cond_limit);
  return {dt, m.courant, m.acceleration, cond_limit, m.temperature, cond, rkl2};
}

TimeStepLimits next_time_step(const Particles& p, const Params& params, bool rkl2_before) {
  return combine_limits(particle_limits(p, params), params, rkl2_before);
}

}  // namespace spinodal
