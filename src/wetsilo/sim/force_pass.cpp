#include "wetsilo/sim/force_pass.hpp"

#include <algorithm>

#include "wetsilo/neighbor/compressed_rows.hpp"
#include "wetsilo/sim/lanes.hpp"
#include "wetsilo/sim/simulation_params.hpp"

namespace wetsilo {

std::size_t ForcePass::block_size(std::size_t n, const SimulationParams& params) {
  const auto block = static_cast<std::size_t>(params.force_block);
  if (params.max_force_blocks == 0) return block;
  const auto most = static_cast<std::size_t>(params.max_force_blocks);
  return std::max(block, (n + most - 1) / most);
}

bool ForcePass::counts_in_reach(const SimulationParams& params, std::size_t entries) {
  return entries >= params.screen_entries;
}

bool ForcePass::lanes_next(const SimulationParams& params, std::size_t entries) const {
  if (params.force_way != ForceWay::automatic) return params.force_way == ForceWay::lanes;
  return static_cast<double>(lanes_in_reach_) >= params.lanes_min_in_reach * static_cast<double>(entries);
}

bool ForcePass::screen_next(const SimulationParams& params, std::size_t entries) const {
  if (params.force_way != ForceWay::automatic) return params.force_way == ForceWay::screen;
  return counts_in_reach(params, entries) &&
         static_cast<double>(pairs_in_reach_) < params.screen_max_in_reach * static_cast<double>(entries);
}

void ForcePass::refresh_pair_roots(const Particles& p, const ContactList& pairs) {
  pair_root_.resize(pairs.size());
  for (std::size_t i = 0; i + 1 < pairs.first.size(); ++i)
    for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) {
      const std::uint32_t j = pairs.partner[k];
      pair_root_[k] = lanes::pair_mass_root(p.mass[i], p.mass[j], p.sqrt_mass[i]);
    }
}

void ForcePass::refresh_gather(const ContactList& pairs, std::size_t n, std::size_t block) {
  // Rows by ascending k: the entries a partner receives come in ascending k,
  // the order in which the rows way's scattered sums add them.
  const auto same_block = [block](std::size_t i, std::size_t j) { return i / block == j / block; };
  const auto each_entry = [&](auto&& fn) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) fn(i, k, pairs.partner[k]);
  };
  fill_rows(n, before_first_, before_, [&](auto&& put) {
    each_entry([&](std::size_t i, std::uint32_t k, std::uint32_t j) {
      if (i < j && same_block(i, j)) put(j, k);
    });
  });
  fill_rows(n, after_first_, after_, [&](auto&& put) {
    each_entry([&](std::size_t i, std::uint32_t k, std::uint32_t j) {
      if (i > j && same_block(i, j)) put(j, k);
    });
  });
  entry_owner_.resize(pairs.size());
  each_entry([&](std::size_t i, std::uint32_t k, std::uint32_t) { entry_owner_[k] = static_cast<std::uint32_t>(i); });
  gather_stale_ = false;
}

void ForcePass::add_cross(Particles& p, std::size_t j) const {
  Vec f = p.force[j];
  double t = p.torque[j];
  const double rj = p.radius[j];
  for (std::uint32_t e = cross_in_first_[j]; e < cross_in_first_[j + 1]; ++e) {
    const std::uint32_t c = cross_in_[e];
    f -= cross_f_[c];
    t += rj * cross_t_[c];
  }
  p.force[j] = f;
  p.torque[j] = t;
}

// The cross-block entries of the current lists: slots numbered by ascending
// k (row by row), and per partner the slots it receives, ascending.
void ForcePass::index(const ContactList& pairs, std::size_t n, const SimulationParams& params) {
  const std::size_t block = block_size(n, params);
  const std::size_t blocks = n > block ? (n + block - 1) / block : 0;
  // fn(b, i0, i1) for each block [i0, i1) of slots; a block's rows are one
  // run of entries, and an entry is a cross entry when its partner lies
  // outside [i0, i1) (range tests: no division per entry).
  const auto each_block = [&](auto&& fn) {
    for (std::size_t b = 0; b < blocks; ++b) fn(b, b * block, std::min(n, (b + 1) * block));
  };
  // Per block its first slot, and whether every cross entry joins
  // neighbouring blocks (b and b +- 1).
  cross_block_first_.assign(std::max<std::size_t>(blocks, 1) + 1, 0);
  cross_adjacent_ = true;
  each_block([&](std::size_t b, std::size_t i0, std::size_t i1) {
    const std::size_t lo = i0 > block ? i0 - block : 0, hi = std::min(n, i1 + block);
    std::uint32_t count = 0;
    bool adjacent = true;
    for (std::uint32_t k = pairs.first[i0]; k < pairs.first[i1]; ++k) {
      const std::uint32_t j = pairs.partner[k];
      count += j < i0 || j >= i1 ? 1 : 0;
      adjacent = adjacent && j >= lo && j < hi;
    }
    cross_block_first_[b + 1] = count;
    cross_adjacent_ = cross_adjacent_ && adjacent;
  });
  for (std::size_t b = 1; b < cross_block_first_.size(); ++b) cross_block_first_[b] += cross_block_first_[b - 1];
  // Per slot its entry as well (the lanes way reads the slots from there).
  cross_entry_.resize(cross_block_first_.back());
  fill_rows(n, cross_in_first_, cross_in_, [&](auto&& put) {
    std::uint32_t c = 0;
    each_block([&](std::size_t, std::size_t i0, std::size_t i1) {
      for (std::uint32_t k = pairs.first[i0]; k < pairs.first[i1]; ++k) {
        const std::uint32_t j = pairs.partner[k];
        if (j < i0 || j >= i1) {
          cross_entry_[c] = k;
          put(j, c++);
        }
      }
    });
  });
  cross_receivers_.clear();
  for (std::size_t j = 0; j < n && blocks > 0; ++j)
    if (cross_in_first_[j + 1] != cross_in_first_[j]) cross_receivers_.push_back(static_cast<std::uint32_t>(j));
  cross_f_.resize(cross_in_.size());
  cross_t_.resize(cross_in_.size());
}

std::size_t ForcePass::memory_bytes() const {
  const auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return bytes(cross_block_first_) + bytes(cross_in_first_) + bytes(cross_in_) +
         bytes(cross_receivers_) + bytes(cross_f_) + bytes(cross_t_) + bytes(pair_root_) + bytes(before_first_) +
         bytes(before_) + bytes(after_first_) + bytes(after_) + bytes(entry_owner_) + bytes(cross_entry_);
}

}  // namespace wetsilo
