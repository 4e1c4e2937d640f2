#include "spinodal/forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "spinodal/kernel.hpp"
#include "spinodal/mpi/ghost_cells.hpp"
#include "spinodal/pair_physics.hpp"
#include "spinodal/pair_select.hpp"
#include "spinodal/thread_sums.hpp"

namespace spinodal {

namespace {

// Where one thread adds its sums: the particle arrays for thread 0, scratch for the
// others (summed into the particle arrays at the end of the pass).
struct ForceSums {
  double *ax, *ay, *az, *dudt, *div, *vsig;
};

// The particles of one cell and of the cells whose pairs with it it owns (pair_cells),
// restricted to those that can interact with some particle of the cell (within the
// larger of the cell's largest h and their own h of the cell's box), shifted to the
// right periodic image and copied into contiguous arrays: every particle of the cell
// then streams through them in one long vectorised loop. The cell's own particles come
// first, in order. The a*, dudt, div and vsig arrays collect what the pairs give to the
// buffered particles, added to their sums once the cell is done.
struct ForceBuffer {
  std::vector<std::size_t> index;
  std::vector<std::uint32_t> index32;  // the same, for the recorded conduction pairs
  std::vector<double> x, y, z, vx, vy, vz, m, h2, inv_h, rho, inv_rho, pf, c, c_visc, balsara, T;
  std::vector<double> ax, ay, az, dudt, div, vsig;
  // One row's interacting pairs (pair_select.hpp): their places in the buffer, and what
  // each gives to its j (added to the sums above after the row), packed in the same order.
  std::vector<std::uint32_t> sel, sel_j;  // sel_j: their particle indices (RKL2 record)
  std::vector<double> row_ax, row_ay, row_az, row_dudt, row_div, row_vsig;
  std::vector<double> cond;  // conduction coefficients of one row (RKL2)
  void clear() {
    index.clear();
    index32.clear();
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &m, &h2, &inv_h, &rho, &inv_rho, &pf, &c, &c_visc,
                    &balsara, &T})
      v->clear();
  }
  // Zeroes the sums, and sizes the row arrays for the longest row (whole vectors of 8).
  void zero_sums() {
    for (auto* v : {&ax, &ay, &az, &dudt, &div, &vsig}) v->assign(x.size(), 0.0);
    const std::size_t row = x.size() + 8;
    if (sel.size() < row) {
      sel.resize(row);
      sel_j.resize(row);
      for (auto* v : {&row_ax, &row_ay, &row_az, &row_dudt, &row_div, &row_vsig, &cond})
        v->resize(row);
    }
  }
};

void fill_buffer(const Particles& p, const CellGrid& grid, int cell,
                 const std::vector<NeighbourCell>& cells, const double* pf, const double* inv_h,
                 const GhostCells& ghost_cells, ForceBuffer& b) {
  b.clear();
  auto h_of = [&](std::size_t j) { return p.h[j]; };
  const std::size_t begin = grid.cell_begin(cell), end = grid.cell_end(cell);
  grid.for_each_candidate(cell, cells, p.pos.x(), p.pos.y(), p.pos.z(), grid.cell_hmax(cell), h_of,
                          [&](std::size_t j, double xj, double yj, double zj) {
                            if (!ghost_cells.keeps(cell, j, begin, end)) return;
                            b.index.push_back(j);
                            b.index32.push_back(static_cast<std::uint32_t>(j));
                            b.x.push_back(xj);
                            b.y.push_back(yj);
                            b.z.push_back(zj);
                            b.vx.push_back(p.vel_pred.x()[j]);
                            b.vy.push_back(p.vel_pred.y()[j]);
                            b.vz.push_back(p.vel_pred.z()[j]);
                            b.m.push_back(p.mass[j]);
                            b.h2.push_back(p.h[j] * p.h[j]);
                            b.inv_h.push_back(inv_h[j]);
                            b.rho.push_back(p.rho[j]);
                            b.inv_rho.push_back(1.0 / p.rho[j]);
                            b.pf.push_back(pf[j]);
                            b.c.push_back(p.c[j]);
                            b.c_visc.push_back(p.c_visc[j]);
                            b.balsara.push_back(p.balsara[j]);
                            b.T.push_back(p.T[j]);
                          });
  b.zero_sums();
}

