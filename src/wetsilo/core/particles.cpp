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

constexpr int kArrays = 12;
static_assert(sizeof(Particles) == kArrays * sizeof(std::vector<double>),
              "a new particle array must join with_array");

// f(array k of the particles), k < kArrays.
template <class F>
void with_array(Particles& p, int k, F&& f) {
  switch (k) {
    case 0: f(p.id); break;
    case 1: f(p.position); break;
    case 2: f(p.velocity); break;
    case 3: f(p.force); break;
    case 4: f(p.angular_velocity); break;
    case 5: f(p.torque); break;
    case 6: f(p.radius); break;
    case 7: f(p.mass); break;
    case 8: f(p.inv_mass); break;
    case 9: f(p.inv_inertia); break;
    case 10: f(p.sqrt_mass); break;
    default: f(p.liquid); break;
  }
}

// f on every array, the arrays shared out to `threads` threads.
template <class F>
void for_each_array(Particles& p, int threads, F&& f) {
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1) if (threads > 1)
  for (int k = 0; k < kArrays; ++k) with_array(p, k, f);
}

}  // namespace

std::size_t Particles::memory_bytes() const {
  std::size_t b = 0;
  for_each_array(const_cast<Particles&>(*this), 1, [&](auto& v) { b += v.capacity() * sizeof(v[0]); });
  return b;
}

void Particles::compact(const std::vector<char>& keep, int threads) {
  for_each_array(*this, threads, [&](auto& v) { compact_one(v, keep); });
}

void Particles::permute(const std::vector<std::size_t>& order, int threads) {
  for_each_array(*this, threads, [&](auto& v) {
    std::remove_reference_t<decltype(v)> scratch;
    permute_one(v, order, scratch);
  });
}

}  // namespace wetsilo
