// Changing which particles a rank holds (domain.hpp, halo.hpp): compacting the arrays to
// a subset, growing them, and the rows of doubles in which particles travel between ranks.
// Every per-particle array of Particles is handled, so a particle keeps all it had.
#pragma once

#include <cstddef>
#include <vector>

#include "spinodal/particles.hpp"

namespace spinodal {

// Keeps particles keep[0], keep[1], ... (in that order) and drops the others.
void keep_particles(Particles& p, const std::vector<std::size_t>& keep);

// Resizes to n particles, keeping the first min(n, p.n) as they are (new ones zero).
void resize_particles(Particles& p, std::size_t n);

// A migrating particle: its whole integrated and predicted state (kStateWidth doubles).
constexpr int kStateWidth = 21;
void pack_state(const Particles& p, std::size_t i, std::vector<double>& out);
void unpack_state(Particles& p, std::size_t i, const double* row);

}  // namespace spinodal