// Every pair once (Newton's third law): particle i of the cell against the buffered
// particles after it that lie within max(h_i, h_j) (pair_select.hpp). Each side's terms
// come from the same per-pair functions with the roles of i and j swapped; the compiler
// shares what the two have in common. What a pair gives to j is packed per row and added
// to j's sums after the row (AVX2 has no scatter).
// kRecord: store every pair's conduction coefficient for the RKL2 stages
// (conduction_pairs.hpp) instead of adding conduction to du/dt.
template <bool kMomentum, bool kViscosity, bool kConduction, bool kRecord>
void cell_pairs(const Particles& p, int cell, const CellGrid& grid, const Params& params,
                const double* pf, const double* inv_h, ForceBuffer& b, ForceSums& out,
                ConductionPairs::List* record) {
  const double alpha = params.alpha_visc;
  const double kappa0 = params.kappa0;
  const std::size_t nb = b.x.size();
  const double *bx = b.x.data(), *by = b.y.data(), *bz = b.z.data();
  const double *bvx = b.vx.data(), *bvy = b.vy.data(), *bvz = b.vz.data();
  const double *bm = b.m.data(), *bh2 = b.h2.data(), *binv_h = b.inv_h.data();
  const double *brho = b.rho.data(), *binv_rho = b.inv_rho.data();
  const double *bpf = b.pf.data(), *bc = b.c.data(), *bT = b.T.data();
  const double *bcv = b.c_visc.data(), *bbal = b.balsara.data();
  double *jax = b.ax.data(), *jay = b.ay.data(), *jaz = b.az.data();
  double *jdudt = b.dudt.data(), *jdiv = b.div.data(), *jvsig = b.vsig.data();
  std::uint32_t* sel = b.sel.data();
  double *rax = b.row_ax.data(), *ray = b.row_ay.data(), *raz = b.row_az.data();
  double *rdudt = b.row_dudt.data(), *rdiv = b.row_div.data(), *rvsig = b.row_vsig.data();
  double* rcond = b.cond.data();
  const std::size_t first = grid.cell_begin(cell);
  for (std::size_t i = first; i < grid.cell_end(cell); ++i) {
    const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
    const double vxi = p.vel_pred.x()[i], vyi = p.vel_pred.y()[i], vzi = p.vel_pred.z()[i];
    const double m_i = p.mass[i], hi2 = p.h[i] * p.h[i], inv_hi = inv_h[i];
    const double rho_i = p.rho[i], pf_i = pf[i], c_i = p.c[i], T_i = p.T[i];
    const double cv_i = p.c_visc[i], bal_i = p.balsara[i];
    const double kappa_i = kappa0 * rho_i, inv_rho_i = 1.0 / rho_i;
    const std::size_t li = i - first;  // i's own place in the buffer (its sums live there too)
    const std::size_t n_sel = select_pairs(xi, yi, zi, hi2, bx, by, bz, bh2, li + 1, nb, sel);
    double ax = 0.0, ay = 0.0, az = 0.0, dudt = 0.0, div = 0.0;
    double vsig_max = 2.0 * c_i;
    // Branch-free so that it vectorises: kernels vanish beyond their support.
    // r_ij = x_i - (x_j + shift).
#pragma omp simd reduction(+ : ax, ay, az, dudt, div) reduction(max : vsig_max)
    for (std::size_t s = 0; s < n_sel; ++s) {
      const int k = static_cast<int>(sel[s]);
      const double dx = xi - bx[k], dy = yi - by[k], dz = zi - bz[k];
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double r = std::sqrt(r2);
      const double inv_r = r2 > 0.0 ? 1.0 / r : 0.0;
      const double F_i = kernel_gradient_factor(r * inv_hi, inv_hi);
      const double F_j = kernel_gradient_factor(r * binv_h[k], binv_h[k]);
      const double F_bar = 0.5 * (F_i + F_j);
      const double dvx = vxi - bvx[k], dvy = vyi - bvy[k], dvz = vzi - bvz[k];
      const double v_dot_r = dvx * dx + dvy * dy + dvz * dz;  // the same seen from j
      const double m_j = bm[k];
      double s_i = 0.0, s_j = 0.0, du_i = 0.0, du_j = 0.0, div_j = 0.0, vsig_pair = 0.0;
      if constexpr (kMomentum) {
        s_i += pressure_acceleration_factor(m_j, pf_i, bpf[k], F_i, F_j);
        s_j += pressure_acceleration_factor(m_i, bpf[k], pf_i, F_j, F_i);
        div += m_j * F_i * v_dot_r;
        div_j = m_i * F_j * v_dot_r;
        du_i += work_term(m_j, pf_i, F_i, v_dot_r);
        du_j += work_term(m_i, bpf[k], F_j, v_dot_r);
        // (The selection's margin can admit a pair just beyond both supports.)
        const double in_range = r2 < std::max(hi2, bh2[k]) ? 1.0 : 0.0;
        const double w = approach_speed(v_dot_r, inv_r);
        const double v_sig = c_i + bc[k] - 3.0 * w;
        // Maxima of values, not std::max, which returns a reference: GCC vectorises a
        // load through a pointer chosen by a comparison only with AVX-512's masks.
        vsig_pair = in_range * v_sig;
        vsig_max = vsig_max > vsig_pair ? vsig_max : vsig_pair;
        if constexpr (kViscosity) {
          // The viscosity's own sound speed (Params::viscosity_sound_speed) and the
          // Balsara factors (1 when the switch is off); v_sig above, for the Courant
          // condition, keeps the safe repulsive-part speed.
          const double v_sig_visc = cv_i + bcv[k] - 3.0 * w;
          const double pi =
              0.5 * (bal_i + bbal[k]) * gadget2_viscosity(alpha, w, v_sig_visc, rho_i, brho[k]);
          s_i += viscous_acceleration_factor(m_j, pi, F_bar);
          s_j += viscous_acceleration_factor(m_i, pi, F_bar);
          du_i += viscous_heating(m_j, pi, F_bar, v_dot_r);
          du_j += viscous_heating(m_i, pi, F_bar, v_dot_r);
        }
      }
      if constexpr (kRecord)
        rcond[s] = conduction_coefficient(inv_rho_i, binv_rho[k], kappa_i, kappa0 * brho[k], F_bar);
      if constexpr (kConduction) {
        const double kappa_j = kappa0 * brho[k];
        du_i += conduction_term(m_j, inv_rho_i, binv_rho[k], kappa_i, kappa_j, T_i, bT[k], F_bar);
        du_j += conduction_term(m_i, binv_rho[k], inv_rho_i, kappa_j, kappa_i, bT[k], T_i, F_bar);
      }
      // r_ji = -r_ij.
      ax += s_i * dx;
      ay += s_i * dy;
      az += s_i * dz;
      rax[s] = s_j * dx;
      ray[s] = s_j * dy;
      raz[s] = s_j * dz;
      dudt += du_i;
      rdudt[s] = du_j;
      rdiv[s] = div_j;
      rvsig[s] = vsig_pair;
    }
    for (std::size_t s = 0; s < n_sel; ++s) {
      const std::uint32_t k = sel[s];
      jax[k] -= rax[s];
      jay[k] -= ray[s];
      jaz[k] -= raz[s];
      jdudt[k] += rdudt[s];
      if constexpr (kMomentum) {
        jdiv[k] += rdiv[s];
        jvsig[k] = jvsig[k] > rvsig[s] ? jvsig[k] : rvsig[s];
      }
    }
    if constexpr (kRecord) {
      std::uint32_t* sel_j = b.sel_j.data();
      for (std::size_t s = 0; s < n_sel; ++s) sel_j[s] = b.index32[sel[s]];
      ConductionPairs::append_row(*record, static_cast<std::uint32_t>(i), rcond, sel_j, n_sel);
    }
    jax[li] += ax;
    jay[li] += ay;
    jaz[li] += az;
    jdudt[li] += dudt;
    jdiv[li] += div;
    jvsig[li] = std::max(jvsig[li], vsig_max);
  }
  for (std::size_t k = 0; k < nb; ++k) {
    const std::size_t j = b.index[k];
    out.ax[j] += jax[k];
    out.ay[j] += jay[k];
    out.az[j] += jaz[k];
    out.dudt[j] += jdudt[k];
    out.div[j] += jdiv[k];
    out.vsig[j] = std::max(out.vsig[j], jvsig[k]);
  }
}

