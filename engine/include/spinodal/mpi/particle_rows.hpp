// The rows of doubles in which particles travel between ranks (mpi/domain.hpp): every field
// of particle_fields.hpp marked kMigrates, so a particle keeps all it had.
#pragma once

#include <cstddef>
#include <vector>

#include "spinodal/particles.hpp"

namespace spinodal {

// A migrating particle: its whole integrated and predicted state (kStateWidth doubles).
constexpr int kStateWidth = row_width(kMigrates);
void pack_state(const Particles& p, std::size_t i, std::vector<double>& out);
void unpack_state(Particles& p, std::size_t i, const double* row);

}  // namespace spinodal
