#include "spinodal/density_pairs.hpp"

#include <array>
#include <cmath>
#include <cstdint>

#include "spinodal/kernel.hpp"
#include "spinodal/pair_pass.hpp"
#include "spinodal/slot_sums.hpp"

namespace spinodal {

namespace {

// The density pass's kernel (pair_pass.hpp), one per thread: besides the PairBuffer, the masses,
// 1/h and (kVelocity) the velocities of the buffered particles, the sums the pairs give them,
// and where it adds them (its present slot's arrays).
template <bool kVelocity>
class DensityKernel {
 public:
  DensityKernel(const Particles& p, const double* inv_h) : p_(p), inv_h_(inv_h) {}

  void aim(double* const* sums) {
    for (int k = 0; k < 6; ++k) out_[k] = sums[k];
  }

  void start(const PairBuffer& b) {
    const std::size_t nb = b.size();
    m_.resize(nb);
    inv_hb_.resize(nb);
    if constexpr (kVelocity)
      for (auto* v : {&vx_, &vy_, &vz_}) v->resize(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t j = b.index[k];
      m_[k] = p_.mass[j];
      inv_hb_[k] = inv_h_[j];
      if constexpr (kVelocity) {
        vx_[k] = p_.vel_pred.x()[j];
        vy_[k] = p_.vel_pred.y()[j];
        vz_[k] = p_.vel_pred.z()[j];
      }
    }
    rho_.assign(nb, 0.0);
    drho_dh_.assign(nb, 0.0);
    if constexpr (kVelocity)
      for (auto* v : {&div_, &curl_x_, &curl_y_, &curl_z_}) v->assign(nb, 0.0);
    const std::size_t row = nb + 8;
    if (row_w_.size() < row)
      for (auto* v : {&row_w_, &row_dh_, &row_div_, &row_cx_, &row_cy_, &row_cz_}) v->resize(row);
  }

  void row(std::size_t i, std::size_t li, const PairBuffer& b, std::size_t n_sel) {
    const Particles& p = p_;
    const double *bx = b.x.data(), *by = b.y.data(), *bz = b.z.data();
    const double *bm = m_.data(), *binv_h = inv_hb_.data();
    const double *bvx = vx_.data(), *bvy = vy_.data(), *bvz = vz_.data();
    double *jw = rho_.data(), *jdh = drho_dh_.data();
    double *jdiv = div_.data(), *jcx = curl_x_.data(), *jcy = curl_y_.data(), *jcz = curl_z_.data();
    const std::uint32_t* sel = b.sel.data();
    double *rw = row_w_.data(), *rdh = row_dh_.data(), *rdiv = row_div_.data();
    double *rcx = row_cx_.data(), *rcy = row_cy_.data(), *rcz = row_cz_.data();
    const double xi = p.pos.x()[i], yi = p.pos.y()[i], zi = p.pos.z()[i];
    const double m_i = p.mass[i], inv_hi = inv_h_[i];
    // The self term, W(0, h_i) m_i: w(0) = 1, 3 w + q dw/dq = 3.
    double w_i = m_i, dh_i = 3.0 * m_i;
    // With kVelocity also the velocity-gradient sums; without, they stay zero and the
    // compiler drops them.
    const double vxi = p.vel_pred.x()[i], vyi = p.vel_pred.y()[i];
    const double vzi = p.vel_pred.z()[i];
    double div_i = 0.0, cx_i = 0.0, cy_i = 0.0, cz_i = 0.0;
#pragma omp simd reduction(+ : w_i, dh_i, div_i, cx_i, cy_i, cz_i)
    for (std::size_t s = 0; s < n_sel; ++s) {
      const int k = static_cast<int>(sel[s]);
      const double dx = xi - bx[k], dy = yi - by[k], dz = zi - bz[k];
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const KernelSums si = kernel_sums(r * inv_hi);
      const KernelSums sj = kernel_sums(r * binv_h[k]);
      w_i += bm[k] * si.w;
      dh_i += bm[k] * si.dh;
      rw[s] = m_i * sj.w;
      rdh[s] = m_i * sj.dh;
      if constexpr (kVelocity) {
        // v_ij . r_ij and v_ij x r_ij are the same seen from j (both factors flip).
        const double dvx = vxi - bvx[k], dvy = vyi - bvy[k], dvz = vzi - bvz[k];
        const double v_dot_r = dvx * dx + dvy * dy + dvz * dz;
        const double cx = dvy * dz - dvz * dy, cy = dvz * dx - dvx * dz, cz = dvx * dy - dvy * dx;
        const double gi = bm[k] * gradient_shape(r * inv_hi);
        const double gj = m_i * gradient_shape(r * binv_h[k]);
        div_i += gi * v_dot_r;
        cx_i += gi * cx;
        cy_i += gi * cy;
        cz_i += gi * cz;
        rdiv[s] = gj * v_dot_r;
        rcx[s] = gj * cx;
        rcy[s] = gj * cy;
        rcz[s] = gj * cz;
      }
    }
    // What the pairs give to each j (AVX2 has no scatter: a scalar loop).
    for (std::size_t s = 0; s < n_sel; ++s) {
      const std::uint32_t k = sel[s];
      jw[k] += rw[s];
      jdh[k] += rdh[s];
      if constexpr (kVelocity) {
        jdiv[k] += rdiv[s];
        jcx[k] += rcx[s];
        jcy[k] += rcy[s];
        jcz[k] += rcz[s];
      }
    }
    if constexpr (kVelocity) {
      jdiv[li] += div_i;
      jcx[li] += cx_i;
      jcy[li] += cy_i;
      jcz[li] += cz_i;
    }
    jw[li] += w_i;
    jdh[li] += dh_i;
  }

