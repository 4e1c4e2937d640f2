// Gadget-2's Balsara switch (Balsara 1995; Springel 2005, eq. 14; hydra.c): the viscosity
// of a pair is scaled by (f_i + f_j) / 2 with
//
//   f_i = |div v|_i / (|div v|_i + |curl v|_i + 1e-4 c_i / h_i),
//
// so that it acts in compression (f -> 1) and is suppressed in shear (f -> 0). As in
// Gadget-2's density.c, div v and curl v are the SPH estimates at the particle,
//   div v_i  = -(1/rho_i) sum_j m_j v_ij . grad_i W(r_ij, h_i),
//   curl v_i = -(1/rho_i) sum_j m_j v_ij x grad_i W(r_ij, h_i)   (sign immaterial),
// summed in the density pass at the same positions and velocities the forces then use.
// c_i is the viscosity's sound speed and h the support radius (as Gadget-2's h).
#pragma once

namespace spinodal {

inline double balsara_factor(double div_v, double curl_v, double c, double h) {
  const double a = div_v < 0.0 ? -div_v : div_v;
  const double denominator = a + curl_v + 1e-4 * c / h;
  // No compression, no shear and no sound: nothing for the viscosity to do (Gadget-2's
  // limit 0 / small = 0 when c > 0).
  return denominator > 0.0 ? a / denominator : 0.0;
}

}  // namespace spinodal
