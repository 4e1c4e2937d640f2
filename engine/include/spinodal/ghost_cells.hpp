// Which cells of a rank's neighbour grid the pair passes must visit when the grid also
// holds ghosts (halo.hpp): a cell's pairs matter only if the cell or one of its pair cells
// holds a particle the rank owns. A pair between two ghosts gives only to ghosts, whose
// sums are discarded, and a wide halo holds many such pairs.
#pragma once

#include <vector>

#include "spinodal/cell_grid.hpp"

namespace spinodal {

class GhostCells {
 public:
  // No ghosts (nullptr): every cell is visited.
  GhostCells(const CellGrid& grid, const unsigned char* ghost) {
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

 private:
  std::vector<unsigned char> owned_;  // empty: no ghosts
};

}  // namespace spinodal
