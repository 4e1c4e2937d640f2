#include "spinodal/density.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "spinodal/kernel.hpp"
#include "spinodal/thread_sums.hpp"

namespace spinodal {

namespace {

// Squared distances and masses of a particle's candidate neighbours. Candidates beyond
// the support contribute zero in density_sum, so the list need not be exact.
struct Candidates {
  std::vector<double> r2;
  std::vector<double> m_store;  // masses, when gathered per particle (slow path)
  const double* m = nullptr;
  std::size_t size() const { return r2.size(); }
};

// The particles within `radius` of a cell's box, with periodic shifts applied, copied
// into contiguous arrays once per cell so that every particle of the cell streams
// through them in a vectorised loop.
struct DensityBuffer {
  std::vector<double> x, y, z, m;
  void clear() {
    x.clear();
    y.clear();
    z.clear();
    m.clear();
  }
};

void fill_buffer(const Particles& p, const CellGrid& grid, int c, double radius,
                 const std::vector<NeighbourCell>& cells, DensityBuffer& buf) {
  buf.clear();
  auto no_reach = [](std::size_t) { return 0.0; };
  grid.for_each_candidate(c, cells, p.pos.x(), p.pos.y(), p.pos.z(), radius, no_reach,
                          [&](std::size_t j, double xj, double yj, double zj) {
                            buf.x.push_back(xj);
                            buf.y.push_back(yj);
                            buf.z.push_back(zj);
                            buf.m.push_back(p.mass[j]);
                          });
}

// Distances from particle i to every buffered particle (vectorised).
void distances_from_buffer(const Particles& p, std::size_t i, const DensityBuffer& buf,
                           Candidates& out) {
  const std::size_t n = buf.x.size();
  out.r2.resize(n);
  out.m = buf.m.data();
  const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
  const double* bx = buf.x.data();
  const double* by = buf.y.data();
  const double* bz = buf.z.data();
  double* r2 = out.r2.data();
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const double dx = xi - bx[k], dy = yi - by[k], dz = zi - bz[k];
    r2[k] = dx * dx + dy * dy + dz * dz;
  }
}

// Slow path for one particle: candidates within `radius` of it, gathered directly.
void gather_candidates(const Particles& p, const CellGrid& grid, std::size_t i, double radius,
                       const std::vector<NeighbourCell>& cells, Candidates& out) {
  out.r2.clear();
  out.m_store.clear();
  const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
  const double R2 = radius * radius;
  for (const NeighbourCell& nc : cells) {
    if (grid.box_gap2(nc, xi, yi, zi) >= R2) continue;
    for (std::size_t j = nc.begin; j < nc.end; ++j) {
      const double dx = xi - p.pos.x()[j] - nc.shift[0];
      const double dy = yi - p.pos.y()[j] - nc.shift[1];
      const double dz = zi - p.pos.z()[j] - nc.shift[2];
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 < R2) {
        out.r2.push_back(r2);
        out.m_store.push_back(p.mass[j]);
      }
    }
  }
  out.m = out.m_store.data();
}

struct DensitySum {
  double rho;
  double drho_dh;
};

// rho(h) and drho/dh over the candidates, branch-free so that it vectorises: the
// factor t = max(1 - q, 0) makes every candidate beyond the support contribute zero.
inline DensitySum density_sum(const Candidates& cand, double h) {
  const double inv_h = 1.0 / h;
  const double* r2 = cand.r2.data();
  const double* m = cand.m;
  const std::size_t n = cand.size();
  double sum_w = 0.0, sum_dh = 0.0;
#pragma omp simd reduction(+ : sum_w, sum_dh)
  for (std::size_t k = 0; k < n; ++k) {
    const double q = std::sqrt(r2[k]) * inv_h;
    const double t = std::max(1.0 - q, 0.0);
    const double t2 = t * t;
    const double t5 = t2 * t2 * t;
    const double w = t5 * t * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
    const double q_dw_dq = -(56.0 / 3.0) * q * q * (1.0 + 5.0 * q) * t5;
    sum_w += m[k] * w;
    sum_dh += m[k] * (3.0 * w + q_dw_dq);
  }
  // W = norm h^-3 w(q); dW/dh = -norm h^-4 (3 w + q dw/dq)  (kernel.hpp).
  const double inv_h3 = inv_h * inv_h * inv_h;
  return {kWendlandC4Norm * inv_h3 * sum_w, -kWendlandC4Norm * inv_h3 * inv_h * sum_dh};
}

