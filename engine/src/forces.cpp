#include "spinodal/forces.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "spinodal/kernel.hpp"
#include "spinodal/pair_pass.hpp"
#include "spinodal/pair_physics.hpp"
#include "spinodal/slot_sums.hpp"

namespace spinodal {

namespace {

// Where one slot adds its sums: the particle arrays for slot 0, scratch for the others
// (summed into the particle arrays, in slot order, at the end of the pass).
struct ForceSums {
  double *ax, *ay, *az, *dudt, *div, *vsig;
};

// The force pass's kernel (pair_pass.hpp), one per thread, aimed at one slot's sums (and
// record) at a time. Its buffer holds, besides the PairBuffer, every field the pair physics
// reads of j; the a*, dudt, div and vsig arrays collect what the pairs give to the buffered
// particles. kRecord: store every pair's conduction coefficient for the RKL2 stages
// (conduction_pairs.hpp) instead of adding conduction to du/dt.
template <bool kMomentum, bool kViscosity, bool kConduction, bool kRecord>
class ForceKernel {
 public:
  ForceKernel(const Particles& p, const Params& params, const double* pf, const double* inv_h)
      : p_(p), params_(params), pf_(pf), inv_h_(inv_h) {}

  void aim(ForceSums out, ConductionPairs::List* record) {
    out_ = out;
    record_ = record;
  }

  void start(const PairBuffer& b) {
    const std::size_t nb = b.size();
    index32_.resize(nb);
    for (auto* v :
         {&vx_, &vy_, &vz_, &m_, &inv_hb_, &rho_, &inv_rho_, &pfb_, &c_, &c_visc_, &balsara_, &T_})
      v->resize(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t j = b.index[k];
      index32_[k] = static_cast<std::uint32_t>(j);
      vx_[k] = p_.vel_pred.x()[j];
      vy_[k] = p_.vel_pred.y()[j];
      vz_[k] = p_.vel_pred.z()[j];
      m_[k] = p_.mass[j];
      inv_hb_[k] = inv_h_[j];
      rho_[k] = p_.rho[j];
      inv_rho_[k] = 1.0 / p_.rho[j];
      pfb_[k] = pf_[j];
      c_[k] = p_.c[j];
      c_visc_[k] = p_.c_visc[j];
      balsara_[k] = p_.balsara[j];
      T_[k] = p_.T[j];
    }
    for (auto* v : {&ax_, &ay_, &az_, &dudt_, &div_, &vsig_}) v->assign(nb, 0.0);
    const std::size_t row = nb + 8;
    if (row_ax_.size() < row) {
      sel_j_.resize(row);
      for (auto* v : {&row_ax_, &row_ay_, &row_az_, &row_dudt_, &row_div_, &row_vsig_, &cond_})
        v->resize(row);
    }
  }

  // Particle i against the selected buffered particles after it (Newton's third law).
  // Each side's terms come from the same per-pair functions with the roles of i and j
  // swapped; the compiler shares what the two have in common. What a pair gives to j is
  // packed per row and added to j's sums after the row (AVX2 has no scatter).
  void row(std::size_t i, std::size_t li, const PairBuffer& b, std::size_t n_sel) {
    const Particles& p = p_;
    const double alpha = params_.alpha_visc;
    const double kappa0 = params_.kappa0;
    const double *bx = b.x.data(), *by = b.y.data(), *bz = b.z.data(), *bh2 = b.h2.data();
    const double *bvx = vx_.data(), *bvy = vy_.data(), *bvz = vz_.data();
    const double *bm = m_.data(), *binv_h = inv_hb_.data();
    const double *brho = rho_.data(), *binv_rho = inv_rho_.data();
    const double *bpf = pfb_.data(), *bc = c_.data(), *bT = T_.data();
    const double *bcv = c_visc_.data(), *bbal = balsara_.data();
    const std::uint32_t* sel = b.sel.data();
    double *rax = row_ax_.data(), *ray = row_ay_.data(), *raz = row_az_.data();
    double *rdudt = row_dudt_.data(), *rdiv = row_div_.data(), *rvsig = row_vsig_.data();
    double* rcond = cond_.data();
    const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
    const double vxi = p.vel_pred.x()[i], vyi = p.vel_pred.y()[i], vzi = p.vel_pred.z()[i];
    const double m_i = p.mass[i], hi2 = p.h[i] * p.h[i], inv_hi = inv_h_[i];
    const double rho_i = p.rho[i], pf_i = pf_[i], c_i = p.c[i], T_i = p.T[i];
    const double cv_i = p.c_visc[i], bal_i = p.balsara[i];
    const double kappa_i = kappa0 * rho_i, inv_rho_i = 1.0 / rho_i;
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
    give(i, li, b, n_sel, {ax, ay, az, dudt, div, vsig_max});
  }

