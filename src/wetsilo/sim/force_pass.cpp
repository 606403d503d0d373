#include "wetsilo/sim/force_pass.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

// The live entries (force_pass.hpp) for the current positions, with the
// gather lists over them and each particle's allowed move. An entry is left
// out when it is at least the margin beyond reach; then it stays out of reach
// while the sum of its two particles' moves is below its gap beyond reach,
// hence half the smallest such gap per particle (less a part in 10^6, so that
// rounding cannot matter). The margin follows how long the last pick lasted
// (kLiveShort, kLiveLong: run() ends a pick that lasts kLiveLong passes). It
// changes the cost of a pass, never its result.
void ForcePass::pick_live(const Particles& p, ContactList& pairs, const ContactList& walls, const Vec* built_at,
                          double reach, double grown, double skin, std::size_t block, std::uint64_t radius_changes) {
  if (live_skin_ <= 0.0 || live_skin_ > skin) {
    live_skin_ = kLiveFirst * skin;
  } else if (live_moved_ && live_passes_ < kLiveShort) {
    live_skin_ = std::min(skin, 2.0 * live_skin_);
  } else if (live_passes_ >= kLiveLong) {
    live_skin_ = std::max(kLiveLeast * skin, 0.5 * live_skin_);
  }
  const std::size_t n = p.size();
  // Each entry's fields are written at the next live index, which moves on
  // only for a live one (the arrays sized for every entry, then cut).
  const std::size_t cap = pairs.size();
  live_k_.resize(cap);
  live_owner_.resize(cap);
  live_partner_.resize(cap);
  live_root_.resize(cap);
  live_cut2_.resize(cap);
  live_ri_.resize(cap);
  live_rj_.resize(cap);
  live_radius_changes_ = radius_changes;
  live_reach_ = reach;
  live_first_.assign(n + 1, 0);
  std::vector<std::uint32_t> live_of(pairs.size(), kNotLive);
  live_allow_.assign(n, std::numeric_limits<double>::infinity());
  constexpr std::uint32_t kKept = ContactHistory::kBonded | ContactHistory::kBridge;
  std::uint32_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    live_first_[i] = m;
    const Vec xi = p.position[i];
    const double ri = p.radius[i];
    for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) {
      const std::uint32_t j = pairs.partner[k];
      ContactHistory& h = pairs.history[k];
      const double rj = p.radius[j];
      const double reach_ij = (ri + rj) + reach, cut = reach_ij + live_skin_;
      const double d2 = norm2(p.position[j] - xi);
      const bool live = !(d2 >= cut * cut) || (h.flags & kKept) != 0;
      live_k_[m] = k;
      live_owner_[m] = static_cast<std::uint32_t>(i);
      live_partner_[m] = j;
      live_root_[m] = pair_root_[k];
      live_cut2_[m] = reach_ij * reach_ij;  // as the screen has it
      live_ri_[m] = ri;
      live_rj_[m] = rj;
      live_of[k] = live ? m : kNotLive;
      m += live ? 1 : 0;
      if (!live) {
        h.shear = Tangent{};  // out of reach now: what this pass would do
        const double allow = (0.5 - 0.5e-6) * (std::sqrt(d2) - reach_ij);
        live_allow_[i] = std::min(live_allow_[i], allow);
        live_allow_[j] = std::min(live_allow_[j], allow);
      }
    }
  }
  for (auto* v : {&live_k_, &live_owner_, &live_partner_}) v->resize(m);
  for (auto* v : {&live_root_, &live_cut2_, &live_ri_, &live_rj_}) v->resize(m);
  live_first_[n] = static_cast<std::uint32_t>(live_k_.size());
  live_cross_.resize(cross_entry_.size());
  for (std::size_t c = 0; c < cross_entry_.size(); ++c) live_cross_[c] = live_of[cross_entry_[c]];
  pick_gather(n, walls, block);
  live_at_ = p.position;
  live_grown_ = grown;
  // The one test for both bounds (LiveBounds::filter): within r of here and
  // r <= (half the skin less the growth) - (the distance from the build)
  // means within half the skin less the growth of the build (a part in 10^7
  // spared, so that the exact test of Simulation::advance agrees).
  live_filter_.resize(n);
  const double outer = 0.5 * skin - grown;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::min(live_allow_[i], (1.0 - 1e-7) * (outer - norm(live_at_[i] - built_at[i])));
    live_filter_[i] = r > 1e-3 * skin ? r * r : 0.0;  // else the exact tests, every step
  }
  live_passes_ = 0;
  live_stale_ = false;
  live_moved_ = false;
}

