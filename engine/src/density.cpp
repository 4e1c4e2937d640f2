#include "spinodal/density.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "spinodal/density_pairs.hpp"
#include "spinodal/kernel.hpp"
#include "spinodal/mpi/ghost_cells.hpp"
#include "spinodal/pair_select.hpp"

namespace spinodal {

namespace {

// The Newton solve's first candidates: those within this factor of the larger of the
// predicted h and the first Newton estimate (h grows by more in one step only rarely).
constexpr double kNearMargin = 1.1;

// Squared distances and masses of a particle's candidate neighbours. Candidates beyond
// the support contribute zero in density_sum, so the list need not be exact.
// The arrays only grow: `count` entries are in use.
struct Candidates {
  std::vector<double> r2;
  std::vector<double> m_store;  // masses, when copied (near lists, slow path)
  const double* m = nullptr;
  std::vector<std::uint32_t> index;  // their places in the cell's buffer (near lists)
  std::size_t count = 0;
  std::size_t size() const { return count; }
};

// The particles within `radius` of a cell's box, with periodic shifts applied, copied
// into contiguous arrays once per cell so that every particle of the cell streams
// through them in a vectorised loop.
// With velocities, for the velocity gradient of the particles the Newton solve moves.
struct DensityBuffer {
  std::vector<double> x, y, z, m, vx, vy, vz;
  void clear() {
    for (auto* v : {&x, &y, &z, &m, &vx, &vy, &vz}) v->clear();
  }
};

void fill_buffer(const Particles& p, const CellGrid& grid, int c, double radius,
                 const std::vector<NeighbourCell>& cells, bool velocity, DensityBuffer& buf) {
  buf.clear();
  auto no_reach = [](std::size_t) { return 0.0; };
  grid.for_each_candidate(c, cells, p.pos.x(), p.pos.y(), p.pos.z(), radius, no_reach,
                          [&](std::size_t j, double xj, double yj, double zj) {
                            buf.x.push_back(xj);
                            buf.y.push_back(yj);
                            buf.z.push_back(zj);
                            buf.m.push_back(p.mass[j]);
                            if (velocity) {
                              buf.vx.push_back(p.vel_pred.x()[j]);
                              buf.vy.push_back(p.vel_pred.y()[j]);
                              buf.vz.push_back(p.vel_pred.z()[j]);
                            }
                          });
}

// Distances from particle i to every buffered particle (vectorised).
void distances_from_buffer(const Particles& p, std::size_t i, const DensityBuffer& buf,
                           Candidates& out) {
  const std::size_t n = buf.x.size();
  if (out.r2.size() < n) out.r2.resize(n);
  out.count = n;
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

// The buffered particles within `radius` of particle i, with their places in the buffer:
// the few hundred a Newton solve near the predicted h needs, out of the thousands of the
// cell's buffer (pair_select.hpp's select_near, by the form `path`).
void near_candidates(const Particles& p, std::size_t i, const DensityBuffer& buf, double radius,
                     SelectPath path, Candidates& near) {
  const std::size_t n = buf.x.size();
  if (near.r2.size() < n) {
    near.r2.resize(n);
    near.m_store.resize(n);
    near.index.resize(n);
  }
  near.count = select_near(path, p.pos.x()[i], p.pos.y()[i], p.pos.z()[i], radius * radius,
                           buf.x.data(), buf.y.data(), buf.z.data(), buf.m.data(), n,
                           near.r2.data(), near.m_store.data(), near.index.data());
  near.m = near.m_store.data();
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
  out.count = out.r2.size();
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

// div v_i and |curl v_i| (balsara.hpp) from the sums of m_j gradient_shape(q) times
// v_ij . r_ij and v_ij x r_ij over the neighbours, at the particle's final h.
inline void store_velocity_gradient(Particles& p, std::size_t i, double div, double cx, double cy,
                                    double cz) {
  const double inv_h = 1.0 / p.h[i], inv_h2 = inv_h * inv_h;
  const double scale = kWendlandC4Norm * (56.0 / 3.0) * inv_h2 * inv_h2 * inv_h / p.rho[i];
  p.div_v[i] = scale * div;
  p.curl_v[i] = scale * std::sqrt(cx * cx + cy * cy + cz * cz);
}

// div v_i and |curl v_i| of one particle at its final h, from every image of its
// neighbours in `cells` (which must cover h): the slow path for the particles the Newton
// solve moved past the cell's buffer, whose sums from the pair pass belong to the
// predicted h. Only h_i enters (grad_i W(r_ij, h_i)), so nothing else changes.
void velocity_gradient_of(Particles& p, const CellGrid& grid, std::size_t i,
                          const std::vector<NeighbourCell>& cells) {
  const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
  const double vxi = p.vel_pred.x()[i], vyi = p.vel_pred.y()[i], vzi = p.vel_pred.z()[i];
  const double h = p.h[i], inv_h = 1.0 / h;
  double div = 0.0, cx = 0.0, cy = 0.0, cz = 0.0;
  for (const NeighbourCell& nc : cells) {
    if (grid.box_gap2(nc, xi, yi, zi) >= h * h) continue;
    for (std::size_t j = nc.begin; j < nc.end; ++j) {
      const double dx = xi - p.pos.x()[j] - nc.shift[0];
      const double dy = yi - p.pos.y()[j] - nc.shift[1];
      const double dz = zi - p.pos.z()[j] - nc.shift[2];
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (!(r < h)) continue;  // also the particle itself (r = 0 adds nothing anyway)
      const double dvx = vxi - p.vel_pred.x()[j], dvy = vyi - p.vel_pred.y()[j];
      const double dvz = vzi - p.vel_pred.z()[j];
      const double g = p.mass[j] * gradient_shape(r * inv_h);
      div += g * (dvx * dx + dvy * dy + dvz * dz);
      cx += g * (dvy * dz - dvz * dy);
      cy += g * (dvz * dx - dvx * dz);
      cz += g * (dvx * dy - dvy * dx);
    }
  }
  store_velocity_gradient(p, i, div, cx, cy, cz);
}

// The same from the cell's buffer (which holds every neighbour of the particle within its
// final h) at the places `index`, vectorised: the Newton solve's usual case.
void velocity_gradient_from_buffer(Particles& p, std::size_t i, const DensityBuffer& buf,
                                   const std::uint32_t* idx, std::size_t n) {
  const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
  const double vxi = p.vel_pred.x()[i], vyi = p.vel_pred.y()[i], vzi = p.vel_pred.z()[i];
  const double inv_h = 1.0 / p.h[i];
  const double *bx = buf.x.data(), *by = buf.y.data(), *bz = buf.z.data(), *bm = buf.m.data();
  const double *bvx = buf.vx.data(), *bvy = buf.vy.data(), *bvz = buf.vz.data();
  double div = 0.0, cx = 0.0, cy = 0.0, cz = 0.0;
#pragma omp simd reduction(+ : div, cx, cy, cz)
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t k = idx[s];
    const double dx = xi - bx[k], dy = yi - by[k], dz = zi - bz[k];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double dvx = vxi - bvx[k], dvy = vyi - bvy[k], dvz = vzi - bvz[k];
    // Zero beyond the support (gradient_shape) and for the particle itself (dx = 0).
    const double g = bm[k] * gradient_shape(r * inv_h);
    div += g * (dvx * dx + dvy * dy + dvz * dz);
    cx += g * (dvy * dz - dvz * dy);
    cy += g * (dvz * dx - dvx * dz);
    cz += g * (dvx * dy - dvy * dx);
  }
  store_velocity_gradient(p, i, div, cx, cy, cz);
}

// Per-thread scratch of the Newton solves, and what they count.
struct SolveScratch {
  std::vector<NeighbourCell> wide_cells;
  Candidates cand, near, wide_cand;
};
struct SolveCounts {
  long iterations = 0, wide = 0;
  bool too_wide = false;  // the h for n_ngb neighbours would exceed the box
};

// h_i, rho_i and drho_i/dh_i (with velocity_gradient also div v and curl v) of particle
// i of cell c, whose sums at the predicted h missed the tolerance: Newton over the near
// candidates in the cell's buffer (within `radius` of the cell), over the whole buffer if
// h grows past them, and over ever wider searches in the rare case that it grows past
// the buffer.
SolveCounts solve_particle(Particles& p, const CellGrid& grid, int c, std::size_t i, double radius,
                           const DensityBuffer& buf, int n_ngb, double h_tolerance, SelectPath path,
                           bool velocity_gradient, std::vector<double>& drho_dh, SolveScratch& s) {
  constexpr double k4pi3 = 4.0 * kPi / 3.0;
  const double box_min = std::min({grid.box()[0], grid.box()[1], grid.box()[2]});
  SolveCounts n;
  const double target = n_ngb * p.mass[i];
  // The first Newton step comes free from the sums of the first pass.
  const double h0 = p.h[i], rho0 = p.rho[i];
  const double g = k4pi3 * h0 * h0 * h0 * rho0 - target;
  const double dg = 4.0 * kPi * h0 * h0 * rho0 + k4pi3 * h0 * h0 * h0 * drho_dh[i];
  const double h1 = dg > 0.0 ? std::clamp(h0 - g / dg, 0.5 * h0, 1.5 * h0) : h0;
  // The root lies close to h1: solve first over the candidates within a margin
  // of it (a few hundred), and over the whole buffer only if h must grow past it.
  const double r_near = std::min(radius, kNearMargin * std::max(h0, h1));
  near_candidates(p, i, buf, r_near, path, s.near);
  HSolution sol = solve_smoothing_length(s.near, h1, target, r_near, h_tolerance);
  bool from_near = true;
  if (sol.status == SolveStatus::needs_wider_search && r_near < radius) {
    n.iterations += sol.iterations;
    distances_from_buffer(p, i, buf, s.cand);
    sol = solve_smoothing_length(s.cand, sol.h, target, radius, h_tolerance);
    from_near = false;
  }
  double r_wide = radius;
  while (sol.status == SolveStatus::needs_wider_search && r_wide < box_min) {
    // Rare slow path: this particle's h grew past the cell's search radius. A
    // kernel wider than half the box sees several images of a neighbour (and
    // of itself); neighbour_cells lists every one of them.
    ++n.wide;
    r_wide = std::min(2.0 * r_wide, box_min);
    grid.neighbour_cells(c, r_wide, s.wide_cells);
    gather_candidates(p, grid, i, r_wide, s.wide_cells, s.wide_cand);
    sol = solve_smoothing_length(s.wide_cand, sol.h, target, r_wide, h_tolerance);
    n.iterations += sol.iterations;
  }
  n.iterations += sol.iterations;
  if (sol.status == SolveStatus::needs_wider_search) n.too_wide = true;
  p.h[i] = sol.h;
  p.rho[i] = sol.rho;
  drho_dh[i] = sol.drho_dh;
  if (velocity_gradient) {
    if (r_wide > radius) {
      velocity_gradient_of(p, grid, i, s.wide_cells);
    } else {
      if (!from_near) {  // every place in the buffer
        s.near.count = s.cand.size();
        std::iota(s.near.index.begin(), s.near.index.begin() + s.near.count, 0U);
      }
      velocity_gradient_from_buffer(p, i, buf, s.near.index.data(), s.near.count);
    }
  }
  return n;
}

}  // namespace

DensityStats compute_density(Particles& p, const CellGrid& grid, int n_ngb, double h_tolerance,
                             int sum_slots, SelectPath path, bool velocity_gradient,
                             const unsigned char* ghost) {
  // First the sums at the present (predicted) h, pair-symmetric; then a Newton solve,
  // cell by cell, for the particles whose kernel does not yet hold N_ngb masses.
  std::vector<double>& drho_dh = p.scratch_inv_h;  // free until the force pass
  const GhostCells ghost_cells(grid, ghost);
  density_at_present_h(p, grid, drho_dh, velocity_gradient, ghost_cells, sum_slots, path);
  constexpr double k4pi3 = 4.0 * kPi / 3.0;
  long iterations = static_cast<long>(p.n), wide = 0;
  long too_wide = -1;  // a particle whose h would exceed the box
  const int n_cells = grid.n_cells();
#pragma omp parallel reduction(+ : iterations, wide) reduction(max : too_wide)
  {
    std::vector<NeighbourCell> cells;
    DensityBuffer buf;
    SolveScratch scratch;
#pragma omp for schedule(dynamic, 4)
    for (int c = 0; c < n_cells; ++c) {
      const std::size_t begin = grid.cell_begin(c), end = grid.cell_end(c);
      // A ghost (mpi/halo.hpp) is solved by its owner: never here.
      auto converged = [&](std::size_t i) {
        if (ghost != nullptr && ghost[i]) return true;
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
        fill_buffer(p, grid, c, radius, cells, velocity_gradient, buf);
        for (std::size_t i = begin; i < end; ++i) {
          if (converged(i)) continue;
          const SolveCounts n = solve_particle(p, grid, c, i, radius, buf, n_ngb, h_tolerance, path,
                                               velocity_gradient, drho_dh, scratch);
          iterations += n.iterations;
          wide += n.wide;
          if (n.too_wide) too_wide = std::max(too_wide, static_cast<long>(i));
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