enum class SolveStatus { converged, needs_wider_search };

struct HSolution {
  SolveStatus status;
  double h, rho, drho_dh;
  int iterations;
};

// Solve g(h) = (4 pi/3) h^3 rho(h) - N_ngb m_i = 0 on (0, radius). g increases with h
// (h^3 W(r, h) grows with h for the Wendland kernel), so the root is unique; Newton
// steps that leave the bracket fall back to bisection.
HSolution solve_smoothing_length(const Candidates& cand, double h_guess, double mass_target,
                                 double radius, double tolerance) {
  double lo = 0.0, hi = radius;
  bool edge_checked = false;
  double h = std::min(h_guess, radius * (1.0 - 1e-12));
  constexpr double k4pi3 = 4.0 * kPi / 3.0;
  for (int it = 1; it <= 200; ++it) {
    const DensitySum s = density_sum(cand, h);
    const double h3 = h * h * h;
    const double g = k4pi3 * h3 * s.rho - mass_target;
    if (std::abs(g) <= tolerance * mass_target)
      return {SolveStatus::converged, h, s.rho, s.drho_dh, it};
    if (g < 0.0)
      lo = h;
    else
      hi = h;
    const double dg = 4.0 * kPi * h * h * s.rho + k4pi3 * h3 * s.drho_dh;
    double h_new = (dg > 0.0) ? h - g / dg : -1.0;
    if (!(h_new > lo && h_new < hi)) {
      if (g < 0.0 && h_new >= hi && !edge_checked) {
        // Newton points beyond the search radius: is the root inside it at all?
        edge_checked = true;
        const double h_edge = radius * (1.0 - 1e-12);
        const DensitySum se = density_sum(cand, h_edge);
        if (k4pi3 * h_edge * h_edge * h_edge * se.rho < mass_target)
          return {SolveStatus::needs_wider_search, h_edge, se.rho, se.drho_dh, it};
      }
      h_new = 0.5 * (lo + hi);
    }
    if (hi - lo < 1e-14 * hi) {
      if (lo >= radius * (1.0 - 1e-10))
        return {SolveStatus::needs_wider_search, h, s.rho, s.drho_dh, it};
      return {SolveStatus::converged, h, s.rho, s.drho_dh, it};
    }
    h = h_new;
  }
  const DensitySum s = density_sum(cand, h);
  return {SolveStatus::converged, h, s.rho, s.drho_dh, 200};
}

// The particles of a cell and of the cells whose pairs with it it owns (pair_cells) within
// max(cell's largest h, their own h) of the cell's box, shifted and contiguous, with
// their index and the sums the pairs give them (as in the force pass).
struct PairBuffer {
  std::vector<std::size_t> index;
  std::vector<double> x, y, z, m, inv_h, rho, drho_dh;
  void clear() {
    index.clear();
    for (auto* v : {&x, &y, &z, &m, &inv_h}) v->clear();
  }
};

void fill_pair_buffer(const Particles& p, const CellGrid& grid, int c, const double* inv_h,
                      const std::vector<NeighbourCell>& cells, PairBuffer& b) {
  b.clear();
  auto h_of = [&](std::size_t j) { return p.h[j]; };
  grid.for_each_candidate(c, cells, p.pos.x(), p.pos.y(), p.pos.z(), grid.cell_hmax(c), h_of,
                          [&](std::size_t j, double xj, double yj, double zj) {
                            b.index.push_back(j);
                            b.x.push_back(xj);
                            b.y.push_back(yj);
                            b.z.push_back(zj);
                            b.m.push_back(p.mass[j]);
                            b.inv_h.push_back(inv_h[j]);
                          });
  b.rho.assign(b.x.size(), 0.0);
  b.drho_dh.assign(b.x.size(), 0.0);
}

