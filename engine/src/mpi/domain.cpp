#include "spinodal/mpi/domain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "spinodal/mpi/exchange.hpp"
#include "spinodal/mpi/particle_rows.hpp"

namespace spinodal {

namespace {

// Interleaves the bits of three cell coordinates (Morton key).
std::uint64_t morton(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  std::uint64_t key = 0;
  for (int b = 0; b < 21; ++b) {
    key |= ((x >> b) & 1u) << (3 * b + 2);
    key |= ((y >> b) & 1u) << (3 * b + 1);
    key |= ((z >> b) & 1u) << (3 * b);
  }
  return key;
}

}  // namespace

Domain::Domain(MPI_Comm comm, const std::array<double, 3>& box, std::size_t n_global,
               double cell_particles, double rebalance_threshold)
    : comm_(comm), box_(box), n_global_(n_global), threshold_(rebalance_threshold) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &size_);
  if (n_global == 0) throw std::invalid_argument("no particles");
  // The same cells as CellGrid::build gives a serial run of n_global particles.
  const double volume = box[0] * box[1] * box[2];
  const double n = static_cast<double>(n_global);
  const double target =
      std::max(std::cbrt(cell_particles * volume / n), std::cbrt(volume / (2 * n)));
  for (int d = 0; d < 3; ++d) {
    nc_[d] = std::max(1, static_cast<int>(std::floor(box[d] / target)));
    cs_[d] = box[d] / nc_[d];
  }
  n_cells_ = nc_[0] * nc_[1] * nc_[2];
  curve_.resize(n_cells_);
  std::vector<std::uint64_t> key(n_cells_);
  for (int c = 0; c < n_cells_; ++c) {
    const int iz = c % nc_[2], iy = (c / nc_[2]) % nc_[1], ix = c / (nc_[1] * nc_[2]);
    key[c] = morton(ix, iy, iz);
    curve_[c] = c;
  }
  std::sort(curve_.begin(), curve_.end(), [&](int a, int b) { return key[a] < key[b]; });
  owner_.assign(n_cells_, 0);
}

int Domain::cell_of(double x, double y, double z) const {
  const int ix = std::clamp(static_cast<int>(x / cs_[0]), 0, nc_[0] - 1);
  const int iy = std::clamp(static_cast<int>(y / cs_[1]), 0, nc_[1] - 1);
  const int iz = std::clamp(static_cast<int>(z / cs_[2]), 0, nc_[2] - 1);
  return (ix * nc_[1] + iy) * nc_[2] + iz;
}

void Domain::partition(const std::vector<std::int64_t>& weight) {
  // Cell k of the curve goes to the rank whose share of the total weight holds the
  // middle of the cell's weight: contiguous stretches of about equal weight.
  std::int64_t total = 0;
  for (std::int64_t w : weight) total += w;
  const double per_rank = std::max<double>(1.0, static_cast<double>(total)) / size_;
  std::int64_t before = 0;
  std::vector<double> share(size_, 0.0);
  for (int c : curve_) {
    const double middle = static_cast<double>(before) + 0.5 * static_cast<double>(weight[c]);
    owner_[c] = std::min(size_ - 1, static_cast<int>(middle / per_rank));
    before += weight[c];
    share[owner_[c]] += static_cast<double>(weight[c]);
  }
  // What whole cells allow (one cell holding everything cannot be split).
  partition_imbalance_ = std::max(1.0, *std::max_element(share.begin(), share.end()) / per_rank);
  ++generation_;
}

void Domain::partition_all(const double* x, const double* y, const double* z, std::size_t n) {
  std::vector<std::int64_t> weight(n_cells_, 0);
  for (std::size_t i = 0; i < n; ++i) ++weight[cell_of(x[i], y[i], z[i])];
  partition(weight);
}

double Domain::imbalance(std::size_t n_local) const {
  long local = static_cast<long>(n_local), largest = 0;
  MPI_Allreduce(&local, &largest, 1, MPI_LONG, MPI_MAX, comm_);
  const double mean = static_cast<double>(n_global_) / size_;
  return static_cast<double>(largest) / mean;
}

