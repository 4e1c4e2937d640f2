#include "spinodal/mpi/halo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "spinodal/mpi/exchange.hpp"
#include "spinodal/mpi/neighbour_graph.hpp"
#include "spinodal/mpi/particle_rows.hpp"

namespace spinodal {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

using Target = HaloTarget;

constexpr int kGhostWidth = 10;  // pos, vel_pred, mass, h, u_pred, id

// The targets of this rank's cells, from both sides of a pair: remote cells whose reach
// margin * H covers one of my cells, and remote cells within the reach of one of my cells.
// H: the largest h of each of my cells and of each remote cell in `remote` (the
// neighbours' cells within the graph's reach of mine, which holds every remote cell either
// side can reach); other entries 0. Only the cells named are visited, never the whole grid.
void halo_targets(const Domain& d, const NeighbourGraph& g, const std::vector<double>& H,
                  const std::vector<int>& remote, double margin,
                  std::vector<std::vector<Target>>& targets, std::vector<int>& filled) {
  const int me = d.rank();
  const auto& nc = d.cells_per_side();
  const auto& cs = d.cell_size();
  auto coords = [&](int c) {
    return std::array<int, 3>{c / (nc[1] * nc[2]), (c / nc[2]) % nc[1], c % nc[2]};
  };
  auto wrap = [&](int v, int d_) {
    // One period off is the common case (no division); wider kernels take the modulo.
    const int n = nc[d_];
    if (v >= 0 && v < n) return v;
    if (v < 0 && v >= -n) return v + n;
    if (v >= n && v < 2 * n) return v - n;
    return ((v % n) + n) % n;
  };
  auto visit_offsets = [&](int c, double radius, auto&& f) {
    const auto ic = coords(c);
    int k[3];
    for (int a = 0; a < 3; ++a) k[a] = static_cast<int>(std::ceil(radius / cs[a]));
    for (int ox = -k[0]; ox <= k[0]; ++ox)
      for (int oy = -k[1]; oy <= k[1]; ++oy)
        for (int oz = -k[2]; oz <= k[2]; ++oz) {
          const double gx = std::max(0, std::abs(ox) - 1) * cs[0];
          const double gy = std::max(0, std::abs(oy) - 1) * cs[1];
          const double gz = std::max(0, std::abs(oz) - 1) * cs[2];
          if (gx * gx + gy * gy + gz * gz >= radius * radius) continue;
          const int raw[3] = {ic[0] + ox, ic[1] + oy, ic[2] + oz};
          const int other = (wrap(raw[0], 0) * nc[1] + wrap(raw[1], 1)) * nc[2] + wrap(raw[2], 2);
          f(other, ic, raw);
        }
  };
  auto add = [&](int cell, const Target& t) {
    if (targets[cell].empty()) filled.push_back(cell);
    targets[cell].push_back(t);
  };
  for (int c : remote) {
    // Remote cell c reaches margin * H[c]: my cells there must send to its owner.
    const int owner = d.owner_of_cell(c);
    visit_offsets(c, margin * H[c], [&](int mine, const std::array<int, 3>& ic, const int* raw) {
      if (d.owner_of_cell(mine) != me || H[mine] == 0.0) return;
      // c's image as seen from `mine` (which sits at the wrapped raw position).
      Target t{owner, {}, margin * H[c]};
      for (int a = 0; a < 3; ++a) t.lo[a] = (wrap(raw[a], a) - (raw[a] - ic[a])) * cs[a];
      add(mine, t);
    });
  }
  for (int c : g.near_remote()) {
    if (H[c] == 0.0) continue;  // empty
    // My cell c reaches margin * (its particles' h): remote cells there. Those whose own
    // reach is at least c's already have c among their targets above, with a reach that
    // covers every particle of c: only the narrower ones are added here.
    visit_offsets(c, margin * H[c], [&](int other, const std::array<int, 3>&, const int* raw) {
      const int r = d.owner_of_cell(other);
      if (r == me || H[other] == 0.0 || H[other] >= H[c]) return;
      add(c, Target{r, {raw[0] * cs[0], raw[1] * cs[1], raw[2] * cs[2]}, 0.0});
    });
  }
}

}  // namespace

