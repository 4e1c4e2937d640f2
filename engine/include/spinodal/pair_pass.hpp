// The skeleton of the pair-symmetric passes (density_pairs.cpp, forces.cpp), written once: each
// pass supplies only its per-pair physics, as an inline kernel (a template argument: no
// virtual call and no allocation in the pair loops).
//
// For every cell, the particles of the cell and of the cells whose pairs with it it owns
// (CellGrid::pair_cells) that lie within the larger of the cell's largest h and their own
// h of the cell's box are copied, shifted to the right periodic image, into contiguous
// buffers, the cell's own particles first and in order. Each particle i of the cell is
// then paired with the buffered particles after it that lie within max(h_i, h_j)
// (pair_select.hpp, by the form `path` of select_path.hpp), so every pair is visited once and gives
// to both sides. What the pairs give to the buffered particles is added to the slot's sums when the
// cell is done. Cells go to a fixed number of slots in round-robin chunks, each slot run by one
// thread at a time and summed in slot order at the end (slot_sums.hpp): the result is
// the same bits for any number of threads.
//
// A kernel has, for one thread (pointed at one slot's sums at a time):
//   void start(const PairBuffer& b)    the cell's PairBuffer (below) is complete: copy the
//                                      fields the pair physics reads of the b.size()
//                                      particles b.index, zero their sums and size the row
//                                      arrays for up to b.size() + 8 pairs
//   void row(std::size_t i, std::size_t li, const PairBuffer& b, std::size_t n_sel)
//                                      the pairs of particle i (at place li of the buffer)
//                                      with the places b.sel[0..n_sel)
//   void flush(const PairBuffer& b)    the buffer's sums into the slot's sums
// and a pass has:
//   void prepare(int slots)            once, before any cell, on one thread
//   Kernel kernel()                    each thread's kernel (its buffers, no sums yet)
//   void aim(Kernel& k, int slot)      zero slot's sums and point k at them
//   void fold()                        on every thread, once every slot is done: the
//                                      slots' sums into the results (fold_slot_sums)
//   void finish(std::size_t i)         every particle, once the sums are folded
// One kernel per thread, aimed at each of its slots in turn, and the slot's cells in a
// plain loop: with the kernel made per slot inside the slot loop and the cells visited
// through a callback, GCC 12 kept the pair loops' pointers on the stack and reloaded them
// in the loops (11 % more instructions in the pair passes, docs/performance.md).
#pragma once

#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "spinodal/cell_grid.hpp"
#include "spinodal/mpi/ghost_cells.hpp"
#include "spinodal/pair_select.hpp"
#include "spinodal/particles.hpp"
#include "spinodal/slot_sums.hpp"

namespace spinodal {

// What every pass buffers of a cell: where each particle came from, its shifted position
// and h^2 (for the pair selection), and the selection of one row.
struct PairBuffer {
  std::vector<std::size_t> index;
  std::vector<double> x, y, z, h2;
  std::vector<std::uint32_t> sel;
  std::size_t size() const { return x.size(); }
};

template <class Kernel>
void cell_pairs(const Particles& p, const CellGrid& grid, int c,
                const std::vector<NeighbourCell>& cells, const GhostCells& ghost_cells,
                SelectPath path, PairBuffer& b, Kernel& kernel) {
  b.index.clear();
  for (auto* v : {&b.x, &b.y, &b.z, &b.h2}) v->clear();
  auto h_of = [&](std::size_t j) { return p.h[j]; };
  const std::size_t begin = grid.cell_begin(c), end = grid.cell_end(c);
  grid.for_each_candidate(c, cells, p.pos.x(), p.pos.y(), p.pos.z(), grid.cell_hmax(c), h_of,
                          [&](std::size_t j, double xj, double yj, double zj) {
                            if (!ghost_cells.keeps(c, j, begin, end)) return;
                            b.index.push_back(j);
                            b.x.push_back(xj);
                            b.y.push_back(yj);
                            b.z.push_back(zj);
                            b.h2.push_back(p.h[j] * p.h[j]);
                          });
  const std::size_t nb = b.size();
  if (b.sel.size() < nb + 8) b.sel.resize(nb + 8);  // the longest row, in whole vectors
  kernel.start(b);
  for (std::size_t i = begin; i < end; ++i) {
    const std::size_t li = i - begin;  // i's own place in the buffer
    const std::size_t n_sel =
        select_pairs(path, p.pos.x()[i], p.pos.y()[i], p.pos.z()[i], p.h[i] * p.h[i], b.x.data(),
                     b.y.data(), b.z.data(), b.h2.data(), li + 1, nb, b.sel.data());
    kernel.row(i, li, b, n_sel);
  }
  kernel.flush(b);
}

template <class Pass>
void run_pair_pass(const Particles& p, const CellGrid& grid, const GhostCells& ghost_cells,
                   int slots, SelectPath path, Pass& pass) {
  const int n_cells = grid.n_cells();
  const std::size_t n = p.n;
#pragma omp parallel
  {
#pragma omp single
    pass.prepare(slots);
    // (The implicit barrier of single: the slots' scratch is sized.)
    std::vector<NeighbourCell> cells;
    PairBuffer b;
    auto kernel = pass.kernel();
#pragma omp for schedule(dynamic, 1)
    for (int s = 0; s < slots; ++s) {
      pass.aim(kernel, s);
      // Slot s's cells: the chunks of kSlotChunk cells s, s + slots, ... (slot_sums.hpp).
      for (int first = s * kSlotChunk; first < n_cells; first += slots * kSlotChunk) {
        const int last = std::min(n_cells, first + kSlotChunk);
        for (int c = first; c < last; ++c) {
          if (grid.cell_begin(c) == grid.cell_end(c)) continue;
          grid.pair_cells(c, cells);
          if (!ghost_cells.needed(c, cells)) continue;
          cell_pairs(p, grid, c, cells, ghost_cells, path, b, kernel);
        }
      }
    }
    // (The implicit barrier of the loop: every slot's sums are complete.)
    pass.fold();
#pragma omp barrier
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) pass.finish(i);
  }
}

}  // namespace spinodal
