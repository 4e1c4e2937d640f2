// Heat-bath coupling, applied after each full step (paper sec. II B, eqs. 14-16).
//
// T_bar = arithmetic mean of the particle temperatures (eq. 13 assigns each particle
// its T). Time-scale thermostat: T_bar_new = (T_bar - T0) exp(-dt/tau) + T0 (eq. 15);
// scaling thermostat ST (tau -> 0): T_bar_new = T0; pure thermal PT (tau -> inf): nothing.
// Every T_i is then multiplied by T_bar_new / T_bar (eq. 16) and u_i follows from eq. 13.
#pragma once

#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

// The sum of the particles' temperatures (eq. 13), for T_bar.
double temperature_sum(const Particles& p, const VdwEos& eos);

// With T_bar the mean temperature of every particle of the run (of all ranks). Returns
// the factor applied to the temperatures (1 for PT).
double apply_thermostat(Particles& p, const Params& params, double dt, double T_bar);

}  // namespace spinodal
