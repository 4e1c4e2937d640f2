#include "spinodal/mpi/particle_rows.hpp"

#include "spinodal/mpi/exchange.hpp"

namespace spinodal {

void pack_state(const Particles& p, std::size_t i, std::vector<double>& out) {
  for_each_field(p, [&](const FieldInfo& f, const auto& a) {
    if (!f.has(kMigrates)) return;
    using A = std::remove_const_t<std::remove_reference_t<decltype(a)>>;
    if constexpr (kIsVec3<A>)
      out.insert(out.end(), {a.x()[i], a.y()[i], a.z()[i]});
    else if constexpr (std::is_same_v<A, Ids>)
      out.push_back(id_to_double(a[i]));
    else
      out.push_back(a[i]);
  });
}

void unpack_state(Particles& p, std::size_t i, const double* row) {
  for_each_field(p, [&](const FieldInfo& f, auto& a) {
    if (!f.has(kMigrates)) return;
    using A = std::remove_reference_t<decltype(a)>;
    if constexpr (kIsVec3<A>) {
      a.x()[i] = *row++;
      a.y()[i] = *row++;
      a.z()[i] = *row++;
    } else if constexpr (std::is_same_v<A, Ids>) {
      a[i] = double_to_id(*row++);
    } else {
      a[i] = *row++;
    }
  });
}

}  // namespace spinodal
