// Particle data as structure of arrays, one array per field of particle_fields.hpp.
//
// Vectors are stored component-blocked in one buffer (x[0..N), y[0..N), z[0..N)) so that
// each component is contiguous for the pair loops, and Python can still view the buffer
// as an (N, 3) array with strides (8, 8N) without a copy. Buffers are allocated once;
// reordering copies back into the same memory so those views stay valid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "spinodal/particle_fields.hpp"

namespace spinodal {

struct Vec3Array {
  std::vector<double> data;  // 3N values, component-blocked
  std::size_t n = 0;
  void resize(std::size_t n_particles) {
    n = n_particles;
    data.assign(3 * n, 0.0);
  }
  double* x() { return data.data(); }
  double* y() { return data.data() + n; }
  double* z() { return data.data() + 2 * n; }
  const double* x() const { return data.data(); }
  const double* y() const { return data.data() + n; }
  const double* z() const { return data.data() + 2 * n; }
};

struct Particles {
  std::size_t n = 0;
#define SPINODAL_FIELD_MEMBER(type, member, kind, flags, initial, description) type member;
  SPINODAL_PARTICLE_FIELDS(SPINODAL_FIELD_MEMBER)
#undef SPINODAL_FIELD_MEMBER

  // Every per-particle field sized for n particles, at its initial value.
  void resize(std::size_t n_particles);
};

// Calls f(info, array) for every field of p (Particles or const Particles), in the
// order of particle_fields.hpp; `array` is a Vec3Array, Scalars or Ids.
template <class P, class F>
void for_each_field(P& p, F&& f) {
#define SPINODAL_FIELD_VISIT(type, member, kind, flags, initial, description) \
  f(FieldInfo{#member, FieldKind::kind, flags, initial, kComponents<type>, description}, p.member);
  SPINODAL_PARTICLE_FIELDS(SPINODAL_FIELD_VISIT)
#undef SPINODAL_FIELD_VISIT
}

template <class A>
constexpr bool kIsVec3 = std::is_same_v<std::remove_const_t<A>, Vec3Array>;

// A field of real values by name (Vec3Array or Scalars, not the ids or scratch), with its
// entry of particle_fields.hpp; both pointers null for any other name.
template <class P>
auto find_field(P& p, const std::string& name) {
  constexpr bool kConst = std::is_const_v<P>;
  struct Ref {
    FieldInfo info{};
    std::conditional_t<kConst, const Vec3Array, Vec3Array>* vec = nullptr;
    std::conditional_t<kConst, const Scalars, Scalars>* scalar = nullptr;
  } ref;
  for_each_field(p, [&](const FieldInfo& f, auto& a) {
    if (!f.per_particle() || name != f.name) return;
    using A = std::remove_const_t<std::remove_reference_t<decltype(a)>>;
    if constexpr (kIsVec3<A>) {
      ref.vec = &a;
      ref.info = f;
    } else if constexpr (std::is_same_v<A, Scalars>) {
      ref.scalar = &a;
      ref.info = f;
    }
  });
  return ref;
}

// After the cell sort: new index k holds old particle order[k], for every kSorted field.
// The copies go back into the same buffers (views stay valid).
void permute_particles(Particles& p, const std::vector<std::int64_t>& order,
                       std::vector<double>& scratch, std::vector<std::int64_t>& scratch_ids);

// Keeps particles keep[0], keep[1], ... (in that order) and drops the others.
void keep_particles(Particles& p, const std::vector<std::size_t>& keep);

// Resizes to n particles, keeping the first min(n, p.n) as they are (new ones at the
// fields' initial values).
void resize_particles(Particles& p, std::size_t n);

// Bytes held by every field's buffer.
std::size_t memory_bytes(const Particles& p);

}  // namespace spinodal
