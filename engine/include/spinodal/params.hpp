// Every physics and numerics parameter of a run, with the paper's values as defaults.
#pragma once

#include "spinodal/eos.hpp"
#include "spinodal/select_path.hpp"

namespace spinodal {

enum class ThermostatKind {
  none,       // pure thermal (PT): no heat bath, tau -> infinity
  scaling,    // scaling thermostat (ST): mean temperature set to T0 every step, tau -> 0
  timescale,  // time-scale thermostat, eqs. 14-16
};

// The sound speed c_i inside the viscosity's signal velocity v_sig = c_i + c_j - 3 w_ij
// (eq. 11). The paper says only "an estimate of the sound velocity" in "the standard
// implementation of artificial viscosity in Gadget-2"; the choice sets how hard the
// viscosity damps the short unstable modes, hence the onset time. The Courant condition
// always uses the repulsive-part speed (eos.hpp), whatever is chosen here, so a weaker
// viscosity never makes the step unsafe.
enum class ViscositySoundSpeed {
  repulsive,  // sqrt(2 k_b T)/(1 - b rho): the repulsive part of eq. 12 (>= c_s, > 0)
  adiabatic,  // the adiabatic c_s, its real part: sqrt(max(c_s^2, 0))
  gadget2,    // Gadget-2's hydra.c: sqrt(gamma P / rho), with P <= 0 giving 0
};

// How heat conduction (eqs. 9-10) is integrated in time (conduction.hpp).
enum class ConductionIntegrator {
  in_force_pass,  // explicit, inside the force pass: dt <= conduction_factor h^2 k_b / kappa0
  rkl2,           // RKL2 super-steps every step: the step is not limited by conduction
  // Each step the cheaper of the two: RKL2 where the explicit limit is below the other
  // limits (it then sets the step: dilute, hot or finely resolved scenes), else in the
  // force pass (RKL2's stages would cost more than they save).
  automatic,
};

struct PhysicsSwitches {
  bool momentum = true;    // integrate eq. 6; off = frozen particles (conduction-only scenes)
  bool viscosity = true;   // artificial viscosity, eq. 11
  bool conduction = true;  // heat conduction, eqs. 9-10 (also off when kappa0 = 0)
};

struct Params {
  VdwEos eos{};
  int n_ngb = 250;          // mass-weighted neighbour number defining h
  double alpha_visc = 1.0;  // artificial viscosity constant alpha (eq. 11)
  ViscositySoundSpeed viscosity_sound_speed = ViscositySoundSpeed::gadget2;
  double gadget_gamma = 5.0 / 3.0;  // Gadget-2's GAMMA, used by ViscositySoundSpeed::gadget2
  // Gadget-2's Balsara switch: Pi_ij scaled by (f_i + f_j)/2 with
  // f = |div v| / (|div v| + |curl v| + 1e-4 c/h), which spares shear flows.
  bool balsara = true;
  double kappa0 = 0.05;  // kappa = kappa0 rho (eq. 10)
  ThermostatKind thermostat = ThermostatKind::none;
  double T0 = 0.8;       // heat-bath temperature
  double tau = 1.0;      // thermalization time scale (time-scale kind only)
  double dt_max = 5e-4;  // largest step
  double courant = 0.3;  // dt <= courant * h_i / v_sig,i  (h = support radius)
  // dt <= factor h_i^2 k_b / kappa0: explicit conduction is stable while dt times the
  // fastest decay rate of the SPH conduction operator (about 34-59 kappa0 / h^2 on a
  // lattice, measured) stays below 1.
  double conduction_factor = 0.015;
  ConductionIntegrator conduction_integrator = ConductionIntegrator::automatic;
  // Most RKL2 stages per step: dt <= dt_explicit (s^2 + s - 2)/4 with s this number.
  int conduction_max_stages = 20;
  // `automatic` takes RKL2 when the other limits allow at least this many explicit
  // conduction steps: an RKL2 step costs more than an explicit one at N_ngb = 250
  // (1.26-1.27 x measured, benchmarks/README.md), so below about 1.3 it would lose.
  double conduction_rkl2_ratio = 1.3;
  double acceleration_factor = 0.3;  // dt <= factor * sqrt(h_i / |a_i|)
  // dt <= factor * T_i / |dT_i/dt| (timestep.cpp); 0 switches the limit off.
  double temperature_factor = 0.3;
  // Relative tolerance of the mass in the kernel, (4 pi/3) h^3 rho = N_ngb m, in the h
  // solve (h to a third of it). 1e-4 is what production SPH codes use; the density always
  // belongs exactly to the h it was summed with, so only the grad-h link between the two
  // carries this error. Tighter costs a Newton solve for many particles every step.
  double h_tolerance = 1e-4;
  // Mean number of particles per neighbour-search cell (speed only): about 20 was fastest
  // at N_ngb = 64 and 250 alike (benchmarks/README.md). Cells follow the mean density,
  // not h, so a wide vapour kernel does not coarsen the grid of the liquid.
  double cell_particles = 20.0;
  // The form of the pair selection (select_path.hpp; speed only, every form gives the same
  // bits): automatic takes the fastest measured on this CPU; the Simulation resolves it.
  SelectPath select_path = SelectPath::automatic;
  PhysicsSwitches physics{};
  int threads = 0;  // 0: OpenMP default
  // Slots of the pair sums (slot_sums.hpp): a run gives the same bits for any number of
  // threads at one value of this, and its pair passes keep at most this many threads busy.
  int sum_slots = 4;
};

constexpr int kMaxSumSlots = 256;

}  // namespace spinodal
