#include "spinodal/conduction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinodal/slot_sums.hpp"

namespace spinodal {

int rkl2_stages(double dt, double dt_explicit) {
  if (!std::isfinite(dt_explicit)) return 0;
  // The smallest s with dt <= dt_explicit (s^2 + s - 2)/4 (Meyer et al. 2012, eq. 18).
  const double ratio = dt / dt_explicit;
  int s = static_cast<int>(std::ceil(0.5 * (-1.0 + std::sqrt(9.0 + 16.0 * ratio))));
  s = std::max(s, 2);
  while (rkl2_max_step(dt_explicit, s) < dt) ++s;  // round-off at the boundary
  return s;
}

double rkl2_max_step(double dt_explicit, int stages) {
  return dt_explicit * (stages * stages + stages - 2) / 4.0;
}

void ConductionStepper::rate(const Particles& p, const Params& params, const double* u,
                             double* dudt) {
  const std::size_t n = p.n;
  const double a = params.eos.a, inv_k_b = 1.0 / params.eos.k_b;
  temperature_.resize(n);
  double* T = temperature_.data();
  const double* m = p.mass.data();
  // One list per slot of the force pass that recorded them, swept into that slot's sums
  // and added in slot order (slot_sums.hpp): the same bits for any number of threads.
  const int slots = static_cast<int>(pairs_.lists.size());
  const bool repeats = pairs_.repeats;
  if (slots == 0) {  // no pairs recorded
    std::fill(dudt, dudt + n, 0.0);
    return;
  }
  size_slot_sums(sums_, n, 1, slots);
  double* const own[1] = {dudt};
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) T[i] = (u[i] + a * p.rho[i]) * inv_k_b;  // eq. 13
#pragma omp for schedule(dynamic, 1)
    for (int slot = 0; slot < slots; ++slot) {
      double* s = slot_sum_array(own, sums_, n, 1, 0, slot);
      const ConductionPairs::List& list = pairs_.lists[static_cast<std::size_t>(slot)];
      const std::uint32_t* pj = list.j.data();
      const float* pc = list.c.data();
      const std::uint32_t *row_i = list.row_i.data(), *row_end = list.row_end.data();
      const std::size_t rows = list.row_i.size();
      std::size_t begin = 0;
      for (std::size_t r = 0; r < rows; ++r) {
        const std::uint32_t i = row_i[r];
        const std::size_t end = row_end[r];
        const double T_i = T[i], m_i = m[i];
        double sum_i = 0.0;
        if (!repeats) {
          // The j of a row are distinct: the scatter to s[j] vectorises.
#pragma omp simd reduction(+ : sum_i)
          for (std::size_t k = begin; k < end; ++k) {
            const std::uint32_t j = pj[k];
            const double q = static_cast<double>(pc[k]) * (T_i - T[j]);
            sum_i += m[j] * q;
            s[j] -= m_i * q;
          }
        } else {
          for (std::size_t k = begin; k < end; ++k) {
            const std::uint32_t j = pj[k];
            const double q = static_cast<double>(pc[k]) * (T_i - T[j]);
            sum_i += m[j] * q;
            s[j] -= m_i * q;
          }
        }
        s[i] += sum_i;
        begin = end;
      }
    }
    // (The implicit barrier of the loop: every slot's sums are complete.)
    fold_slot_sums(own, sums_, n, 1, 1, slots);
  }
}

int ConductionStepper::increment(const Particles& p, const Params& params, double dt,
                                 const double* u, const double* source, double* du,
                                 const ConductionSync* sync) {
  if (!(params.physics.conduction && params.kappa0 > 0.0)) return 0;
  // The explicit limit at the present smoothing lengths (timestep.cpp has the reason).
  double h_min = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) reduction(min : h_min)
  for (std::size_t i = 0; i < p.n; ++i) h_min = std::min(h_min, p.h[i]);
  if (sync) h_min = sync->global_min(h_min);
  const double dt_explicit =
      params.conduction_factor * h_min * h_min * params.eos.k_b / params.kappa0;
  const int s = rkl2_stages(dt, dt_explicit);
  if (s == 0 || !(dt > 0.0)) return 0;
  const std::size_t n = p.n;
  for (auto* v : {&y0_, &y_prev_, &y_prev2_, &l0_, &l_}) v->resize(n);
  double *y0 = y0_.data(), *y1 = y_prev_.data(), *y2 = y_prev2_.data();
  double *l0 = l0_.data(), *l = l_.data();
  std::copy(u, u + p.n, y0);
  // L(Y) = conduction rate + the constant source (the rest of du/dt).
  auto full_rate = [&](double* y, double* out) {
    if (sync) sync->ghost_values(y);
    rate(p, params, y, out);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) out[i] += source[i];
  };
  full_rate(y0, l0);
  // RKL2 coefficients (Meyer et al. 2012, eqs. 16-17): b_0 = b_1 = b_2 = 1/3,
  // b_j = (j^2 + j - 2) / (2 j (j + 1)), a_j = 1 - b_j, w_1 = 4 / (s^2 + s - 2).
  auto b_of = [](int j) { return j <= 2 ? 1.0 / 3.0 : (j * j + j - 2.0) / (2.0 * j * (j + 1.0)); };
  const double w1 = 4.0 / (s * s + s - 2.0);
  // Stage 1: Y_1 = Y_0 + mu~_1 dt L(Y_0), mu~_1 = b_1 w_1. (y2 holds Y_{j-2}, y1 Y_{j-1}.)
  const double mu1 = b_of(1) * w1 * dt;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    y2[i] = y0[i];
    y1[i] = y0[i] + mu1 * l0[i];
  }
  for (int j = 2; j <= s; ++j) {
    full_rate(y1, l);
    const double mu = (2.0 * j - 1.0) / j * b_of(j) / b_of(j - 1);
    const double nu = -(j - 1.0) / j * b_of(j) / b_of(j - 2);
    const double mu_t = mu * w1;
    const double gamma_t = -(1.0 - b_of(j - 1)) * mu_t;
    const double c0 = 1.0 - mu - nu;
    // Y_j = mu Y_{j-1} + nu Y_{j-2} + (1 - mu - nu) Y_0 + mu~ dt L(Y_{j-1}) + gamma~ dt L(Y_0),
    // written over Y_{j-2}, which is no longer needed; then the two swap names.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      y2[i] = mu * y1[i] + nu * y2[i] + c0 * y0[i] + dt * (mu_t * l[i] + gamma_t * l0[i]);
    std::swap(y1, y2);
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) du[i] = y1[i] - y0[i] - dt * source[i];
  return s;
}

std::size_t ConductionStepper::memory_bytes() const {
  std::size_t bytes = pairs_.memory_bytes();
  for (const auto* v : {&temperature_, &sums_, &y0_, &y_prev_, &y_prev2_, &l0_, &l_})
    bytes += v->capacity() * sizeof(double);
  return bytes;
}

}  // namespace spinodal
