// The halo's neighbour graph (mpi/neighbour_graph.hpp), run under `mpirun -n R` (ctest:
// R = 2, 3, 4, oversubscribed). For random particles with narrow and with domain-wide
// kernels: the graph is symmetric, MPI's view of it is the graph's list, its neighbours
// are exactly the ranks owning a cell within its reach of one of this rank's cells (by a
// brute-force scan of all cell pairs), every rank the halo sends particles to or receives
// them from is a neighbour, and the graph is rebuilt only when the reach outgrows it.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "check.hpp"
#include "spinodal/mpi/domain.hpp"
#include "spinodal/mpi/halo.hpp"

using namespace spinodal;

namespace {

// This rank's particles of n random ones in `box` with h in [h_lo, 2 h_lo].
Particles own_particles(const Domain& d, const std::array<double, 3>& box, std::size_t n,
                        double h_lo, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<double> x(n), y(n), z(n), h(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = uni(rng) * box[0];
    y[i] = uni(rng) * box[1];
    z[i] = uni(rng) * box[2];
    h[i] = h_lo * (1.0 + uni(rng));
  }
  Particles p;
  for (std::size_t i = 0; i < n; ++i)
    if (d.owner_of(x[i], y[i], z[i]) == d.rank()) {
      resize_particles(p, p.n + 1);
      const std::size_t k = p.n - 1;
      p.pos.x()[k] = x[i];
      p.pos.y()[k] = y[i];
      p.pos.z()[k] = z[i];
      p.h[k] = h[i];
      p.mass[k] = 1.0 / static_cast<double>(n);
      p.ids[k] = static_cast<std::int64_t>(i);
    }
  return p;
}

// The ranks owning a cell within `reach` (nearest image, gaps between cell boxes) of one
// of this rank's cells, by every pair of cells.
std::set<int> brute_force_neighbours(const Domain& d, double reach) {
  const auto& nc = d.cells_per_side();
  const auto& cs = d.cell_size();
  auto coord = [&](int c, int a) {
    return a == 0 ? c / (nc[1] * nc[2]) : a == 1 ? (c / nc[2]) % nc[1] : c % nc[2];
  };
  std::set<int> out;
  for (int c = 0; c < d.n_cells(); ++c) {
    if (d.owner_of_cell(c) != d.rank()) continue;
    for (int o = 0; o < d.n_cells(); ++o) {
      if (d.owner_of_cell(o) == d.rank()) continue;
      double g2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        const int di = std::abs(coord(c, a) - coord(o, a));
        const double gap = std::max(0, std::min(di, nc[a] - di) - 1) * cs[a];
        g2 += gap * gap;
      }
      if (g2 < reach * reach) out.insert(d.owner_of_cell(o));
    }
  }
  return out;
}

void check_graph(const Domain& d, const Halo& halo, const Particles& p, const char* scene) {
  const NeighbourGraph& g = halo.graph();
  const int size = d.size(), me = d.rank();
  char what[160];
  // Symmetric: the adjacency matrix from every rank's list.
  std::vector<int> row(size, 0), all(static_cast<std::size_t>(size) * size);
  for (int r : g.ranks()) row[r] = 1;
  MPI_Allgather(row.data(), size, MPI_INT, all.data(), size, MPI_INT, d.comm());
  for (int r = 0; r < size; ++r)
    for (int s = 0; s < size; ++s) {
      std::snprintf(what, sizeof what, "%s: graph symmetric (%d, %d)", scene, r, s);
      check::truth(all[r * size + s] == all[s * size + r], what);
    }
  // MPI's graph is the list, sources and destinations alike.
  int in = 0, out = 0, weighted = 0;
  MPI_Dist_graph_neighbors_count(g.comm(), &in, &out, &weighted);
  std::vector<int> src(in + 1), dst(out + 1);
  MPI_Dist_graph_neighbors(g.comm(), in, src.data(), MPI_UNWEIGHTED, out, dst.data(),
                           MPI_UNWEIGHTED);
  src.resize(in);
  dst.resize(out);
  std::snprintf(what, sizeof what, "%s: MPI's sources and destinations are the list", scene);
  check::truth(src == g.ranks() && dst == g.ranks(), what);
  // Exactly the ranks owning cells within the graph's reach.
  const std::set<int> want = brute_force_neighbours(d, g.reach());
  std::snprintf(what, sizeof what, "%s: neighbours are the owners of cells within reach", scene);
  check::truth(std::set<int>(g.ranks().begin(), g.ranks().end()) == want, what);
  // Every rank particles go to or come from is a neighbour.
  for (int r = 0; r < size; ++r)
    if (halo.n_sent(r) > 0) {
      std::snprintf(what, sizeof what, "%s: rank %d sends to neighbour %d", scene, me, r);
      check::truth(g.index_of(r) >= 0, what);
    }
  for (std::size_t i = halo.n_owned(); i < p.n; ++i) {
    const int from = d.owner_of(p.pos.x()[i], p.pos.y()[i], p.pos.z()[i]);
    if (g.index_of(from) < 0) {
      std::snprintf(what, sizeof what, "%s: ghost from neighbour %d", scene, from);
      check::truth(false, what);
      break;
    }
  }
}

void scene(MPI_Comm comm, const char* name, std::size_t n, double h_lo, unsigned seed) {
  const std::array<double, 3> box = {1.0, 0.8, 1.3};
  Domain d(comm, box, n, 8.0);
  std::vector<double> x, y, z;  // an even partition by particle count
  {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      x.push_back(uni(rng) * box[0]);
      y.push_back(uni(rng) * box[1]);
      z.push_back(uni(rng) * box[2]);
      uni(rng);
    }
  }
  d.partition_all(x.data(), y.data(), z.data(), n);
  Particles p = own_particles(d, box, n, h_lo, seed);
  Halo halo;
  halo.exchange(p, d, 1.05);
  check_graph(d, halo, p, name);
  long ghosts = static_cast<long>(halo.n_ghosts()), total = 0;
  MPI_Allreduce(&ghosts, &total, 1, MPI_LONG, MPI_SUM, comm);
  char what[160];
  std::snprintf(what, sizeof what, "%s: the halo holds ghosts", name);
  check::truth(d.size() == 1 || total > 0, what);
  // The same reach again: no rebuild; twice the margin (past the slack): one.
  halo.drop(p);
  halo.exchange(p, d, 1.05);
  std::snprintf(what, sizeof what, "%s: same reach, no rebuild", name);
  check::truth(halo.stats().graph_builds == 1, what);
  halo.drop(p);
  halo.exchange(p, d, 2.0);
  std::snprintf(what, sizeof what, "%s: a wider reach rebuilds", name);
  check::truth(halo.stats().graph_builds == 2, what);
  check_graph(d, halo, p, name);
  halo.drop(p);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  scene(MPI_COMM_WORLD, "narrow kernels", 3000, 0.04, 7);
  scene(MPI_COMM_WORLD, "kernels wider than a domain", 400, 0.35, 11);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int local = check::failures, failures = 0;
  MPI_Allreduce(&local, &failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  const int code = rank == 0 ? check::report("test_neighbour_graph") : (failures ? 1 : 0);
  MPI_Finalize();
  return failures ? 1 : code;
}