  void flush(const PairBuffer& b) {
    for (std::size_t k = 0; k < b.size(); ++k) {
      const std::size_t j = b.index[k];
      out_[0][j] += rho_[k];
      out_[1][j] += drho_dh_[k];
      if constexpr (kVelocity) {
        out_[2][j] += div_[k];
        out_[3][j] += curl_x_[k];
        out_[4][j] += curl_y_[k];
        out_[5][j] += curl_z_[k];
      }
    }
  }

 private:
  const Particles& p_;
  const double* inv_h_;
  double* out_[6] = {};  // the slot's sums: rho, drho/dh, div v, curl v (x, y, z)
  std::vector<double> m_, inv_hb_, vx_, vy_, vz_;
  std::vector<double> rho_, drho_dh_, div_, curl_x_, curl_y_, curl_z_;
  std::vector<double> row_w_, row_dh_, row_div_, row_cx_, row_cy_, row_cz_;
};

// The pass (pair_pass.hpp): two sums per particle for every slot after the first, six
// with the velocity gradient. The curl components are summed in vectors of their own,
// folded into |curl v| at the end.
template <bool kVelocity>
class DensityPass {
 public:
  static constexpr int kSums = kVelocity ? 6 : 2;

  DensityPass(Particles& p, std::vector<double>& drho_dh) : p_(p), drho_dh_(drho_dh) {
    const std::size_t n = p.n;
    std::vector<double>& inv_h = p.scratch_pf;  // free until the force pass
    inv_h.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) inv_h[i] = 1.0 / p.h[i];
    drho_dh.resize(n);
    if constexpr (kVelocity) {
      p.div_v.resize(n);
      p.curl_v.resize(n);
      curl_y_.resize(n);
      curl_z_.resize(n);
    }
  }

  void prepare(int slots) {
    slots_ = slots;
    size_slot_sums(p_.scratch_slot_sums, p_.n, kSums, slots);
  }

  DensityKernel<kVelocity> kernel() { return {p_, p_.scratch_pf.data()}; }

  void aim(DensityKernel<kVelocity>& kernel, int s) {
    const auto own = results();
    double* sums[6] = {};
    for (int k = 0; k < kSums; ++k)
      sums[k] = slot_sum_array(own.data(), p_.scratch_slot_sums, p_.n, kSums, k, s);
    kernel.aim(sums);
  }

  void fold() {
    fold_slot_sums(results().data(), p_.scratch_slot_sums, p_.n, kSums, kSums, slots_);
  }

  void finish(std::size_t i) {
    const double* inv_h = p_.scratch_pf.data();
    const double inv_h3 = inv_h[i] * inv_h[i] * inv_h[i];
    p_.rho[i] *= kWendlandC4Norm * inv_h3;
    drho_dh_[i] *= -kWendlandC4Norm * inv_h3 * inv_h[i];
    if constexpr (kVelocity) {
      // F = -norm (56/3) h^-5 gradient_shape: div v_i = -(1/rho_i) sum m_j F v_ij . r_ij.
      const double scale =
          kWendlandC4Norm * (56.0 / 3.0) * inv_h3 * inv_h[i] * inv_h[i] / p_.rho[i];
      p_.div_v[i] *= scale;
      const double cx = p_.curl_v[i], cy = curl_y_[i], cz = curl_z_[i];
      p_.curl_v[i] = scale * std::sqrt(cx * cx + cy * cy + cz * cz);
    }
  }

 private:
  // The result arrays, slot 0's sums: rho, drho/dh and (kVelocity) div v, curl v (x, y, z).
  std::array<double*, 6> results() {
    return {p_.rho.data(),    drho_dh_.data(), p_.div_v.data(),
            p_.curl_v.data(), curl_y_.data(),  curl_z_.data()};
  }

  Particles& p_;
  std::vector<double>& drho_dh_;
  std::vector<double> curl_y_, curl_z_;
  int slots_ = 1;
};

}  // namespace

void density_at_present_h(Particles& p, const CellGrid& grid, std::vector<double>& drho_dh,
                          bool velocity_gradient, const GhostCells& ghost_cells, int slots,
                          SelectPath path) {
  if (velocity_gradient) {
    DensityPass<true> pass(p, drho_dh);
    run_pair_pass(p, grid, ghost_cells, slots, path, pass);
  } else {
    DensityPass<false> pass(p, drho_dh);
    run_pair_pass(p, grid, ghost_cells, slots, path, pass);
  }
}

}  // namespace spinodal