// The kernel sums of one pair from q = r/h: w(q) and 3 w + q dw/dq, in units of
// norm h^-3 and -norm h^-4 (kernel.hpp), branch-free (zero for q >= 1).
struct KernelSums {
  double w, dh;
};
inline KernelSums kernel_sums(double q) {
  const double t = std::max(1.0 - q, 0.0);
  const double t2 = t * t;
  const double t5 = t2 * t2 * t;
  const double w = t5 * t * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
  return {w, 3.0 * w - (56.0 / 3.0) * q * q * (1.0 + 5.0 * q) * t5};
}

// rho_i(h_i) and drho_i/dh_i at the present h of every particle, every pair once: the
// pass that serves almost every step, since h was predicted from continuity. Writes
// p.rho and (in units of -norm h^-4, scaled below) the h derivative into `drho_dh`.
void density_at_present_h(Particles& p, const CellGrid& grid, std::vector<double>& drho_dh,
                          std::vector<double>& thread_sums) {
  const std::size_t n = p.n;
  const int n_cells = grid.n_cells();
  std::vector<double>& inv_h = p.scratch_pf;  // free until the force pass
  inv_h.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) inv_h[i] = 1.0 / p.h[i];
  drho_dh.resize(n);
  int n_threads = 1;
#pragma omp parallel
  {
#pragma omp single
    {
      n_threads = omp_get_num_threads();
      size_thread_sums(thread_sums, n, 2, n_threads);
    }
    const int t = omp_get_thread_num();
    double* const own[2] = {p.rho.data(), drho_dh.data()};
    double* sum_w = thread_sum_array(own, thread_sums, n, 2, 0, t);
    double* sum_dh = thread_sum_array(own, thread_sums, n, 2, 1, t);
    std::vector<NeighbourCell> cells;
    PairBuffer b;
    // Static round-robin chunks: each thread's sums, and so the result, are the same
    // bits on every run with the same number of threads.
#pragma omp for schedule(static, 4)
    for (int c = 0; c < n_cells; ++c) {
      if (grid.cell_begin(c) == grid.cell_end(c)) continue;
      grid.pair_cells(c, cells);
      fill_pair_buffer(p, grid, c, inv_h.data(), cells, b);
      const std::size_t nb = b.x.size();
      const double *bx = b.x.data(), *by = b.y.data(), *bz = b.z.data();
      const double *bm = b.m.data(), *binv_h = b.inv_h.data();
      double *jw = b.rho.data(), *jdh = b.drho_dh.data();
      const std::size_t first = grid.cell_begin(c);
      for (std::size_t i = first; i < grid.cell_end(c); ++i) {
        const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
        const double m_i = p.mass[i], inv_hi = inv_h[i];
        // The self term, W(0, h_i) m_i: w(0) = 1, 3 w + q dw/dq = 3.
        double w_i = m_i, dh_i = 3.0 * m_i;
#pragma omp simd reduction(+ : w_i, dh_i)
        for (std::size_t k = i - first + 1; k < nb; ++k) {
          const double dx = xi - bx[k], dy = yi - by[k], dz = zi - bz[k];
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          const KernelSums si = kernel_sums(r * inv_hi);
          const KernelSums sj = kernel_sums(r * binv_h[k]);
          w_i += bm[k] * si.w;
          dh_i += bm[k] * si.dh;
          jw[k] += m_i * sj.w;
          jdh[k] += m_i * sj.dh;
        }
        jw[i - first] += w_i;
        jdh[i - first] += dh_i;
      }
      for (std::size_t k = 0; k < nb; ++k) {
        sum_w[b.index[k]] += jw[k];
        sum_dh[b.index[k]] += jdh[k];
      }
    }
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int u = 1; u < n_threads; ++u) {
        const double* s = thread_sum_block(thread_sums, n, 2, 0, u);
        p.rho[i] += s[i];
        drho_dh[i] += s[n + i];
      }
      const double inv_h3 = inv_h[i] * inv_h[i] * inv_h[i];
      p.rho[i] *= kWendlandC4Norm * inv_h3;
      drho_dh[i] *= -kWendlandC4Norm * inv_h3 * inv_h[i];
    }
  }
}

}  // namespace