void Domain::record_work(const Particles& p, const CellGrid& grid, const unsigned char* ghost) {
  if (size_ == 1) return;
  // The balance shifts over many steps: counting every kWorkInterval-th step is enough,
  // and costs a tenth (counted every step it took 0.03 of 4.6 µs per particle-step, 0.7 %,
  // at N = 1e5, N_ngb = 250 on 2 ranks: benchmarks/README.md).
  if (work_counts_++ % kWorkInterval != 0) return;
  work_.assign(n_cells_, 0);
  std::vector<NeighbourCell> cells;
  for (int c = 0; c < grid.n_cells(); ++c) {
    const std::size_t begin = grid.cell_begin(c), end = grid.cell_end(c);
    if (begin == end) continue;
    std::int64_t candidates = -1;  // counted once per grid cell, when it holds own particles
    for (std::size_t i = begin; i < end; ++i) {
      if (ghost[i]) continue;
      if (candidates < 0) {
        grid.neighbour_cells(c, grid.cell_hmax(c), cells);
        candidates = 0;
        for (const NeighbourCell& nc : cells)
          candidates += static_cast<std::int64_t>(nc.end - nc.begin);
      }
      // (The rank's grid may cut the box differently from the domain: by position.)
      work_[cell_of(p.pos.x()[i], p.pos.y()[i], p.pos.z()[i])] += candidates;
    }
  }
}

double Domain::work_imbalance(std::size_t n_local) const {
  if (work_.empty()) return imbalance(n_local);
  std::int64_t local = 0;
  for (std::int64_t w : work_) local += w;
  std::int64_t largest = 0, total = 0;
  MPI_Allreduce(&local, &largest, 1, MPI_INT64_T, MPI_MAX, comm_);
  MPI_Allreduce(&local, &total, 1, MPI_INT64_T, MPI_SUM, comm_);
  if (total <= 0) return 1.0;
  return static_cast<double>(largest) * size_ / static_cast<double>(total);
}

bool Domain::rebalance_if_needed(const Particles& p) {
  // Only when the balance got worse than the last partition could make it: a partition
  // that cannot do better is not redone every step.
  if (size_ == 1) return false;
  last_work_imbalance_ = work_imbalance(p.n);
  if (last_work_imbalance_ <= (1.0 + threshold_) * partition_imbalance_) return false;
  std::vector<std::int64_t> local(n_cells_, 0), weight(n_cells_, 0);
  if (!work_.empty())
    local = work_;
  else
    for (std::size_t i = 0; i < p.n; ++i)
      ++local[cell_of(p.pos.x()[i], p.pos.y()[i], p.pos.z()[i])];
  MPI_Allreduce(local.data(), weight.data(), n_cells_, MPI_INT64_T, MPI_SUM, comm_);
  partition(weight);
  // Until the next count, the work of the cells this rank now owns.
  if (!work_.empty())
    for (int c = 0; c < n_cells_; ++c) work_[c] = owner_[c] == rank_ ? weight[c] : 0;
  ++rebalances_;
  return true;
}

std::size_t Domain::migrate(Particles& p) {
  if (size_ == 1) return 0;
  std::vector<std::vector<double>> send(size_);
  std::vector<std::size_t> keep;
  keep.reserve(p.n);
  for (std::size_t i = 0; i < p.n; ++i) {
    const int r = owner_of(p.pos.x()[i], p.pos.y()[i], p.pos.z()[i]);
    if (r == rank_)
      keep.push_back(i);
    else
      pack_state(p, i, send[r]);
  }
  const std::size_t left = p.n - keep.size();
  std::vector<int> recv_rows;
  const std::vector<double> recv = exchange_rows(comm_, send, kStateWidth, recv_rows);
  keep_particles(p, keep);
  const std::size_t n_kept = p.n, n_in = recv.size() / kStateWidth;
  resize_particles(p, n_kept + n_in);
  for (std::size_t k = 0; k < n_in; ++k) unpack_state(p, n_kept + k, recv.data() + k * kStateWidth);
  return left;
}

}  // namespace spinodal
