// Particle data as structure of arrays.
//
// Vectors are stored component-blocked in one buffer (x[0..N), y[0..N), z[0..N)) so that
// each component is contiguous for the pair loops, and Python can still view the buffer
// as an (N, 3) array with strides (8, 8N) without a copy. Buffers are allocated once;
// reordering copies back into the same memory so those views stay valid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace spinodal {

struct Vec3Array {
  std::vector<double> data;  // 3N values, component-blocked
  std::size_t n = 0;
  void resize(std::size_t n_particles) {
    n = n_particles;
    data.assign(3 * n, 0.0);
  }
  double* x() { return data.data(); }
  double* y() { return data.data() + n; }
  double* z() { return data.data() + 2 * n; }
  const double* x() const { return data.data(); }
  const double* y() const { return data.data() + n; }
  const double* z() const { return data.data() + 2 * n; }
};

struct Particles {
  std::size_t n = 0;
  // State integrated in time.
  Vec3Array pos, vel;
  std::vector<double> mass, u;
  std::vector<std::int64_t> id;  // original index: arrays are kept in cell order
  // Predicted state used during a step (kick-drift-kick).
  Vec3Array vel_pred;
  std::vector<double> u_pred;
  // Derived by the density pass.
  std::vector<double> h, rho, f, P, T, c;
  // Sound speed of the viscosity (Params::viscosity_sound_speed) and the Balsara factor
  // (1 when the switch is off; balsara.hpp).
  std::vector<double> c_visc, balsara;
  // div v and |curl v| from the density pass, for the Balsara switch only (else empty).
  std::vector<double> div_v, curl_v;
  // Derived by the force pass.
  Vec3Array acc;
  std::vector<double> dudt, vsig, drho_dt;
  // (drho/dt)/rho of the step before, for the second-order h prediction (density.hpp).
  std::vector<double> rho_rate_prev;
  // Scratch of the force pass (f P / rho^2 and 1/h per particle), kept to avoid
  // allocating every step.
  std::vector<double> scratch_pf, scratch_inv_h;
  // The force sums of every thread after the first (forces.cpp), six arrays of N each.
  std::vector<double> scratch_thread_sums;

  void resize(std::size_t n_particles);
};

}  // namespace spinodal