  // What the pairs of row i gave to each j, and to i itself (`own`: a x, y, z, du/dt,
  // div v and the largest signal speed), into the buffer's sums.
  void give(std::size_t i, std::size_t li, const PairBuffer& b, std::size_t n_sel,
            const std::array<double, 6>& own) {
    const std::uint32_t* sel = b.sel.data();
    double *jax = ax_.data(), *jay = ay_.data(), *jaz = az_.data();
    double *jdudt = dudt_.data(), *jdiv = div_.data(), *jvsig = vsig_.data();
    const double *rax = row_ax_.data(), *ray = row_ay_.data(), *raz = row_az_.data();
    const double *rdudt = row_dudt_.data(), *rdiv = row_div_.data(), *rvsig = row_vsig_.data();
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
      std::uint32_t* sel_j = sel_j_.data();
      for (std::size_t s = 0; s < n_sel; ++s) sel_j[s] = index32_[sel[s]];
      ConductionPairs::append_row(*record_, static_cast<std::uint32_t>(i), cond_.data(), sel_j,
                                  n_sel);
    }
    jax[li] += own[0];
    jay[li] += own[1];
    jaz[li] += own[2];
    jdudt[li] += own[3];
    jdiv[li] += own[4];
    jvsig[li] = std::max(jvsig[li], own[5]);
  }

  void flush(const PairBuffer& b) {
    for (std::size_t k = 0; k < b.size(); ++k) {
      const std::size_t j = b.index[k];
      out_.ax[j] += ax_[k];
      out_.ay[j] += ay_[k];
      out_.az[j] += az_[k];
      out_.dudt[j] += dudt_[k];
      out_.div[j] += div_[k];
      out_.vsig[j] = std::max(out_.vsig[j], vsig_[k]);
    }
  }

 private:
  const Particles& p_;
  const Params& params_;
  const double *pf_, *inv_h_;
  ForceSums out_{};
  ConductionPairs::List* record_ = nullptr;
  std::vector<std::uint32_t> index32_;  // the buffer's particle indices, for the RKL2 record
  std::vector<double> vx_, vy_, vz_, m_, inv_hb_, rho_, inv_rho_, pfb_, c_, c_visc_, balsara_, T_;
  std::vector<double> ax_, ay_, az_, dudt_, div_, vsig_;
  std::vector<std::uint32_t> sel_j_;  // the selected pairs' particle indices (RKL2 record)
  std::vector<double> row_ax_, row_ay_, row_az_, row_dudt_, row_div_, row_vsig_;
  std::vector<double> cond_;  // conduction coefficients of one row (RKL2)
};

// The force pass (pair_pass.hpp): six sums per particle for every slot after the first.
template <bool kMomentum, bool kViscosity, bool kConduction, bool kRecord>
class ForcePass {
 public:
  ForcePass(Particles& p, const CellGrid& grid, const Params& params, ConductionPairs* record)
      : p_(p), grid_(grid), params_(params), record_(record) {
    // Per-particle factors once per pass, not once per pair: f P / rho^2 and 1/h.
    const std::size_t n = p.n;
    p.scratch_pf.resize(n);
    p.scratch_inv_h.resize(n);
    double* pf = p.scratch_pf.data();
    double* inv_h = p.scratch_inv_h.data();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      pf[i] = p.f[i] * p.P[i] / (p.rho[i] * p.rho[i]);
      inv_h[i] = 1.0 / p.h[i];
    }
  }

  void prepare(int slots) {
    slots_ = slots;
    size_slot_sums(p_.scratch_slot_sums, p_.n, 6, slots);
    if constexpr (kRecord) {
      record_->lists.resize(static_cast<std::size_t>(slots));
      const auto& L = grid_.box();
      record_->repeats = 2.0 * grid_.global_hmax() > std::min({L[0], L[1], L[2]});
    }
  }

  using Kernel = ForceKernel<kMomentum, kViscosity, kConduction, kRecord>;

  Kernel kernel() { return {p_, params_, p_.scratch_pf.data(), p_.scratch_inv_h.data()}; }

  void aim(Kernel& kernel, int s) {
    const auto own = results();
    double* a[6];
    for (int k = 0; k < 6; ++k)
      a[k] = slot_sum_array(own.data(), p_.scratch_slot_sums, p_.n, 6, k, s);
    ConductionPairs::List* own_record = nullptr;
    if constexpr (kRecord) {
      own_record = &record_->lists[static_cast<std::size_t>(s)];
      own_record->clear();
    }
    kernel.aim(ForceSums{a[0], a[1], a[2], a[3], a[4], a[5]}, own_record);
  }

  // Five sums and the largest signal speed (vsig, the last).
  void fold() { fold_slot_sums(results().data(), p_.scratch_slot_sums, p_.n, 6, 5, slots_); }

  void finish(std::size_t i) {
    // Continuity with grad-h: drho/dt = f_i sum_j m_j v_ij . grad_i W_ij(h_i); used to
    // predict h for the next density pass.
    p_.drho_dt[i] *= p_.f[i];
  }

 private:
  // The result arrays, slot 0's sums: a (x, y, z), du/dt, drho/dt and vsig.
  std::array<double*, 6> results() {
    return {p_.acc.x(), p_.acc.y(), p_.acc.z(), p_.dudt.data(), p_.drho_dt.data(), p_.vsig.data()};
  }

  Particles& p_;
  const CellGrid& grid_;
  const Params& params_;
  ConductionPairs* record_;
  int slots_ = 1;
};

template <bool kMomentum, bool kViscosity, bool kConduction, bool kRecord>
void force_loop(Particles& p, const CellGrid& grid, const Params& params, ConductionPairs* record,
                const GhostCells& ghost_cells) {
  ForcePass<kMomentum, kViscosity, kConduction, kRecord> pass(p, grid, params, record);
  run_pair_pass(p, grid, ghost_cells, params.sum_slots, params.select_path, pass);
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
