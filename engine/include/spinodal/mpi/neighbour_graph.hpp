// The ranks one rank's halo can involve (mpi/halo.hpp), as an MPI distributed graph
// communicator, so that the halo's exchanges are neighbourhood collectives
// (MPI_Neighbor_alltoall(v)) over a few ranks instead of all of them.
//
// Built for a reach R (a length): the neighbours of a rank are the other ranks owning a
// cell whose box lies within R (nearest periodic image) of a box of one of its cells. The
// relation is symmetric, so every neighbour is both a source and a destination. For each
// neighbour, the graph keeps the rank's cells within R of the neighbour's cells (its
// boundary cells towards that neighbour): the cells whose largest h the neighbour may need
// (Halo::exchange sends those instead of reducing the h of every cell over all ranks).
//
// A halo of reach margin * h_max <= R involves only neighbours. The graph is rebuilt when
// the cells change owner (Domain::generation) or the reach outgrows R, and then for
// kReachSlack times the reach, so that a slowly growing h rebuilds it rarely.
#pragma once

#include <mpi.h>

#include <vector>

#include "spinodal/mpi/domain.hpp"

namespace spinodal {

class NeighbourGraph {
 public:
  static constexpr double kReachSlack = 1.5;

  NeighbourGraph() = default;
  NeighbourGraph(const NeighbourGraph&) = delete;
  NeighbourGraph& operator=(const NeighbourGraph&) = delete;
  ~NeighbourGraph();

  // Rebuilds the graph if `reach` (the same on every rank) exceeds the one it was built
  // for or the cells changed owner (collective over the domain's communicator). Returns
  // whether it rebuilt.
  bool ensure(const Domain& d, double reach);

  MPI_Comm comm() const { return graph_; }
  // Neighbour ranks, ascending (the order of the graph's sources and destinations).
  const std::vector<int>& ranks() const { return ranks_; }
  // Index of rank r among ranks(), -1 when r is not a neighbour.
  int index_of(int r) const { return index_[r]; }
  // This rank's cells within the reach of neighbour k's cells, ascending.
  const std::vector<int>& boundary(int k) const { return boundary_[k]; }
  // This rank's cells within the reach of any other rank's cell, ascending.
  const std::vector<int>& near_remote() const { return near_remote_; }
  double reach() const { return reach_; }
  long builds() const { return builds_; }

 private:
  void build(const Domain& d, double reach);

  MPI_Comm graph_ = MPI_COMM_NULL;
  double reach_ = 0.0;
  long generation_ = -1;
  long builds_ = 0;
  std::vector<int> ranks_, index_;
  std::vector<std::vector<int>> boundary_;
  std::vector<int> near_remote_;
};

// Rows of doubles to every neighbour and back (MPI_Neighbor_alltoall of the counts, then
// MPI_Neighbor_alltoallv). send[r] holds the rows for rank r (empty unless r is a
// neighbour; indexed by rank). Returns the rows received, neighbour by neighbour in rank
// order, as the all-rank exchange (mpi/exchange.hpp) orders them.
std::vector<double> exchange_neighbour_rows(const NeighbourGraph& g,
                                            const std::vector<std::vector<double>>& send);

}  // namespace spinodal
