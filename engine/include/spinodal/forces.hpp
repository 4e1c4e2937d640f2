// The force pass: accelerations (eq. 6 plus viscosity) and du/dt (eq. 8, viscous heating,
// conduction eqs. 9-10) from every pair with r_ij < max(h_i, h_j).
//
// Every pair is visited once and gives to both sides (Newton's third law), which halves
// the pair work. Each thread adds into its own sums (the particle arrays for the first,
// scratch for the others), summed at the end of the pass, so no atomics are needed.
// Modules switched off are compiled out of the loop.
#pragma once

#include "spinodal/cell_grid.hpp"
#include "spinodal/conduction_pairs.hpp"
#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

// Uses p.pos, p.vel_pred, p.rho, p.h, p.f, p.P, p.T, p.c, p.mass. Writes p.acc, p.dudt and
// p.vsig (largest pair signal speed, for the Courant condition). Given `record`, conduction
// is left out of du/dt and its pair coefficients are recorded there instead, for the RKL2
// stages (conduction.hpp). `ghost` (optional, one flag per particle): copies of other
// ranks' particles (mpi/halo.hpp), whose own sums are not needed; pairs of ghosts are skipped.
void compute_forces(Particles& p, const CellGrid& grid, const Params& params,
                    ConductionPairs* record = nullptr, const unsigned char* ghost = nullptr);

}  // namespace spinodal
