// Every per-particle array of the engine, declared once. The storage (particles.hpp), the
// cell sort, growing and compacting the arrays, the rows in which particles migrate
// between MPI ranks (mpi/particle_rows.hpp), the fields saved in a checkpoint, the
// fields gathered or set by particle id and the Python views (python/src/bindings.cpp,
// spinodal._engine.particle_fields()) are all derived from this one list, so a new field
// is one line here plus the code that computes or reads it.
//
// X(type, member, kind, flags, initial value, description):
//   type     Vec3Array (3 components, component-blocked), Scalars or Ids
//   kind     state: integrated in time or carried from step to step;
//            derived: recomputed from the state by the density and force passes;
//            scratch: work space of a pass, never copied with the particles
//   flags    kSorted    permuted with the particles by the cell sort (a field without it
//                       is recomputed after every sort before anything reads it)
//            kMigrates  travels with a particle that changes rank
//            kSaved     part of a saved state (checkpoint): with the ids and the clock,
//                       enough to continue a run to the bit
//            kFixed     never changes during a run (masses): not settable by id
//            kOnDemand  sized only while a pass uses it (else empty)
//   initial  value of a particle that is added (halo ghosts, particles that arrive)
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace spinodal {

struct Vec3Array;
using Scalars = std::vector<double>;
using Ids = std::vector<std::int64_t>;

enum class FieldKind { state, derived, scratch };

enum FieldFlag : unsigned {
  kSorted = 1u << 0,
  kMigrates = 1u << 1,
  kSaved = 1u << 2,
  kFixed = 1u << 3,
  kOnDemand = 1u << 4,
};

// The order of the saved fields is the order of the variables of a saved state.
#define SPINODAL_PARTICLE_FIELDS(X)                                                              \
  X(Vec3Array, pos, state, kSorted | kMigrates | kSaved, 0.0, "position, wrapped into the box")  \
  X(Vec3Array, vel, state, kSorted | kMigrates | kSaved, 0.0, "velocity")                        \
  X(Vec3Array, vel_pred, state, kSorted | kMigrates, 0.0,                                        \
    "velocity predicted to the end of the step, used by the passes (kick-drift-kick)")           \
  X(Scalars, u, state, kSorted | kMigrates | kSaved, 0.0, "internal energy per mass")            \
  X(Scalars, u_pred, state, kSorted | kMigrates, 0.0,                                            \
    "internal energy predicted to the end of the step")                                          \
  X(Scalars, mass, state, kSorted | kMigrates | kSaved | kFixed, 0.0, "mass")                    \
  X(Ids, ids, state, kSorted | kMigrates, 0.0,                                                   \
    "index in the initial conditions (the arrays are kept in cell order)")                       \
  X(Scalars, h, state, kSorted | kMigrates | kSaved, 0.0,                                        \
    "smoothing length (eq. 5), predicted from continuity between steps")                         \
  X(Scalars, rho, derived, kMigrates | kSaved, 0.0, "density (eq. 5)")                           \
  X(Scalars, f, derived, kSaved, 0.0, "grad-h factor (eq. 7)")                                   \
  X(Scalars, P, derived, kSaved, 0.0, "pressure (eq. 12)")                                       \
  X(Scalars, T, derived, kSaved, 0.0, "temperature (eq. 13)")                                    \
  X(Scalars, c, derived, kSaved, 0.0, "sound speed of the repulsive part (Courant condition)")   \
  X(Scalars, c_visc, derived, 0, 0.0,                                                            \
    "sound speed of the viscosity (Params::viscosity_sound_speed)")                              \
  X(Scalars, balsara, derived, 0, 1.0, "Balsara factor (balsara.hpp; 1 when the switch is off)") \
  X(Scalars, div_v, derived, kOnDemand, 0.0, "div v, for the Balsara switch only")               \
  X(Scalars, curl_v, derived, kOnDemand, 0.0, "|curl v|, for the Balsara switch only")           \
  X(Vec3Array, acc, derived, kMigrates | kSaved, 0.0, "acceleration (eq. 6 and viscosity)")      \
  X(Scalars, dudt, derived, kMigrates | kSaved, 0.0, "du/dt (eqs. 8-10 and viscous heating)")    \
  X(Scalars, vsig, derived, kSaved, 0.0, "largest pair signal speed (Courant condition)")        \
  X(Scalars, drho_dt, derived, kMigrates | kSaved, 0.0, "drho/dt, for the h prediction")         \
  X(Scalars, rho_rate_prev, state, kSorted | kMigrates | kSaved, 0.0,                            \
    "(drho/dt)/rho of the step before, for the second-order h prediction (density.hpp)")         \
  X(Scalars, scratch_pf, scratch, kOnDemand, 0.0, "f P / rho^2 of the force pass")               \
  X(Scalars, scratch_inv_h, scratch, kOnDemand, 0.0, "1/h of the force pass, drho/dh before it") \
  X(Scalars, scratch_slot_sums, scratch, kOnDemand, 0.0,                                         \
    "the pair sums of every slot after the first (slot_sums.hpp)")

struct FieldInfo {
  const char* name;
  FieldKind kind;
  unsigned flags;
  double initial;
  int components;
  const char* description;
  constexpr bool has(unsigned flag) const { return (flags & flag) != 0; }
  // Copied with the particles (resized, compacted): every field but scratch.
  constexpr bool per_particle() const { return kind != FieldKind::scratch; }
};

template <class T>
constexpr int kComponents = 1;
template <>
constexpr int kComponents<Vec3Array> = 3;

#define SPINODAL_FIELD_INFO(type, member, kind, flags, initial, description) \
  FieldInfo{#member, FieldKind::kind, flags, initial, kComponents<type>, description},
inline constexpr FieldInfo kParticleFields[] = {SPINODAL_PARTICLE_FIELDS(SPINODAL_FIELD_INFO)};
#undef SPINODAL_FIELD_INFO

// Doubles in one particle's row of the fields that have all of `flags` (ids count as one).
constexpr int row_width(unsigned flags) {
  int width = 0;
  for (const FieldInfo& f : kParticleFields)
    if ((f.flags & flags) == flags) width += f.components;
  return width;
}

}  // namespace spinodal
