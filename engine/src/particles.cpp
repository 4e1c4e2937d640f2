#include "spinodal/particles.hpp"

namespace spinodal {

void Particles::resize(std::size_t n_particles) {
  n = n_particles;
  pos.resize(n);
  vel.resize(n);
  vel_pred.resize(n);
  acc.resize(n);
  for (auto* v : {&mass, &u, &u_pred, &h, &rho, &f, &P, &T, &c, &c_visc, &dudt, &vsig, &drho_dt,
                  &rho_rate_prev})
    v->assign(n, 0.0);
  balsara.assign(n, 1.0);
  id.assign(n, 0);
}

}  // namespace spinodal