DensityStats compute_density(Particles& p, const CellGrid& grid, int n_ngb, double h_tolerance) {
  // First the sums at the present (predicted) h, pair-symmetric; then a Newton solve,
  // cell by cell, for the particles whose kernel does not yet hold N_ngb masses.
  std::vector<double>& drho_dh = p.scratch_inv_h;  // free until the force pass
  density_at_present_h(p, grid, drho_dh, p.scratch_thread_sums);
  constexpr double k4pi3 = 4.0 * kPi / 3.0;
  long iterations = static_cast<long>(p.n), wide = 0;
  long too_wide = -1;  // a particle whose h would exceed the box
  const int n_cells = grid.n_cells();
  const double box_min = std::min({grid.box()[0], grid.box()[1], grid.box()[2]});
#pragma omp parallel reduction(+ : iterations, wide) reduction(max : too_wide)
  {
    std::vector<NeighbourCell> cells, wide_cells;
    DensityBuffer buf;
    Candidates cand, wide_cand;
#pragma omp for schedule(dynamic, 4)
    for (int c = 0; c < n_cells; ++c) {
      const std::size_t begin = grid.cell_begin(c), end = grid.cell_end(c);
      auto converged = [&](std::size_t i) {
        const double h = p.h[i], target = n_ngb * p.mass[i];
        return std::abs(k4pi3 * h * h * h * p.rho[i] - target) <= h_tolerance * target;
      };
      bool all_converged = true;
      for (std::size_t i = begin; i < end && all_converged; ++i) all_converged = converged(i);
      if (!all_converged) {
        // h was predicted from continuity; the search radius leaves room for it to grow
        // by another 10 % (more is handled by the slow path below).
        const double radius = 1.1 * grid.cell_hmax(c);
        grid.neighbour_cells(c, radius, cells);
        fill_buffer(p, grid, c, radius, cells, buf);
        for (std::size_t i = begin; i < end; ++i) {
          if (converged(i)) continue;
          const double target = n_ngb * p.mass[i];
          // The first Newton step comes free from the sums of the first pass.
          const double h0 = p.h[i], rho0 = p.rho[i];
          const double g = k4pi3 * h0 * h0 * h0 * rho0 - target;
          const double dg = 4.0 * kPi * h0 * h0 * rho0 + k4pi3 * h0 * h0 * h0 * drho_dh[i];
          const double h1 = dg > 0.0 ? std::clamp(h0 - g / dg, 0.5 * h0, 1.5 * h0) : h0;
          distances_from_buffer(p, i, buf, cand);
          HSolution sol = solve_smoothing_length(cand, h1, target, radius, h_tolerance);
          double r_wide = radius;
          while (sol.status == SolveStatus::needs_wider_search && r_wide < box_min) {
            // Rare slow path: this particle's h grew past the cell's search radius. A
            // kernel wider than half the box sees several images of a neighbour (and
            // of itself); neighbour_cells lists every one of them.
            ++wide;
            r_wide = std::min(2.0 * r_wide, box_min);
            grid.neighbour_cells(c, r_wide, wide_cells);
            gather_candidates(p, grid, i, r_wide, wide_cells, wide_cand);
            sol = solve_smoothing_length(wide_cand, sol.h, target, r_wide, h_tolerance);
            iterations += sol.iterations;
          }
          iterations += sol.iterations;
          if (sol.status == SolveStatus::needs_wider_search)
            too_wide = std::max(too_wide, static_cast<long>(i));
          p.h[i] = sol.h;
          p.rho[i] = sol.rho;
          drho_dh[i] = sol.drho_dh;
        }
      }
      for (std::size_t i = begin; i < end; ++i) {
        // Eq. 7; f = 1 for a particle whose density does not depend on h.
        const double denom = 1.0 + p.h[i] / (3.0 * p.rho[i]) * drho_dh[i];
        p.f[i] = (denom > 0.0) ? 1.0 / denom : 1.0;
      }
    }
  }
  return {iterations, wide, too_wide};
}

}  // namespace spinodal