void Halo::exchange(Particles& p, const Domain& d, double margin) {
  const auto t0 = Clock::now();
  const int size = d.size();
  const auto& cs = d.cell_size();
  n_owned_ = p.n;
  if (H_.size() != static_cast<std::size_t>(d.n_cells())) {
    H_.assign(d.n_cells(), 0.0);
    targets_.assign(d.n_cells(), {});
  }
  // The largest predicted h in each of my cells.
  std::vector<int> cell(p.n);
  double h_max = 0.0;
  for (std::size_t i = 0; i < p.n; ++i) {
    cell[i] = d.cell_of(p.pos.x()[i], p.pos.y()[i], p.pos.z()[i]);
    H_[cell[i]] = std::max(H_[cell[i]], p.h[i]);
    h_max = std::max(h_max, p.h[i]);
  }
  // No pair of the halo reaches farther than margin * (largest h anywhere).
  MPI_Allreduce(MPI_IN_PLACE, &h_max, 1, MPI_DOUBLE, MPI_MAX, d.comm());
  if (graph_.ensure(d, margin * h_max)) ++stats_.graph_builds;
  stats_.neighbour_ranks = static_cast<long>(graph_.ranks().size());
  const std::vector<int> remote = exchange_cell_h(d);
  const auto t_select = Clock::now();

  std::vector<int> filled;
  halo_targets(d, graph_, H_, remote, margin, targets_, filled);

  // Every particle against its cell's targets, each particle at most once per rank.
  send_.assign(size, {});
  std::vector<std::vector<double>> rows(size);
  std::vector<int> last(size, -1);
  for (std::size_t i = 0; i < p.n; ++i) {
    const std::vector<Target>& ts = targets_[cell[i]];
    if (ts.empty()) continue;
    const double x = p.pos.x()[i], y = p.pos.y()[i], z = p.pos.z()[i];
    const double own_reach = margin * p.h[i];
    for (const Target& t : ts) {
      if (last[t.rank] == static_cast<int>(i)) continue;
      const double gx = std::max({0.0, t.lo[0] - x, x - t.lo[0] - cs[0]});
      const double gy = std::max({0.0, t.lo[1] - y, y - t.lo[1] - cs[1]});
      const double gz = std::max({0.0, t.lo[2] - z, z - t.lo[2] - cs[2]});
      const double reach = std::max(t.reach, own_reach);
      if (gx * gx + gy * gy + gz * gz >= reach * reach) continue;
      last[t.rank] = static_cast<int>(i);
      send_[t.rank].push_back(i);
      std::vector<double>& out = rows[t.rank];
      out.insert(out.end(), {x, y, z, p.vel_pred.x()[i], p.vel_pred.y()[i], p.vel_pred.z()[i],
                             p.mass[i], p.h[i], p.u_pred[i], id_to_double(p.ids[i])});
    }
  }
  for (const auto& r : rows) stats_.sent_doubles += static_cast<long>(r.size());
  for (const auto& list : send_) stats_.sent_particles += static_cast<long>(list.size());
  // Back to zeros for the next exchange, touching only the cells set.
  for (int c : filled) targets_[c].clear();
  for (int c : remote) H_[c] = 0.0;
  for (std::size_t i = 0; i < p.n; ++i) H_[cell[i]] = 0.0;
  stats_.selection_seconds += seconds_since(t_select);

  const std::vector<double> recv = exchange_neighbour_rows(graph_, rows);
  const std::size_t n_in = recv.size() / kGhostWidth;
  resize_particles(p, n_owned_ + n_in);
  ghost_slot_.resize(n_in);
  for (std::size_t k = 0; k < n_in; ++k) {
    const double* row = recv.data() + k * kGhostWidth;
    const std::size_t i = n_owned_ + k;
    p.pos.x()[i] = row[0];
    p.pos.y()[i] = row[1];
    p.pos.z()[i] = row[2];
    p.vel_pred.x()[i] = p.vel.x()[i] = row[3];
    p.vel_pred.y()[i] = p.vel.y()[i] = row[4];
    p.vel_pred.z()[i] = p.vel.z()[i] = row[5];
    p.mass[i] = row[6];
    p.h[i] = row[7];
    p.u_pred[i] = p.u[i] = row[8];
    p.ids[i] = double_to_id(row[9]);
    ghost_slot_[k] = i;
  }
  ghost_.assign(p.n, 0);
  std::fill(ghost_.begin() + static_cast<long>(n_owned_), ghost_.end(), 1);
  stats_.ghosts += static_cast<long>(n_in);
  stats_.seconds += seconds_since(t0);
}

