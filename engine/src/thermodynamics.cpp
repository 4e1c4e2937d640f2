#include "spinodal/thermodynamics.hpp"

#include <cmath>

#include "spinodal/balsara.hpp"
#include "spinodal/errors.hpp"

namespace spinodal {

namespace {

double viscosity_sound_speed(const VdwEos& eos, const Params& params, double rho, double T,
                             double P, double c_sig) {
  switch (params.viscosity_sound_speed) {
    case ViscositySoundSpeed::adiabatic:
      return eos.adiabatic_sound_speed(rho, T);
    case ViscositySoundSpeed::gadget2:
      return VdwEos::gadget2_sound_speed(rho, P, params.gadget_gamma);
    case ViscositySoundSpeed::repulsive:
      break;
  }
  return c_sig;
}

}  // namespace

void update_thermodynamics(Particles& p, const Params& params, const double* u, double time) {
  const VdwEos& eos = params.eos;
  const double rho_max = eos.max_density();
  const long n = static_cast<long>(p.n);
  // The Balsara factors need div v and curl v from this step's density pass.
  const bool balsara = params.balsara && p.div_v.size() == p.n;
  long bad = -1;
#pragma omp parallel for schedule(static) reduction(max : bad)
  for (long i = 0; i < n; ++i) {
    const double rho = p.rho[i];
    const double T = eos.temperature(rho, u[i]);
    p.T[i] = T;
    if (!(rho < rho_max) || !(T > 0.0) || !std::isfinite(T)) {
      bad = std::max(bad, i);
      continue;
    }
    const double P = eos.pressure(rho, T);
    const double c_sig = eos.signal_speed(rho, T);
    p.P[i] = P;
    p.c[i] = c_sig;
    p.c_visc[i] = viscosity_sound_speed(eos, params, rho, T, P, c_sig);
    if (balsara) p.balsara[i] = balsara_factor(p.div_v[i], p.curl_v[i], p.c_visc[i], p.h[i]);
  }
  if (bad < 0) return;
  const double rho = p.rho[bad];
  const double T = p.T[bad];
  if (!std::isfinite(rho))
    throw NumericalFailure(p.ids[bad], "rho", rho, time, "non-finite density");
  if (!(rho < rho_max))
    throw NumericalFailure(p.ids[bad], "rho", rho, time,
                           "density reached the van der Waals limit 1/b");
  if (!std::isfinite(u[bad]))
    throw NumericalFailure(p.ids[bad], "u", u[bad], time, "non-finite internal energy");
  throw NumericalFailure(p.ids[bad], "T", T, time, "non-positive temperature");
}

}  // namespace spinodal
