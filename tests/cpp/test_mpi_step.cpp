// One run across MPI ranks (mpi/domain.hpp, halo.hpp) against the same run on one process:
// run under `mpirun -n R` (R = 1, 2, 3; ctest runs all three, oversubscribed). Every
// scene takes 20 steps (the converging flow 40) both ways; positions, velocities, u, h and rho must
// agree at round-off, and the distributed run must keep every particle, the masses and the total
// momentum (migration loses nothing). Scenes: a quench of a jittered lattice with a time-scale
// thermostat (global mean T) and conduction, in the force pass and by RKL2 stages; a box of one
// cell, whose whole domain belongs to one rank (the others own nothing); sparse kernels wider than
// a domain (every particle a ghost of every rank, several periodic images); particles streaming
// across the domains (migration every step); a converging flow (repartition).
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "check.hpp"
#include "spinodal/simulation.hpp"

using namespace spinodal;

namespace {

struct Scene {
  std::string name;
  std::size_t n;
  std::array<double, 3> box;
  std::vector<double> pos, vel, mass, u;
  Params params;
};

// A jittered cubic lattice of side^3 particles at density rho0, temperature T0.
Scene lattice(const std::string& name, int side, double jitter, double speed, unsigned seed) {
  Scene s;
  s.name = name;
  s.n = static_cast<std::size_t>(side) * side * side;
  s.box = {1.0, 1.0, 1.0};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-0.5, 0.5);
  const double a = 1.0 / side, rho0 = 0.5, T0 = 0.8;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k) {
        const int idx[3] = {i, j, k};
        for (int d = 0; d < 3; ++d) s.pos.push_back((idx[d] + 0.5 + jitter * uni(rng)) * a);
        for (int d = 0; d < 3; ++d) s.vel.push_back(speed * uni(rng));
      }
  s.mass.assign(s.n, rho0 / static_cast<double>(s.n));
  s.u.assign(s.n, s.params.eos.internal_energy(rho0, T0));
  s.params.threads = 1;
  return s;
}

// Random particles in a non-cubic box (clustered, so a small excluded volume b).
Scene sparse(const std::string& name, std::size_t n, int n_ngb, unsigned seed) {
  Scene s;
  s.name = name;
  s.n = n;
  s.box = {1.0, 0.8, 1.3};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double volume = s.box[0] * s.box[1] * s.box[2];
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) s.pos.push_back(uni(rng) * s.box[d]);
    for (int d = 0; d < 3; ++d) s.vel.push_back(0.3 * (uni(rng) - 0.5));
    s.mass.push_back((1.0 + uni(rng)) * 0.2 * volume / static_cast<double>(n));
    s.u.push_back(1.0 + 0.5 * uni(rng));
  }
  s.params.n_ngb = n_ngb;
  s.params.eos.b = 0.05;
  s.params.threads = 1;
  return s;
}

// Largest difference of two (n, width) arrays, relative to the largest |value| of `want`;
// positions (periodic) relative to the box.
double difference(const std::vector<double>& got, const std::vector<double>& want, int width,
                  const std::array<double, 3>* box = nullptr) {
  double scale = 0.0, diff = 0.0;
  for (double w : want) scale = std::max(scale, std::abs(w));
  for (std::size_t k = 0; k < want.size(); ++k) {
    double d = got[k] - want[k];
    if (box) {
      const double L = (*box)[k % width];
      d -= L * std::round(d / L);
    }
    diff = std::max(diff, std::abs(d));
  }
  if (box) return diff / std::max({(*box)[0], (*box)[1], (*box)[2]});
  return scale > 0.0 ? diff / scale : diff;
}

// (n, width) in id order from the serial run's internal order.
std::vector<double> by_id(const Simulation& s, const std::string& field) {
  const Particles& p = s.particles();
  const bool vec = field == "pos" || field == "vel";
  const int width = vec ? 3 : 1;
  std::vector<double> out(p.n * width);
  for (std::size_t i = 0; i < p.n; ++i) {
    const auto k = static_cast<std::size_t>(p.ids[i]);
    if (vec) {
      const Vec3Array& a = field == "pos" ? p.pos : p.vel;
      out[3 * k] = a.x()[i];
      out[3 * k + 1] = a.y()[i];
      out[3 * k + 2] = a.z()[i];
    } else {
      const std::vector<double>& a = field == "u"     ? p.u
                                     : field == "h"   ? p.h
                                     : field == "rho" ? p.rho
                                                      : p.mass;
      out[k] = a[i];
    }
  }
  return out;
}