std::vector<int> Halo::exchange_cell_h(const Domain& d) {
  // To each neighbour, the largest h of my non-empty cells within the graph's reach of its
  // cells, as (cell, h) pairs: all it may need of mine, since no halo reaches farther.
  std::vector<std::vector<double>> rows(d.size());
  for (std::size_t k = 0; k < graph_.ranks().size(); ++k) {
    std::vector<double>& out = rows[graph_.ranks()[k]];
    for (int c : graph_.boundary(static_cast<int>(k)))
      if (H_[c] > 0.0) out.insert(out.end(), {static_cast<double>(c), H_[c]});
    stats_.sent_doubles += static_cast<long>(out.size());
  }
  const std::vector<double> recv = exchange_neighbour_rows(graph_, rows);
  std::vector<int> remote(recv.size() / 2);
  for (std::size_t k = 0; k < remote.size(); ++k) {
    remote[k] = static_cast<int>(recv[2 * k]);
    H_[remote[k]] = recv[2 * k + 1];
  }
  return remote;
}

void Halo::reorder(const std::vector<std::int64_t>& order) {
  std::vector<std::size_t> where(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) where[order[k]] = k;
  for (auto& list : send_)
    for (std::size_t& i : list) i = where[i];
  for (std::size_t& i : ghost_slot_) i = where[i];
  for (std::size_t k = 0; k < order.size(); ++k)
    ghost_[k] = static_cast<std::size_t>(order[k]) >= n_owned_ ? 1 : 0;
}

void Halo::update_after_density(Particles& p, const Domain& d, bool velocity_gradient) {
  const auto t0 = Clock::now();
  const int width = velocity_gradient ? 5 : 3;
  std::vector<std::vector<double>> rows(d.size());
  for (int r = 0; r < d.size(); ++r) {
    rows[r].reserve(send_[r].size() * width);
    for (std::size_t i : send_[r]) {
      rows[r].insert(rows[r].end(), {p.h[i], p.rho[i], p.f[i]});
      if (velocity_gradient) rows[r].insert(rows[r].end(), {p.div_v[i], p.curl_v[i]});
    }
    stats_.sent_doubles += static_cast<long>(rows[r].size());
  }
  const std::vector<double> recv = exchange_neighbour_rows(graph_, rows);
  for (std::size_t k = 0; k < ghost_slot_.size(); ++k) {
    const double* row = recv.data() + k * width;
    const std::size_t i = ghost_slot_[k];
    p.h[i] = row[0];
    p.rho[i] = row[1];
    p.f[i] = row[2];
    if (velocity_gradient) {
      p.div_v[i] = row[3];
      p.curl_v[i] = row[4];
    }
  }
  stats_.seconds += seconds_since(t0);
}

void Halo::update_ghost_values(double* values, const Domain& d) {
  const auto t0 = Clock::now();
  std::vector<std::vector<double>> rows(d.size());
  for (int r = 0; r < d.size(); ++r) {
    rows[r].reserve(send_[r].size());
    for (std::size_t i : send_[r]) rows[r].push_back(values[i]);
    stats_.sent_doubles += static_cast<long>(rows[r].size());
  }
  const std::vector<double> recv = exchange_neighbour_rows(graph_, rows);
  for (std::size_t k = 0; k < ghost_slot_.size(); ++k) values[ghost_slot_[k]] = recv[k];
  stats_.seconds += seconds_since(t0);
}

void Halo::drop(Particles& p) {
  if (ghost_.size() == p.n && !ghost_slot_.empty()) {
    std::vector<std::size_t> keep;
    keep.reserve(n_owned_);
    for (std::size_t i = 0; i < p.n; ++i)
      if (!ghost_[i]) keep.push_back(i);
    keep_particles(p, keep);
  }
  ghost_.clear();
  ghost_slot_.clear();
  for (auto& list : send_) list.clear();
}

double largest_h_growth(const Particles& p, const std::vector<double>& h_predicted,
                        const std::vector<unsigned char>& ghost, MPI_Comm comm) {
  double local = 0.0, largest = 0.0;
  for (std::size_t i = 0; i < p.n; ++i)
    if (!ghost[i]) local = std::max(local, p.h[i] / h_predicted[i]);
  MPI_Allreduce(&local, &largest, 1, MPI_DOUBLE, MPI_MAX, comm);
  return largest;
}

}  // namespace spinodal
