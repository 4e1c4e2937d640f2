// Exchange of rows of doubles between all ranks (MPI_Alltoallv), for migration
// (mpi/domain.hpp), where a particle may go to any rank (after a repartition): every rank
// sends a variable number of fixed-width rows to every other rank. The halo's exchanges
// go to its neighbour ranks only (mpi/neighbour_graph.hpp). Rows are
// doubles only; particle ids travel as their bits (exact for any int64).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace spinodal {

inline double id_to_double(std::int64_t id) {
  double d;
  std::memcpy(&d, &id, sizeof d);
  return d;
}
inline std::int64_t double_to_id(double d) {
  std::int64_t id;
  std::memcpy(&id, &d, sizeof id);
  return id;
}

// send[r] holds the rows for rank r (width doubles each, back to back). Returns the
// rows received, rank by rank in rank order, and in recv_rows[r] how many came from r.
inline std::vector<double> exchange_rows(MPI_Comm comm,
                                         const std::vector<std::vector<double>>& send, int width,
                                         std::vector<int>& recv_rows) {
  const int size = static_cast<int>(send.size());
  std::vector<int> send_counts(size), recv_counts(size), send_displ(size), recv_displ(size);
  for (int r = 0; r < size; ++r) {
    if (send[r].size() > static_cast<std::size_t>(INT32_MAX))
      throw std::runtime_error("halo exchange: more than 2^31 doubles to one rank");
    send_counts[r] = static_cast<int>(send[r].size());
  }
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm);
  long total_send = 0, total_recv = 0;
  for (int r = 0; r < size; ++r) {
    send_displ[r] = static_cast<int>(total_send);
    recv_displ[r] = static_cast<int>(total_recv);
    total_send += send_counts[r];
    total_recv += recv_counts[r];
  }
  std::vector<double> flat_send(static_cast<std::size_t>(total_send));
  for (int r = 0; r < size; ++r)
    std::copy(send[r].begin(), send[r].end(), flat_send.begin() + send_displ[r]);
  std::vector<double> recv(static_cast<std::size_t>(total_recv));
  MPI_Alltoallv(flat_send.data(), send_counts.data(), send_displ.data(), MPI_DOUBLE, recv.data(),
                recv_counts.data(), recv_displ.data(), MPI_DOUBLE, comm);
  recv_rows.resize(size);
  for (int r = 0; r < size; ++r) recv_rows[r] = recv_counts[r] / width;
  return recv;
}

}  // namespace spinodal