void run_scene(const Scene& sc, int steps, double tol, bool expect_empty = false,
               bool expect_migration = false, bool expect_rebalance = false, int min_stages = 0) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  Simulation dist(sc.n, sc.pos.data(), sc.vel.data(), sc.mass.data(), sc.u.data(), sc.box,
                  sc.params, true);
  const auto P0 = dist.momentum();
  dist.advance_steps(steps);
  const auto P1 = dist.momentum();
  long n_local = static_cast<long>(dist.particles().n), n_total = 0;
  MPI_Allreduce(&n_local, &n_total, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  const MpiStats st = dist.decomposition().stats();
  long counts[3] = {st.migrated, st.ghosts, st.halo_redone};
  MPI_Allreduce(MPI_IN_PLACE, counts, 3, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  const long migrated = counts[0], ghosts = counts[1], redone = counts[2];
  const long rebalances = st.rebalances;  // the same on every rank
  long empty = n_local == 0 ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &empty, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  std::vector<std::vector<double>> got;
  for (const char* f : {"pos", "vel", "u", "h", "rho", "mass"}) got.push_back(dist.gather(f));
  if (rank != 0) return;

  Simulation serial(sc.n, sc.pos.data(), sc.vel.data(), sc.mass.data(), sc.u.data(), sc.box,
                    sc.params);
  serial.advance_steps(steps);
  if (min_stages > 0) {
    // RKL2 across ranks: every rank took the serial run's stages, and more than two.
    check::truth(dist.conduction_stages_total() == serial.conduction_stages_total(),
                 (sc.name + ": the serial run's RKL2 stages").c_str());
    check::truth(serial.conduction_stages_total() >= static_cast<long>(min_stages) * steps,
                 (sc.name + ": RKL2 took its stages").c_str());
    std::printf("  RKL2 stages: %ld in %d steps\n", serial.conduction_stages_total(), steps);
  }
  std::printf(
      "%s (N = %zu, %d ranks, %ld empty at the end, %ld migrations, %ld ghosts, %ld halo "
      "exchanges redone, %ld rebalances):\n",
      sc.name.c_str(), sc.n, ranks, empty, migrated, ghosts, redone, rebalances);
  if (expect_empty && ranks > 1)
    check::truth(empty == ranks - 1, (sc.name + ": all but one rank own nothing").c_str());
  if (expect_migration && ranks > 1)
    check::truth(migrated > 0, (sc.name + ": particles migrated").c_str());
  if (expect_rebalance && ranks > 1)
    check::truth(rebalances > 0, (sc.name + ": the cells were repartitioned").c_str());
  const char* names[] = {"pos", "vel", "u", "h", "rho"};
  for (int k = 0; k < 5; ++k) {
    const int width = k < 2 ? 3 : 1;
    const double d = difference(got[k], by_id(serial, names[k]), width, k == 0 ? &sc.box : nullptr);
    std::printf("  max relative difference of %s after %d steps: %.3g\n", names[k], steps, d);
    check::near(d, 0.0, tol, (sc.name + ": " + names[k]).c_str());
  }
  check::near(dist.time(), serial.time(), 1e-12 * serial.time(), (sc.name + ": time").c_str());
  check::truth(n_total == static_cast<long>(sc.n), (sc.name + ": particle count").c_str());
  check::truth(got[5] == sc.mass, (sc.name + ": every mass, by id").c_str());
  double p_scale = 0.0;
  const auto& v = got[1];
  for (std::size_t i = 0; i < sc.n; ++i)
    p_scale += sc.mass[i] * std::sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] +
                                      v[3 * i + 2] * v[3 * i + 2]);
  for (int d = 0; d < 3; ++d)
    check::near(P1[d], P0[d], 1e-12 * p_scale, (sc.name + ": momentum").c_str());
  std::printf("  momentum change %.3g %.3g %.3g (scale %.3g)\n", P1[0] - P0[0], P1[1] - P0[1],
              P1[2] - P0[2], p_scale);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  {
    Scene quench = lattice("quench", 12, 0.4, 0.01, 1);
    quench.params.n_ngb = 50;
    quench.params.thermostat = ThermostatKind::timescale;
    quench.params.T0 = 0.8;
    quench.params.tau = 0.05;
    run_scene(quench, 20, 1e-12);

    // RKL2 conduction across ranks (conduction.hpp): a strong conduction on a temperature
    // wave, so that each step takes several stages, each exchanging the ghosts' values.
    Scene hot = lattice("RKL2 conduction", 12, 0.4, 0.01, 6);
    hot.params.n_ngb = 50;
    hot.params.kappa0 = 2.0;
    hot.params.conduction_integrator = ConductionIntegrator::rkl2;
    for (std::size_t i = 0; i < hot.n; ++i)
      hot.u[i] *= 1.0 + 0.5 * std::sin(2.0 * 3.141592653589793 * hot.pos[3 * i]);
    run_scene(hot, 20, 1e-12, false, false, false, 3);

    Scene one_cell = lattice("one cell", 4, 0.3, 0.05, 2);
    one_cell.params.n_ngb = 30;  // > 4 pi W(0) / 3 = 20.6: below, the self term alone is too much
    run_scene(one_cell, 20, 1e-12, true);

    run_scene(sparse("wide kernels", 300, 80, 3), 20, 1e-12);

    Scene stream = lattice("streaming", 10, 0.3, 0.0, 4);
    stream.params.n_ngb = 40;
    for (std::size_t i = 0; i < stream.n; ++i) stream.vel[3 * i] = 20.0;  // crosses domains
    stream.params.dt_max = 2e-3;
    run_scene(stream, 20, 1e-12, false, true);

    // A flow converging on x = 0.7: the ranks' counts drift apart, the cells are
    // repartitioned (rebalance) and the particles follow (migration).
    Scene converge = lattice("converging", 10, 0.3, 0.0, 5);
    converge.params.n_ngb = 40;
    for (std::size_t i = 0; i < converge.n; ++i)
      converge.vel[3 * i] = -1.5 * std::sin(2.0 * 3.141592653589793 * (converge.pos[3 * i] - 0.7));
    converge.params.dt_max = 2e-3;
    run_scene(converge, 40, 1e-12, false, true, true);
  }
  int failures = check::failures;
  MPI_Bcast(&failures, 1, MPI_INT, 0, MPI_COMM_WORLD);
  const int rc = rank == 0 ? check::report("test_mpi_step") : (failures ? 1 : 0);
  MPI_Finalize();
  return rc;
}
