#include "wetsilo/core/particles.hpp"

#include <type_traits>

namespace wetsilo {
namespace {

template <class T>
void compact_one(std::vector<T>& v, const std::vector<char>& keep) {
  std::size_t out = 0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (keep[i]) v[out++] = v[i];
  v.resize(out);
}

template <class T>
void permute_one(std::vector<T>& v, const std::vector<std::size_t>& order, std::vector<T>& scratch) {
  scratch.resize(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = v[order[k]];
  v.swap(scratch);
}

template <class F>
void for_each_array(Particles& p, F&& f) {
  f(p.id);
  f(p.position);
  f(p.velocity);
  f(p.force);
  f(p.angular_velocity);
  f(p.torque);
  f(p.radius);
  f(p.mass);
  f(p.inv_mass);
  f(p.inv_inertia);
  f(p.sqrt_mass);
  f(p.liquid);
}

}  // namespace

std::size_t Particles::memory_bytes() const {
  std::size_t b = 0;
  for_each_array(const_cast<Particles&>(*this), [&](auto& v) { b += v.capacity() * sizeof(v[0]); });
  return b;
}

void Particles::compact(const std::vector<char>& keep) {
  for_each_array(*this, [&](auto& v) { compact_one(v, keep); });
}

void Particles::permute(const std::vector<std::size_t>& order) {
  for_each_array(*this, [&](auto& v) {
    std::remove_reference_t<decltype(v)> scratch;
    permute_one(v, order, scratch);
  });
}

}  // namespace wetsilo
