// The optimised density and force loops against a brute-force O(N^2) sum over all
// particles and all 27 periodic images, on a random set with varied h, masses and
// velocities in a non-cubic box. They must agree to round-off. A second, sparse set has
// kernels wider than half the box, which see several images of a neighbour and of
// themselves (h < L keeps every contributing image among the 27).
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "check.hpp"
#include "spinodal/kernel.hpp"
#include "spinodal/pair_physics.hpp"
#include "spinodal/simulation.hpp"

using namespace spinodal;

// n random particles of mean density ~0.3 in `box`; returns the largest h / box edge.
// (Random sets cluster: a small excluded volume b keeps the densest clusters legal.)
// Conduction is checked both inside the force pass and as the RKL2 stepper's rate
// (conduction.hpp), which must agree with the same brute-force sum.
double compare_with_brute_force(std::size_t n, int n_ngb, const std::array<double, 3>& box,
                                unsigned seed, double vdw_b, ConductionIntegrator integrator) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<double> pos(3 * n), vel(3 * n), mass(n), u(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      pos[3 * i + d] = uni(rng) * box[d];
      vel[3 * i + d] = 0.5 * (uni(rng) - 0.5);
    }
    mass[i] = (1.0 + uni(rng)) * 0.2 * box[0] * box[1] * box[2] / n;  // random sets cluster
    u[i] = 1.0 + 0.5 * uni(rng);
  }
  Params params;
  params.n_ngb = n_ngb;
  params.eos.b = vdw_b;
  params.thermostat = ThermostatKind::none;
  params.threads = 2;
  params.conduction_integrator = integrator;
  Simulation sim(n, pos.data(), vel.data(), mass.data(), u.data(), box, params);
  const Particles& p = sim.particles();

  // Brute force with the engine's smoothing lengths (internal order).
  auto for_each_image = [&](std::size_t i, std::size_t j, auto&& body) {
    for (int ix = -1; ix <= 1; ++ix)
      for (int iy = -1; iy <= 1; ++iy)
        for (int iz = -1; iz <= 1; ++iz) {
          const double dx = p.pos.x()[i] - p.pos.x()[j] - ix * box[0];
          const double dy = p.pos.y()[i] - p.pos.y()[j] - iy * box[1];
          const double dz = p.pos.z()[i] - p.pos.z()[j] - iz * box[2];
          body(dx, dy, dz);
        }
  };
  double h_min = 1e9, h_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    h_min = std::min(h_min, p.h[i]);
    h_max = std::max(h_max, p.h[i]);
    double rho = 0.0, drho_dh = 0.0;
    for (std::size_t j = 0; j < n; ++j)
      for_each_image(i, j, [&](double dx, double dy, double dz) {
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        rho += p.mass[j] * wendland_c4(r, p.h[i]);
        drho_dh += p.mass[j] * wendland_c4_dh(r, p.h[i]);
      });
    check::near(p.rho[i], rho, 1e-11 * rho, "density vs brute force");
    const double f = 1.0 / (1.0 + p.h[i] / (3.0 * rho) * drho_dh);
    check::near(p.f[i], f, 1e-9 * f, "grad-h factor vs brute force");
    const double mass_in_kernel = 4.0 * kPi / 3.0 * std::pow(p.h[i], 3) * rho;
    check::near(mass_in_kernel, params.n_ngb * p.mass[i],
                params.h_tolerance * params.n_ngb * p.mass[i], "neighbour criterion");
  }
  check::truth(h_max > 1.2 * h_min, "the set has varied smoothing lengths");

  double acc_scale = 0.0;
  for (std::size_t k = 0; k < 3 * n; ++k) acc_scale = std::max(acc_scale, std::abs(p.acc.data[k]));
  double dudt_scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) dudt_scale = std::max(dudt_scale, std::abs(p.dudt[i]));
  const bool rkl2 = integrator == ConductionIntegrator::rkl2;
  std::vector<double> cond_rate(n, 0.0), cond_du(n, 0.0);
  // With RKL2 the force pass at construction recorded the conduction pairs.
  ConductionStepper& stepper = sim.conduction();
  if (rkl2) {
    stepper.rate(p, params, p.u.data(), cond_rate.data());
  }
  std::vector<double> bf_dudt(n);
  double cond_scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) cond_scale = std::max(cond_scale, std::abs(cond_rate[i]));
  if (rkl2) check::truth(cond_scale > 0.0, "the conduction rate is not zero");
  for (std::size_t i = 0; i < n; ++i) {
    double a[3] = {0, 0, 0}, dudt = 0.0, dudt_cond = 0.0;
    const double pf_i = p.f[i] * p.P[i] / (p.rho[i] * p.rho[i]);
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double pf_j = p.f[j] * p.P[j] / (p.rho[j] * p.rho[j]);
      for_each_image(i, j, [&](double dx, double dy, double dz) {
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (r >= std::max(p.h[i], p.h[j])) return;
        const double Fi = wendland_c4_gradient_factor(r, p.h[i]);
        const double Fj = wendland_c4_gradient_factor(r, p.h[j]);
        const double Fbar = 0.5 * (Fi + Fj);
        const double vr = (p.vel.x()[i] - p.vel.x()[j]) * dx + (p.vel.y()[i] - p.vel.y()[j]) * dy +
                          (p.vel.z()[i] - p.vel.z()[j]) * dz;
        // Written out again from the equations, not through pair_physics.hpp.
        double s = -p.mass[j] * (pf_i * Fi + pf_j * Fj);
        dudt += pf_i * p.mass[j] * Fi * vr;
        if (vr < 0.0) {
          const double w = vr / r;
          // The viscosity's sound speed and Balsara factors as the engine has them (the
          // defaults: Gadget-2's; tests/python checks both against their formulas).
          const double pi = -params.alpha_visc * (p.c_visc[i] + p.c_visc[j] - 3.0 * w) * w /
                            (2.0 * 0.5 * (p.rho[i] + p.rho[j])) * 0.5 *
                            (p.balsara[i] + p.balsara[j]);
          s -= p.mass[j] * pi * Fbar;
          dudt += 0.5 * p.mass[j] * pi * Fbar * vr;
        }
        const double ki = params.kappa0 * p.rho[i], kj = params.kappa0 * p.rho[j];
        dudt_cond += p.mass[j] / (p.rho[i] * p.rho[j]) * (ki + kj) * (p.T[i] - p.T[j]) * Fbar;
        a[0] += s * dx;
        a[1] += s * dy;
        a[2] += s * dz;
      });
    }
    check::near(p.acc.x()[i], a[0], 1e-11 * acc_scale, "acc x vs brute force");
    check::near(p.acc.y()[i], a[1], 1e-11 * acc_scale, "acc y vs brute force");
    check::near(p.acc.z()[i], a[2], 1e-11 * acc_scale, "acc z vs brute force");
    bf_dudt[i] = dudt;
    if (rkl2) {
      // (The coefficients are stored in single precision: conduction_pairs.hpp.)
      check::near(cond_rate[i], dudt_cond, 1e-6 * cond_scale,
                  "RKL2 conduction rate vs brute force");
    } else {
      check::near(p.dudt[i], dudt + dudt_cond, 1e-11 * dudt_scale, "du/dt vs brute force");
    }
  }
  if (rkl2) {
    // The force pass's du/dt holds the RKL2 change over the first step, divided by it, with
    // the rest of du/dt (the brute force's) as the source (conduction.hpp).
    stepper.increment(p, params, sim.dt_next(), p.u.data(), bf_dudt.data(), cond_du.data());
    for (std::size_t i = 0; i < n; ++i)
      check::near(p.dudt[i] - cond_du[i] / sim.dt_next(), bf_dudt[i], 1e-11 * dudt_scale,
                  "du/dt without conduction vs brute force");
  }
  return h_max / std::min({box[0], box[1], box[2]});
}

int main() {
  // n_ngb well above the self term (20.6 m_i) of the Wendland C4 kernel.
  for (auto integrator : {ConductionIntegrator::in_force_pass, ConductionIntegrator::rkl2}) {
    const double dense = compare_with_brute_force(800, 100, {1.0, 0.8, 1.2}, 7, 0.5, integrator);
    check::truth(dense < 0.5, "the dense set's kernels are narrower than half the box");
    const double sparse = compare_with_brute_force(100, 60, {1.0, 0.9, 1.1}, 3, 0.05, integrator);
    check::truth(sparse > 0.5 && sparse < 1.0, "the sparse set's kernels span 0.5 to 1 box");
  }
  return check::report("test_brute_force");
}
