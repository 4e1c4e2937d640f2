// Heat conduction (eqs. 9-10) integrated on its own, by Runge-Kutta-Legendre super-time-
// stepping (RKL2: Meyer, Balsara & Aslam 2012, MNRAS 422, 2102; as in Athena++ and
// MPI-AMRVAC).
//
// Explicit conduction is stable only for dt below about h^2 k_b / (59 kappa0)
// (Params::conduction_factor); at the paper's resolution that is 2-3 times shorter than
// the step hydrodynamics needs, so with conduction inside the force pass every run takes
// 2-3 times more steps than it must. RKL2 takes one step dt of the conduction equation
// in s stages, each a forward-Euler-like update, stable for
//   dt <= dt_explicit (s^2 + s - 2) / 4,
// so the number of conduction evaluations grows only as sqrt(dt / dt_explicit). It is
// second order in time and conserves sum m u exactly (every stage is a combination, with
// weights summing to one, of states and of pairwise antisymmetric rates).
//
// Coupling to the kick-drift-kick step (simulation.cpp): explicit conduction enters as a
// rate at the mid-step state, kicked by half steps like an acceleration. Here that rate is
// du/dt = du_C / dt, with du_C conduction's part of the RKL2 change over dt from the
// half-step energies u_{n+1/2} at the new positions x_{n+1}, the hydrodynamic du/dt held
// fixed as a source: over the two half kicks around x_{n+1}, u moves by conduction over
// [t_{n+1/2}, t_{n+3/2}] at the midpoint positions, which keeps the step second order (a
// plain split, hydrodynamics then conduction, is first order, and so is this without the
// source: tests/python/test_engine_physics.py). With positions and
// densities fixed, conduction is linear in u, T_i = (u_i + a rho_i)/k_b (eq. 13), and its
// pair coefficients do not change between stages: the force pass records them
// (conduction_pairs.hpp), and every stage is a cheap sweep over the stored pairs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "spinodal/cell_grid.hpp"
#include "spinodal/conduction_pairs.hpp"
#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

// Stages RKL2 needs for a step dt when explicit conduction is stable up to dt_explicit
// (at least 2; 0 when dt_explicit is infinite, i.e. no conduction).
int rkl2_stages(double dt, double dt_explicit);
// The longest step s stages can take.
double rkl2_max_step(double dt_explicit, int stages);

// What RKL2 needs from the other ranks of a distributed run (mpi/distributed.cpp): the
// smallest h over all of them, so that every rank takes the same stages, and, before each
// stage's rate, the stage values of the ghosts from their owners. A serial run has none.
struct ConductionSync {
  std::function<double(double)> global_min;   // the minimum of a value over the ranks
  std::function<void(double*)> ghost_values;  // values[ghost] = values[its owner's copy]
};

class ConductionStepper {
 public:
  // The part du of the change of the internal energies u over dt that conduction makes,
  // at the present positions, smoothing lengths and densities, from the pairs recorded by
  // this step's force pass (pairs()), with the rest of du/dt held at
  // `source`: du = Y(dt) - u - dt source for dY/dt = conduction(Y) + source, Y(0) = u.
  // The source carries the coupling of the two to second order. In as many stages as the
  // explicit limit at the present h needs. Returns the number of stages taken (0, and du
  // untouched, when conduction is off).
  // Across ranks (`sync` given) p holds the ghosts too, and the pairs include theirs;
  // du is right for the own particles only.
  int increment(const Particles& p, const Params& params, double dt, const double* u,
                const double* source, double* du, const ConductionSync* sync = nullptr);

  // du/dt of conduction for internal energies u at the stored pairs.
  void rate(const Particles& p, const Params& params, const double* u, double* dudt);
  ConductionPairs& pairs() { return pairs_; }

  std::size_t pair_count() const { return pairs_.pair_count(); }
  std::size_t memory_bytes() const;

 private:
  ConductionPairs pairs_;
  std::vector<double> temperature_, sums_;              // T of a stage; the slots' sums
  std::vector<double> y0_, y_prev_, y_prev2_, l0_, l_;  // RKL2 stages
};

}  // namespace spinodal
