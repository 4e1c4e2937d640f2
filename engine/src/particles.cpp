#include "spinodal/particles.hpp"

#include <algorithm>

namespace spinodal {

namespace {

template <typename T>
void permute(std::vector<T>& v, const std::vector<std::int64_t>& order, std::vector<T>& scratch) {
  const std::size_t n = order.size();
  scratch.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) scratch[k] = v[order[k]];
  std::copy(scratch.begin(), scratch.end(), v.begin());  // same buffer: views stay valid
}

void permute(Vec3Array& a, const std::vector<std::int64_t>& order, std::vector<double>& scratch) {
  const std::size_t n = order.size();
  scratch.resize(n);
  for (double* comp : {a.x(), a.y(), a.z()}) {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) scratch[k] = comp[order[k]];
    std::copy(scratch.begin(), scratch.end(), comp);
  }
}

void keep_vec3(Vec3Array& a, const std::vector<std::size_t>& keep) {
  const std::size_t m = keep.size();
  std::vector<double> out(3 * m);
  for (int d = 0; d < 3; ++d) {
    const double* src = a.data.data() + d * a.n;
    for (std::size_t k = 0; k < m; ++k) out[d * m + k] = src[keep[k]];
  }
  a.data.swap(out);
  a.n = m;
}

void resize_vec3(Vec3Array& a, std::size_t n) {
  std::vector<double> out(3 * n, 0.0);
  const std::size_t m = std::min(n, a.n);
  for (int d = 0; d < 3; ++d)
    std::copy(a.data.begin() + d * a.n, a.data.begin() + d * a.n + m, out.begin() + d * n);
  a.data.swap(out);
  a.n = n;
}

// Whether a field holds one entry per particle now: every per-particle field, the
// on-demand ones only while in use.
template <class A>
bool in_use(const FieldInfo& f, const A& a, std::size_t n) {
  if (!f.per_particle()) return false;
  if constexpr (kIsVec3<A>)
    return !f.has(kOnDemand) || a.n == n;
  else
    return !f.has(kOnDemand) || a.size() == n;
}

}  // namespace

void Particles::resize(std::size_t n_particles) {
  n = n_particles;
  for_each_field(*this, [&](const FieldInfo& field, auto& a) {
    if (!field.per_particle() || field.has(kOnDemand)) return;
    using A = std::remove_reference_t<decltype(a)>;
    if constexpr (kIsVec3<A>)
      a.resize(n);
    else
      a.assign(n, static_cast<typename A::value_type>(field.initial));
  });
}

void permute_particles(Particles& p, const std::vector<std::int64_t>& order,
                       std::vector<double>& scratch, std::vector<std::int64_t>& scratch_ids) {
  for_each_field(p, [&](const FieldInfo& f, auto& a) {
    if (!f.has(kSorted)) return;
    using A = std::remove_reference_t<decltype(a)>;
    if constexpr (std::is_same_v<A, Ids>)
      permute(a, order, scratch_ids);
    else
      permute(a, order, scratch);
  });
}

void keep_particles(Particles& p, const std::vector<std::size_t>& keep) {
  for_each_field(p, [&](const FieldInfo& f, auto& a) {
    if (!in_use(f, a, p.n)) return;
    using A = std::remove_reference_t<decltype(a)>;
    if constexpr (kIsVec3<A>) {
      keep_vec3(a, keep);
    } else {
      A out(keep.size());
      for (std::size_t k = 0; k < keep.size(); ++k) out[k] = a[keep[k]];
      a.swap(out);
    }
  });
  p.n = keep.size();
}

void resize_particles(Particles& p, std::size_t n) {
  for_each_field(p, [&](const FieldInfo& f, auto& a) {
    if (!in_use(f, a, p.n)) return;
    using A = std::remove_reference_t<decltype(a)>;
    if constexpr (kIsVec3<A>)
      resize_vec3(a, n);
    else
      a.resize(n, static_cast<typename A::value_type>(f.initial));
  });
  p.n = n;
}

std::size_t memory_bytes(const Particles& p) {
  std::size_t bytes = 0;
  for_each_field(p, [&](const FieldInfo&, const auto& a) {
    if constexpr (kIsVec3<std::remove_reference_t<decltype(a)>>)
      bytes += a.data.capacity() * sizeof(double);
    else
      bytes += a.capacity() * sizeof(a[0]);
  });
  return bytes;
}

}  // namespace spinodal
