// Which pairs the pair passes must visit when a rank's neighbour grid also holds ghosts
// (mpi/halo.hpp): a pair between two ghosts gives only to ghosts, whose sums are discarded,
// and a halo holds many such pairs. A cell's pairs matter only if the cell or one of its
// pair cells holds a particle the rank owns; a cell of ghosts only needs its pairs with
// own particles (its own particles stay in its buffer, first, as the loops expect).
#pragma once

#include <vector>

#include "spinodal/cell_grid.hpp"

namespace spinodal {

class GhostCells {
 public:
  // No ghosts (nullptr): every cell is visited.
  GhostCells(const CellGrid& grid, const unsigned char* ghost) : ghost_(ghost) {
    if (ghost == nullptr) return;
    owned_.assign(grid.n_cells(), 0);
    for (int c = 0; c < grid.n_cells(); ++c)
      for (std::size_t i = grid.cell_begin(c); i < grid.cell_end(c); ++i)
        if (!ghost[i]) {
          owned_[c] = 1;
          break;
        }
  }
  // Whether the pairs of cell c with `cells` (its pair_cells) can give to an owned particle.
  bool needed(int c, const std::vector<NeighbourCell>& cells) const {
    if (owned_.empty() || owned_[c]) return true;
    for (const NeighbourCell& nc : cells)
      if (owned_[nc.cell]) return true;
    return false;
  }

  // Whether a cell's pair buffer must hold particle j: always, unless the cell holds only
  // ghosts and j is a ghost of another cell.
  bool keeps(int c, std::size_t j, std::size_t begin, std::size_t end) const {
    return owned_.empty() || owned_[c] || !ghost_[j] || (j >= begin && j < end);
  }

 private:
  const unsigned char* ghost_;
  std::vector<unsigned char> owned_;  // empty: no ghosts
};

}  // namespace spinodal