// The lanes way's gather lists of the live entries just picked (force_pass.hpp,
// the records a particle's sums read). Per particle, in the order in which
// the rows way's scattered sums add them: the partner records of its
// block's entries of earlier rows whose partner it is (ascending entry), its
// own entries' owner records, its wall entries' records, then the partner
// records of later rows. A particle with more than 8 records keeps the rows
// (slot_first_); every other one gets 4 or 8 slots, the spare ones holding
// the zero record, which adds nothing.
void ForcePass::pick_gather(std::size_t n, const ContactList& walls, std::size_t block) {
  // The record of live entry q for its owner (partner = false) or its partner.
  const auto record = [](std::uint32_t q, bool partner) { return 2 * q + (partner ? 2u : 1u); };
  // Every record that of an entry out of reach; the blocks' lists empty.
  const std::size_t live = live_k_.size(), blocks = (n + block - 1) / block;
  wall_records_ = static_cast<std::uint32_t>(2 * live + 1);
  records_.resize(2 * live + 1 + walls.size());
  records_[0] = kOutOfReach;
  for (std::size_t q = 0; q < live; ++q) {
    records_[2 * q + 1] = kOutOfReach;
    records_[2 * q + 2] = kOutOfReachPartner;
  }
  for (std::size_t k = 0; k < walls.size(); ++k) records_[wall_records_ + k] = kOutOfReach;
  wall_owner_.resize(walls.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) wall_owner_[k] = static_cast<std::uint32_t>(i);
  for (auto& l : listed_) l.resize(live + kListPad * (blocks + 1));
  listed_count_.assign(blocks, 0);
  listed_valid_.assign(blocks, 0);
  listed_side_.assign(blocks, 0);
  // Each particle's records: those of its block's entries whose partner it
  // is, its own entries' and its walls'. Counted first, then written in one
  // pass over the rows in order, each record appended to its particle's
  // slots: a particle's partner records of earlier rows come before its own
  // row, its walls right after it, those of later rows after them, which is
  // the order above.
  std::vector<std::uint32_t>& count = gather_count_;
  count.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b0 = i / block * block, b1 = b0 + block;  // i's block (a test, not a division, per entry)
    for (std::uint32_t q = live_first_[i]; q < live_first_[i + 1]; ++q)
      if (const std::uint32_t j = live_partner_[q]; j >= b0 && j < b1) ++count[j];
    count[i] += (live_first_[i + 1] - live_first_[i]) + (walls.first[i + 1] - walls.first[i]);
  }
  // Each particle's place: tier (count - 1) / 2 (2 t + 2 slots, the spare
  // ones record 0) up to 8 records, else the rows; gather_at_ its next slot
  // (in slot_ for the rows, in fixed_[t].slots for a tier; none without
  // records).
  std::size_t in_tier[kTiers] = {};
  rest_.clear();
  slot_first_.assign(1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (count[i] > 8) {
      rest_.push_back(static_cast<std::uint32_t>(i));
      slot_first_.push_back(slot_first_.back() + count[i]);
    } else if (count[i] > 0) {
      ++in_tier[(count[i] - 1) / 2];
    }
  }
  for (std::size_t t = 0; t < kTiers; ++t) {
    fixed_[t].ids.resize(in_tier[t]);
    fixed_[t].slots.assign((2 * t + 2) * in_tier[t], 0u);
    in_tier[t] = 0;
  }
  slot_.resize(slot_first_.back());
  std::vector<std::uint32_t*>& at = gather_at_;
  at.assign(n, nullptr);
  std::size_t r = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (count[i] > 8) {
      at[i] = slot_.data() + slot_first_[r++];
    } else if (count[i] > 0) {
      const std::size_t t = (count[i] - 1) / 2;
      FixedGather& f = fixed_[t];
      f.ids[in_tier[t]] = static_cast<std::uint32_t>(i);
      at[i] = f.slots.data() + (2 * t + 2) * in_tier[t]++;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b0 = i / block * block, b1 = b0 + block;
    for (std::uint32_t q = live_first_[i]; q < live_first_[i + 1]; ++q) {
      *at[i]++ = record(q, false);
      if (const std::uint32_t j = live_partner_[q]; j >= b0 && j < b1) *at[j]++ = record(q, true);
    }
    for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) *at[i]++ = wall_records_ + k;
  }
}

void ForcePass::fill_wall_segments(const std::vector<PreparedSegment>& walls) {
  wall_seg_.assign(kWallSegWidth * walls.size(), 0.0);
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const PreparedSegment& s = walls[w];
    double* const row = wall_seg_.data() + kWallSegWidth * w;
    row[0] = s.a.x;
    row[1] = s.a.y;
    row[2] = s.ab.x;
    row[3] = s.ab.y;
    row[4] = s.inv_len2;
    row[5] = !s.cap_a && s.inv_len2 > 0.0 ? 1.0 : 0.0;  // closest_on_segment2's tests
    row[6] = !s.cap_b ? 1.0 : 0.0;
  }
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
  std::size_t tiers = 0;
  for (const FixedGather& f : fixed_) tiers += bytes(f.ids) + bytes(f.slots);
  return tiers + bytes(cross_block_first_) + bytes(cross_in_first_) + bytes(cross_in_) +
         bytes(cross_receivers_) + bytes(cross_f_) + bytes(cross_t_) + bytes(pair_root_) + bytes(slot_first_) +
         bytes(slot_) + bytes(rest_) + bytes(gather_count_) + bytes(gather_at_) + bytes(wall_owner_) +
         bytes(wall_seg_) + bytes(records_) + bytes(listed_[0]) + bytes(listed_[1]) + bytes(listed_count_) +
         bytes(listed_valid_) + bytes(listed_side_) + bytes(live_cut2_) + bytes(live_ri_) + bytes(live_rj_) +
         bytes(cross_entry_) + bytes(live_k_) +
         bytes(live_first_) + bytes(live_owner_) + bytes(live_partner_) + bytes(live_cross_) + bytes(live_root_) +
         bytes(live_at_) + bytes(live_allow_) + bytes(live_filter_);
}

}  // namespace wetsilo
