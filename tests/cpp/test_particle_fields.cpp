// The operations derived from the one list of per-particle fields (particle_fields.hpp)
// against what each field's flags promise: every field of a small set of particles is
// given a value that names the field, the particle and the component, then permuted,
// compacted, grown and (with MPI) packed into migration rows and back, and every value is
// checked where it must be.
#include <cstdint>
#include <string>
#include <vector>

#include "check.hpp"
#include "spinodal/particles.hpp"
#ifdef SPINODAL_MPI
#include "spinodal/mpi/particle_rows.hpp"
#endif

using namespace spinodal;

namespace {

// The value of component d of particle `id` in field number f.
double tag(int f, std::int64_t id, int d) {
  return 1000.0 * (f + 1) + 10.0 * static_cast<double>(id) + d;
}

// Fills every per-particle field (the on-demand ones too, as if in use) with tags.
void fill(Particles& p, std::size_t n) {
  p.resize(n);
  p.div_v.resize(n);
  p.curl_v.resize(n);
  int f = 0;
  for_each_field(p, [&](const FieldInfo& info, auto& a) {
    using A = std::remove_reference_t<decltype(a)>;
    if (info.per_particle()) {
      for (std::size_t i = 0; i < n; ++i) {
        if constexpr (kIsVec3<A>) {
          a.x()[i] = tag(f, i, 0);
          a.y()[i] = tag(f, i, 1);
          a.z()[i] = tag(f, i, 2);
        } else {
          a[i] = static_cast<typename A::value_type>(tag(f, i, 0));
        }
      }
    }
    ++f;
  });
}

// Whether particle slot i holds the tags of particle `id` in every field for which
// `expect_moved` is true, and of particle `stay` (its own slot before) in the others.
template <class Moved>
bool holds(const Particles& p, std::size_t i, std::int64_t id, std::int64_t stay,
           Moved&& expect_moved, const std::string& what) {
  bool ok = true;
  int f = 0;
  for_each_field(p, [&](const FieldInfo& info, const auto& a) {
    using A = std::remove_const_t<std::remove_reference_t<decltype(a)>>;
    if (info.per_particle()) {
      const std::int64_t want = expect_moved(info) ? id : stay;
      bool good;
      if constexpr (kIsVec3<A>)
        good = a.x()[i] == tag(f, want, 0) && a.y()[i] == tag(f, want, 1) &&
               a.z()[i] == tag(f, want, 2);
      else
        good = static_cast<double>(a[i]) == tag(f, want, 0);
      if (!good) {
        check::truth(false, (what + ": field " + info.name).c_str());
        ok = false;
      }
    }
    ++f;
  });
  return ok;
}

}  // namespace

int main() {
  const std::size_t n = 7;
  Particles p;

  // The cell sort permutes the kSorted fields and leaves the others to be recomputed.
  fill(p, n);
  const std::vector<std::int64_t> order = {3, 0, 6, 1, 5, 2, 4};
  std::vector<double> scratch;
  std::vector<std::int64_t> scratch_ids;
  permute_particles(p, order, scratch, scratch_ids);
  for (std::size_t k = 0; k < n; ++k)
    holds(
        p, k, order[k], static_cast<std::int64_t>(k),
        [](const FieldInfo& f) { return f.has(kSorted); }, "permute");

  // Compacting keeps every per-particle field of the kept particles, in the given order.
  fill(p, n);
  const std::vector<std::size_t> keep = {5, 1, 2};
  keep_particles(p, keep);
  check::truth(p.n == keep.size() && p.pos.n == keep.size() && p.div_v.size() == keep.size(),
               "keep: sizes");
  for (std::size_t k = 0; k < keep.size(); ++k)
    holds(
        p, k, static_cast<std::int64_t>(keep[k]), 0, [](const FieldInfo&) { return true; }, "keep");

  // Growing keeps the particles there were and gives the new ones the initial values.
  fill(p, n);
  resize_particles(p, n + 2);
  for (std::size_t k = 0; k < n; ++k)
    holds(
        p, k, static_cast<std::int64_t>(k), 0, [](const FieldInfo&) { return true; },
        "resize: kept");
  check::truth(p.balsara[n] == 1.0 && p.balsara[n + 1] == 1.0 && p.rho[n] == 0.0 &&
                   p.pos.x()[n + 1] == 0.0 && p.ids[n] == 0 && p.div_v.size() == n + 2,
               "resize: the new particles at the fields' initial values");
  check::truth(p.scratch_pf.empty(), "resize: scratch is never copied");

  // By name: the real fields, not the ids or scratch.
  check::truth(find_field(p, "pos").vec == &p.pos, "find_field: pos");
  check::truth(find_field(p, "rho").scalar == &p.rho, "find_field: rho");
  check::truth(!find_field(p, "ids").vec && !find_field(p, "ids").scalar, "find_field: ids");
  check::truth(!find_field(p, "scratch_pf").scalar, "find_field: scratch");
  check::truth(!find_field(p, "nonsense").scalar, "find_field: unknown");

#ifdef SPINODAL_MPI
  // A migrating particle's row carries exactly its kMigrates fields.
  check::truth(kStateWidth == row_width(kMigrates), "row width");
  fill(p, n);
  std::vector<double> row;
  pack_state(p, 4, row);
  check::truth(row.size() == static_cast<std::size_t>(kStateWidth), "pack: width");
  Particles q;
  fill(q, n);
  unpack_state(q, 2, row.data());
  holds(q, 2, 4, 2, [](const FieldInfo& f) { return f.has(kMigrates); }, "unpack");
#endif
  return check::report("test_particle_fields");
}
