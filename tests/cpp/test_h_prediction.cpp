// The h prediction from continuity (density.hpp's predicted_h) against a density history
// known in closed form: ln rho(t) = ln rho0 + a t + b t^2, so that h^3 rho = const gives
// ln h(t) exactly. The second-order prediction is exact for it (to round-off); the
// first-order one misses by b dt^2 / 3 in ln h, which the test checks with its sign.
#include <cmath>

#include "check.hpp"
#include "spinodal/density.hpp"

namespace {

constexpr double a = -0.8, b = 2.5, h0 = 0.1;
double log_rho(double t) { return std::log(0.7) + a * t + b * t * t; }
double h_exact(double t) { return h0 * std::exp(-(log_rho(t) - log_rho(0.0)) / 3.0); }
double rate(double t) { return a + 2.0 * b * t; }  // (drho/dt)/rho

}  // namespace

int main() {
  const double t = 0.4, dt = 2e-3, dt_prev = 1.5e-3;
  const double h_now = h_exact(t), want = h_exact(t + dt);

  const double second = spinodal::predicted_h(h_now, rate(t), rate(t - dt_prev), dt, dt_prev);
  check::near(std::log(second / want), 0.0, 1e-14, "second order: exact for quadratic ln rho");

  const double first = spinodal::predicted_h(h_now, rate(t), 0.0, dt, 0.0);
  check::near(std::log(first / want), b * dt * dt / 3.0, 1e-14,
              "first order (dt_prev = 0): misses by b dt^2 / 3 in ln h");

  // After a step cut short (to land on an output time) the rate's change is not used: its
  // scatter over a short step would dominate. Nor is a correction beyond |g|.
  const double g_now = rate(t), g_before = rate(t - 1e-6);
  check::near(spinodal::predicted_h(h_now, g_now, g_before, dt, 1e-6), first, 1e-15,
              "a previous step shorter than dt / 2: first order");
  const double jumpy = spinodal::predicted_h(h0, 1.0, -50.0, dt, dt);
  check::near(std::log(jumpy / h0), -dt / 3.0 * 2.0, 1e-15,
              "a correction beyond |g| is clamped to |g| (twice the first-order change)");

  // A compressing fluid (rate > 0) has shrinking kernels, and an expanding one growing.
  check::truth(spinodal::predicted_h(h0, 1.0, 1.0, dt, dt_prev) < h0, "compression shrinks h");
  check::truth(spinodal::predicted_h(h0, -1.0, -1.0, dt, dt_prev) > h0, "expansion grows h");
  return check::report("test_h_prediction");
}
