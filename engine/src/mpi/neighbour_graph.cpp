#include "spinodal/mpi/neighbour_graph.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace spinodal {

namespace {

// Along one axis of n cells of size cs: the cells j whose nearest periodic image lies
// within `reach` of cell i, with the gap between the two cells (0 for adjacent ones),
// measured as Halo's selection measures it.
struct AxisCell {
  int j;
  double gap;
};
std::vector<AxisCell> axis_cells(int i, int n, double cs, double reach) {
  const int k = static_cast<int>(std::ceil(reach / cs));
  std::vector<AxisCell> out;
  if (2 * k + 1 >= n) {
    for (int j = 0; j < n; ++j) {
      const int d = ((j - i) % n + n) % n;
      const int m = std::min(d, n - d);
      out.push_back({j, std::max(0, m - 1) * cs});
    }
  } else {
    for (int o = -k; o <= k; ++o)
      out.push_back({((i + o) % n + n) % n, std::max(0, std::abs(o) - 1) * cs});
  }
  return out;
}

}  // namespace

NeighbourGraph::~NeighbourGraph() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (graph_ != MPI_COMM_NULL && !finalized) MPI_Comm_free(&graph_);
}

bool NeighbourGraph::ensure(const Domain& d, double reach) {
  if (graph_ != MPI_COMM_NULL && generation_ == d.generation() && reach <= reach_) return false;
  build(d, kReachSlack * reach);
  return true;
}

void NeighbourGraph::build(const Domain& d, double reach) {
  const int me = d.rank(), size = d.size();
  const auto& nc = d.cells_per_side();
  const auto& cs = d.cell_size();
  index_.assign(size, -1);
  // Per other rank, the cells of mine within reach of one of its cells (ascending).
  std::vector<std::vector<int>> by_rank(size);
  std::vector<int> seen(size, -1);
  near_remote_.clear();
  for (int c = 0; c < d.n_cells(); ++c) {
    if (d.owner_of_cell(c) != me) continue;
    const int ic[3] = {c / (nc[1] * nc[2]), (c / nc[2]) % nc[1], c % nc[2]};
    const std::vector<AxisCell> ax = axis_cells(ic[0], nc[0], cs[0], reach);
    const std::vector<AxisCell> ay = axis_cells(ic[1], nc[1], cs[1], reach);
    const std::vector<AxisCell> az = axis_cells(ic[2], nc[2], cs[2], reach);
    bool near = false;
    for (const AxisCell& x : ax)
      for (const AxisCell& y : ay)
        for (const AxisCell& z : az) {
          if (x.gap * x.gap + y.gap * y.gap + z.gap * z.gap >= reach * reach) continue;
          const int r = d.owner_of_cell((x.j * nc[1] + y.j) * nc[2] + z.j);
          if (r == me || seen[r] == c) continue;
          seen[r] = c;
          by_rank[r].push_back(c);
          near = true;
        }
    if (near) near_remote_.push_back(c);
  }
  ranks_.clear();
  boundary_.clear();
  for (int r = 0; r < size; ++r)
    if (!by_rank[r].empty()) {
      index_[r] = static_cast<int>(ranks_.size());
      ranks_.push_back(r);
      boundary_.push_back(std::move(by_rank[r]));
    }
  if (graph_ != MPI_COMM_NULL) MPI_Comm_free(&graph_);
  // The relation is symmetric: the sources are the destinations. A rank without
  // neighbours passes a valid (unused) array.
  const int degree = static_cast<int>(ranks_.size());
  int none = 0;
  const int* list = degree > 0 ? ranks_.data() : &none;
  MPI_Dist_graph_create_adjacent(d.comm(), degree, list, MPI_UNWEIGHTED, degree, list,
                                 MPI_UNWEIGHTED, MPI_INFO_NULL, 0, &graph_);
  reach_ = reach;
  generation_ = d.generation();
  ++builds_;
}

std::vector<double> exchange_neighbour_rows(const NeighbourGraph& g,
                                            const std::vector<std::vector<double>>& send) {
  const std::vector<int>& ranks = g.ranks();
  const int n = static_cast<int>(ranks.size());
  for (std::size_t r = 0; r < send.size(); ++r)
    if (!send[r].empty() && g.index_of(static_cast<int>(r)) < 0)
      throw std::logic_error("halo exchange: rows for a rank outside the neighbour graph");
  // One slot more than the degree, so that no array is empty (a valid buffer always).
  std::vector<int> send_counts(n + 1, 0), recv_counts(n + 1, 0), send_displ(n + 1, 0),
      recv_displ(n + 1, 0);
  long total_send = 0;
  for (int k = 0; k < n; ++k) {
    const std::vector<double>& rows = send[ranks[k]];
    if (rows.size() > static_cast<std::size_t>(INT32_MAX))
      throw std::runtime_error("halo exchange: more than 2^31 doubles to one rank");
    send_counts[k] = static_cast<int>(rows.size());
    send_displ[k] = static_cast<int>(total_send);
    total_send += send_counts[k];
  }
  MPI_Neighbor_alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, g.comm());
  long total_recv = 0;
  for (int k = 0; k < n; ++k) {
    recv_displ[k] = static_cast<int>(total_recv);
    total_recv += recv_counts[k];
  }
  std::vector<double> flat_send(static_cast<std::size_t>(total_send) + 1);
  for (int k = 0; k < n; ++k)
    std::copy(send[ranks[k]].begin(), send[ranks[k]].end(), flat_send.begin() + send_displ[k]);
  std::vector<double> recv(static_cast<std::size_t>(total_recv) + 1);
  MPI_Neighbor_alltoallv(flat_send.data(), send_counts.data(), send_displ.data(), MPI_DOUBLE,
                         recv.data(), recv_counts.data(), recv_displ.data(), MPI_DOUBLE, g.comm());
  recv.pop_back();
  return recv;
}

}  // namespace spinodal