template <bool kMomentum, bool kViscosity, bool kConduction, bool kRecord>
void force_loop(Particles& p, const CellGrid& grid, const Params& params, ConductionPairs* record,
                const GhostCells& ghost_cells) {
  const int n_cells = grid.n_cells();
  const std::size_t n = p.n;
  // Per-particle factors once per pass, not once per pair: f P / rho^2 and 1/h.
  p.scratch_pf.resize(n);
  p.scratch_inv_h.resize(n);
  double* pf = p.scratch_pf.data();
  double* inv_h = p.scratch_inv_h.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    pf[i] = p.f[i] * p.P[i] / (p.rho[i] * p.rho[i]);
    inv_h[i] = 1.0 / p.h[i];
  }
  int n_threads = 1;

#pragma omp parallel
  {
#pragma omp single
    {
      // Six sums per particle for every thread after the first.
      n_threads = omp_get_num_threads();
      size_thread_sums(p.scratch_thread_sums, n, 6, n_threads);
      if constexpr (kRecord) {
        record->lists.resize(static_cast<std::size_t>(n_threads));
        const auto& L = grid.box();
        record->repeats = 2.0 * grid.global_hmax() > std::min({L[0], L[1], L[2]});
      }
    }
    const int t = omp_get_thread_num();
    double* const own[6] = {p.acc.x(),     p.acc.y(),        p.acc.z(),
                            p.dudt.data(), p.drho_dt.data(), p.vsig.data()};
    double* a[6];
    for (int k = 0; k < 6; ++k) a[k] = thread_sum_array(own, p.scratch_thread_sums, n, 6, k, t);
    ForceSums out{a[0], a[1], a[2], a[3], a[4], a[5]};
    ConductionPairs::List* own_record = nullptr;
    if constexpr (kRecord) {
      own_record = &record->lists[static_cast<std::size_t>(t)];
      own_record->clear();
    }

    std::vector<NeighbourCell> cells;
    ForceBuffer b;
    // Static round-robin chunks: each thread's sums, and so the result, are the same
    // bits on every run with the same number of threads.
#pragma omp for schedule(static, 4)
    for (int cell = 0; cell < n_cells; ++cell) {
      if (grid.cell_begin(cell) == grid.cell_end(cell)) continue;
      grid.pair_cells(cell, cells);
      if (!ghost_cells.needed(cell, cells)) continue;
      fill_buffer(p, grid, cell, cells, pf, inv_h, ghost_cells, b);
      cell_pairs<kMomentum, kViscosity, kConduction, kRecord>(p, cell, grid, params, pf, inv_h, b,
                                                              out, own_record);
    }
    // (The implicit barrier of the loop: every thread's sums are complete.)
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int u = 1; u < n_threads; ++u) {
        const double* s = thread_sum_block(p.scratch_thread_sums, n, 6, 0, u);
        p.acc.x()[i] += s[i];
        p.acc.y()[i] += s[n + i];
        p.acc.z()[i] += s[2 * n + i];
        p.dudt[i] += s[3 * n + i];
        p.drho_dt[i] += s[4 * n + i];
        p.vsig[i] = std::max(p.vsig[i], s[5 * n + i]);
      }
      // Continuity with grad-h: drho/dt = f_i sum_j m_j v_ij . grad_i W_ij(h_i); used to
      // predict h for the next density pass.
      p.drho_dt[i] *= p.f[i];
    }
  }
}

}  // namespace

