#include "spinodal/thermostat.hpp"

#include <cmath>

namespace spinodal {

double temperature_sum(const Particles& p, const VdwEos& eos) {
  // Serial sum: the same order on every run, so restarts reproduce to the bit.
  double sum = 0.0;
  for (std::size_t i = 0; i < p.n; ++i) sum += eos.temperature(p.rho[i], p.u[i]);
  return sum;
}

double apply_thermostat(Particles& p, const Params& params, double dt, double T_bar) {
  if (params.thermostat == ThermostatKind::none) return 1.0;
  const VdwEos& eos = params.eos;
  const double T_new = (params.thermostat == ThermostatKind::scaling)
                           ? params.T0
                           : (T_bar - params.T0) * std::exp(-dt / params.tau) + params.T0;
  const double factor = T_new / T_bar;
  for (std::size_t i = 0; i < p.n; ++i) {
    const double T = eos.temperature(p.rho[i], p.u[i]) * factor;
    p.u[i] = eos.internal_energy(p.rho[i], T);
  }
  return factor;
}

}  // namespace spinodal
