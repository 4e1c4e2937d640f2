// Wendland C4 smoothing kernel in 3D (paper eq. 4, Dehnen & Aly 2012).
//
// W(r, h) = 495 / (32 pi h^3) (1 - q)^6 (1 + 6 q + 35 q^2 / 3),  q = r / h < 1,
// where h is the support radius (the kernel vanishes for r >= h). The transcription
// of eq. 4 prints a "+" between the two factors; the product is meant, and only the
// product integrates to one.
#pragma once

#include <cmath>

namespace spinodal {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kWendlandC4Norm = 495.0 / (32.0 * kPi);
// The smallest neighbour number with a solution h: a particle's own kernel holds
// (4 pi/3) h^3 W(0, h) m = (4 pi/3) kWendlandC4Norm m = 495/24 m = 20.6 m at every h, so the
// criterion (4 pi/3) h^3 rho = N_ngb m (eq. 5) has no root for N_ngb below that.
inline constexpr int kMinNeighbours = 21;

// W(r, h) for 0 <= r; zero outside the support.
inline double wendland_c4(double r, double h) {
  const double q = r / h;
  if (q >= 1.0) return 0.0;
  const double t = 1.0 - q;
  const double t2 = t * t;
  const double t6 = t2 * t2 * t2;
  const double h3 = h * h * h;
  return kWendlandC4Norm / h3 * t6 * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
}

// (dW/dr) / r: the factor F with grad_i W(r_ij, h) = F(r, h) * r_ij. Written without
// the 1/q singularity, since dW/dq = -(56/3) q (1 + 5 q) (1 - q)^5.
inline double wendland_c4_gradient_factor(double r, double h) {
  const double q = r / h;
  if (q >= 1.0) return 0.0;
  const double t = 1.0 - q;
  const double t2 = t * t;
  const double t5 = t2 * t2 * t;
  const double h2 = h * h;
  const double h5 = h2 * h2 * h;
  return -kWendlandC4Norm * (56.0 / 3.0) / h5 * (1.0 + 5.0 * q) * t5;
}

// dW/dr (negative inside the support).
inline double wendland_c4_dr(double r, double h) { return wendland_c4_gradient_factor(r, h) * r; }

// dW/dh at fixed r, needed for the grad-h factor f_i (eq. 7):
// dW/dh = -(3 W + q dW/dq h^-3 * norm) / h.
inline double wendland_c4_dh(double r, double h) {
  const double q = r / h;
  if (q >= 1.0) return 0.0;
  const double t = 1.0 - q;
  const double t2 = t * t;
  const double t5 = t2 * t2 * t;
  const double t6 = t5 * t;
  const double w = t6 * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
  const double dw_dq = -(56.0 / 3.0) * q * (1.0 + 5.0 * q) * t5;
  const double h2 = h * h;
  return -kWendlandC4Norm / (h2 * h2) * (3.0 * w + q * dw_dq);
}

// Value and h-derivative together from r^2 (the density loop's inner call).
struct KernelValueDh {
  double w;
  double dw_dh;
};

inline KernelValueDh wendland_c4_value_dh(double r2, double inv_h) {
  const double q = std::sqrt(r2) * inv_h;
  if (q >= 1.0) return {0.0, 0.0};
  const double t = 1.0 - q;
  const double t2 = t * t;
  const double t5 = t2 * t2 * t;
  const double t6 = t5 * t;
  const double poly = 1.0 + 6.0 * q + (35.0 / 3.0) * q * q;
  const double inv_h3 = inv_h * inv_h * inv_h;
  const double w = kWendlandC4Norm * inv_h3 * t6 * poly;
  const double dw_dq = -(56.0 / 3.0) * q * (1.0 + 5.0 * q) * t5;
  const double dw_dh = -kWendlandC4Norm * inv_h3 * inv_h * (3.0 * t6 * poly + q * dw_dq);
  return {w, dw_dh};
}

}  // namespace spinodal