void compute_forces(Particles& p, const CellGrid& grid, const Params& params,
                    ConductionPairs* record, const unsigned char* ghost) {
  const GhostCells g(grid, ghost);
  const bool mom = params.physics.momentum;
  const bool visc = params.physics.viscosity && params.alpha_visc > 0.0;
  const bool conduction_on = params.physics.conduction && params.kappa0 > 0.0;
  // RKL2 (conduction.hpp): the pass records the conduction pairs and leaves conduction
  // out of du/dt.
  const bool rec = record != nullptr && conduction_on;
  const bool cond = conduction_on && !rec;
  if (rec) {
    if (mom && visc) return force_loop<true, true, false, true>(p, grid, params, record, g);
    if (mom) return force_loop<true, false, false, true>(p, grid, params, record, g);
    return force_loop<false, false, false, true>(p, grid, params, record, g);
  }
  if (mom && visc && cond) return force_loop<true, true, true, false>(p, grid, params, nullptr, g);
  if (mom && visc) return force_loop<true, true, false, false>(p, grid, params, nullptr, g);
  if (mom && cond) return force_loop<true, false, true, false>(p, grid, params, nullptr, g);
  if (mom) return force_loop<true, false, false, false>(p, grid, params, nullptr, g);
  if (cond) return force_loop<false, false, true, false>(p, grid, params, nullptr, g);
  // Nothing acts: frozen particles without conduction.
  std::fill(p.acc.data.begin(), p.acc.data.end(), 0.0);
  std::fill(p.dudt.begin(), p.dudt.end(), 0.0);
  std::fill(p.drho_dt.begin(), p.drho_dt.end(), 0.0);
  for (std::size_t i = 0; i < p.n; ++i) p.vsig[i] = 2.0 * p.c[i];
}

}  // namespace spinodal
