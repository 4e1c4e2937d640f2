#include "spinodal/particle_rows.hpp"

#include "spinodal/mpi_exchange.hpp"

namespace spinodal {

namespace {

// The scalar arrays of Particles (div_v and curl_v only while they are in use).
template <class F>
void for_each_scalar(Particles& p, F&& f) {
  for (auto* v : {&p.mass, &p.u, &p.u_pred, &p.h, &p.rho, &p.f, &p.P, &p.T, &p.c, &p.c_visc,
                  &p.balsara, &p.dudt, &p.vsig, &p.drho_dt, &p.rho_rate_prev})
    f(*v);
  for (auto* v : {&p.div_v, &p.curl_v})
    if (v->size() == p.n) f(*v);
}

void keep_vec3(Vec3Array& a, const std::vector<std::size_t>& keep) {
  const std::size_t m = keep.size();
  std::vector<double> out(3 * m);
  for (int d = 0; d < 3; ++d) {
    const double* src = a.data.data() + d * a.n;
    for (std::size_t k = 0; k < m; ++k) out[d * m + k] = src[keep[k]];
  }
  a.data.swap(out);
  a.n = m;
}

void resize_vec3(Vec3Array& a, std::size_t n) {
  std::vector<double> out(3 * n, 0.0);
  const std::size_t m = std::min(n, a.n);
  for (int d = 0; d < 3; ++d)
    std::copy(a.data.begin() + d * a.n, a.data.begin() + d * a.n + m, out.begin() + d * n);
  a.data.swap(out);
  a.n = n;
}

}  // namespace

void keep_particles(Particles& p, const std::vector<std::size_t>& keep) {
  for (Vec3Array* a : {&p.pos, &p.vel, &p.vel_pred, &p.acc}) keep_vec3(*a, keep);
  std::vector<double> scratch(keep.size());
  for_each_scalar(p, [&](std::vector<double>& v) {
    for (std::size_t k = 0; k < keep.size(); ++k) scratch[k] = v[keep[k]];
    v.assign(scratch.begin(), scratch.end());
  });
  std::vector<std::int64_t> id(keep.size());
  for (std::size_t k = 0; k < keep.size(); ++k) id[k] = p.id[keep[k]];
  p.id.swap(id);
  p.n = keep.size();
}

void resize_particles(Particles& p, std::size_t n) {
  for (Vec3Array* a : {&p.pos, &p.vel, &p.vel_pred, &p.acc}) resize_vec3(*a, n);
  for_each_scalar(p, [&](std::vector<double>& v) { v.resize(n, 0.0); });
  p.balsara.resize(n, 1.0);
  p.id.resize(n, 0);
  p.n = n;
}

void pack_state(const Particles& p, std::size_t i, std::vector<double>& out) {
  for (const Vec3Array* a : {&p.pos, &p.vel, &p.vel_pred, &p.acc}) {
    out.push_back(a->x()[i]);
    out.push_back(a->y()[i]);
    out.push_back(a->z()[i]);
  }
  for (const auto* v :
       {&p.mass, &p.u, &p.u_pred, &p.h, &p.rho, &p.dudt, &p.drho_dt, &p.rho_rate_prev})
    out.push_back((*v)[i]);
  out.push_back(id_to_double(p.id[i]));
}

void unpack_state(Particles& p, std::size_t i, const double* row) {
  for (Vec3Array* a : {&p.pos, &p.vel, &p.vel_pred, &p.acc}) {
    a->x()[i] = *row++;
    a->y()[i] = *row++;
    a->z()[i] = *row++;
  }
  for (auto* v : {&p.mass, &p.u, &p.u_pred, &p.h, &p.rho, &p.dudt, &p.drho_dt, &p.rho_rate_prev})
    (*v)[i] = *row++;
  p.id[i] = double_to_id(*row);
}

}  // namespace spinodal
