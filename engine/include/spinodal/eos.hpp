// Van der Waals equations of state (paper eqs. 12 and 13) in reduced units.
//
//   P = rho k_b T / (1 - b rho) - a rho^2      (mechanic, eq. 12)
//   u = k_b T - a rho                          (caloric, eq. 13; so c_v = k_b)
//
// a = b = 0 gives an ideal gas with P = rho u, i.e. gamma = 2.
#pragma once

#include <algorithm>
#include <cmath>

namespace spinodal {

struct VdwEos {
  double a = 2.0;
  double b = 0.5;
  double k_b = 1.0;

  double temperature(double rho, double u) const { return (u + a * rho) / k_b; }
  double internal_energy(double rho, double T) const { return k_b * T - a * rho; }
  double pressure(double rho, double T) const {
    return rho * k_b * T / (1.0 - b * rho) - a * rho * rho;
  }

  // Adiabatic sound speed squared, c_s^2 = (dP/drho)_s = 2 k_b T/(1 - b rho)^2 - 2 a rho.
  // Negative inside the adiabatic spinodal, where sound does not propagate.
  double sound_speed_sq(double rho, double T) const {
    const double one_minus_b_rho = 1.0 - b * rho;
    return 2.0 * k_b * T / (one_minus_b_rho * one_minus_b_rho) - 2.0 * a * rho;
  }

  // Signal speed for the artificial viscosity (eq. 11) and the Courant condition.
  //
  // We use the adiabatic sound speed of the repulsive part of eq. 12 alone,
  // c_sig = sqrt(2 k_b T) / (1 - b rho). The cohesive term -a rho^2 only lowers
  // (dP/drho)_s, so c_sig >= c_s wherever c_s is real: the time step is never larger
  // than the true Courant limit, and c_sig stays positive and finite inside the
  // spinodal where c_s^2 < 0. For a = b = 0 it is the ideal-gas sound speed.
  double signal_speed(double rho, double T) const {
    return std::sqrt(2.0 * k_b * T) / (1.0 - b * rho);
  }

  // Real part of the adiabatic sound speed: 0 inside the adiabatic spinodal.
  double adiabatic_sound_speed(double rho, double T) const {
    return std::sqrt(std::max(sound_speed_sq(rho, T), 0.0));
  }

  // Gadget-2's sound speed, sqrt(gamma P / rho) (hydra.c), for a pressure P that may be
  // negative in a van der Waals fluid: no sound (0) where P <= 0.
  static double gadget2_sound_speed(double rho, double P, double gamma) {
    return std::sqrt(gamma * std::max(P, 0.0) / rho);
  }

  // The density at which eq. 12 diverges (1/b); +inf for b = 0.
  double max_density() const { return b > 0.0 ? 1.0 / b : INFINITY; }
};

}  // namespace spinodal
