#include "wetsilo/sim/liquid.hpp"

#include <algorithm>

namespace wetsilo {

void LiquidBook::film_new_particle(Particles& p) {
  if (!migrating_) return;
  p.liquid.back() = per_particle_;
  added += per_particle_;
}

void LiquidBook::return_bridge(std::vector<double>& film, ContactHistory& h, std::size_t i,
                               std::optional<std::size_t> j) {
  const double v = h.liquid_volume;
  if (j) {
    const double back = LiquidMigration::pair_return_to_i(v);
    film[i] += back;
    film[*j] += v - back;
  } else {
    film[i] += v;
  }
  h.liquid_volume = 0.0;
}

void LiquidBook::release_wall(std::size_t wall, Particles& p, ContactList& walls, ContactEvents& ev) {
  if (!migrating_ || walls.first.size() != p.size() + 1) return;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) {
      ContactHistory& h = walls.history[k];
      if (walls.partner[k] != wall || !h.has(ContactHistory::kBridge)) continue;
      return_bridge(p.liquid, h, i, std::nullopt);
      h.clear(ContactHistory::kBridge);
      ++ev.bridges_ruptured;
    }
}

// After the force pass and outside the per-entry kernels (they may write
// nothing but their own entry): the bridges that formed or ruptured in this
// step, visited serially in the serial force loop's order (row by row: a
// particle's pair entries by ascending k, then its wall entries), so the
// films get the same bits for any thread count. Rules in
// contact/laws/liquid_migration.hpp: formations first, from the films as they
// were at the start of the step, scaled down on a particle whose new bridges
// ask for more than its film; then ruptures give their liquid back.
void LiquidBook::move(const LiquidMigration& pr, const LiquidMigration& wr, Particles& p, ContactList& pairs,
                      ContactList& walls) {
  const std::size_t n = p.size();
  std::vector<double>& film = p.liquid;
  constexpr std::uint32_t kFormed = ContactHistory::kBridgeFormedNow;
  constexpr std::uint32_t kRuptured = ContactHistory::kBridgeRupturedNow;
  // 1. What the new bridges ask of each film.
  bool formed = false;
  scale_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) {
      if (!pairs.history[k].has(kFormed)) continue;
      const std::uint32_t j = pairs.partner[k];
      const LiquidIntake take = pr.pair_intake(film[i], film[j]);
      scale_[i] += take.from_i;
      scale_[j] += take.from_j;
      formed = true;
    }
    for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) {
      if (!walls.history[k].has(kFormed)) continue;
      scale_[i] += wr.wall_intake(film[i]).from_i;
      formed = true;
    }
  }
  if (formed) {
    // 2. Demand -> the factor each request from this film is scaled by.
    for (std::size_t i = 0; i < n; ++i) scale_[i] = scale_[i] > film[i] ? film[i] / scale_[i] : 1.0;
    // 3. Take the liquid, the requests computed from the start-of-step films.
    start_ = film;
    const auto take_from = [&](std::size_t a, double request) {
      const double got = std::min(request * scale_[a], film[a]);
      film[a] -= got;
      return got;
    };
    for (std::size_t i = 0; i < n; ++i) {
      for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) {
        ContactHistory& h = pairs.history[k];
        if (!h.has(kFormed)) continue;
        const std::uint32_t j = pairs.partner[k];
        const LiquidIntake take = pr.pair_intake(start_[i], start_[j]);
        const double a = take_from(i, take.from_i);
        const double b = take_from(j, take.from_j);
        h.liquid_volume = a + b;
        h.clear(kFormed);
      }
      for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) {
        ContactHistory& h = walls.history[k];
        if (!h.has(kFormed)) continue;
        h.liquid_volume = take_from(i, wr.wall_intake(start_[i]).from_i);
        h.clear(kFormed);
      }
    }
  }
  // 4. Ruptured bridges give their liquid back.
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) {
      ContactHistory& h = pairs.history[k];
      if (!h.has(kRuptured)) continue;
      return_bridge(film, h, i, pairs.partner[k]);
      h.clear(kRuptured);
    }
    for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) {
      ContactHistory& h = walls.history[k];
      if (!h.has(kRuptured)) continue;
      return_bridge(film, h, i, std::nullopt);
      h.clear(kRuptured);
    }
  }
}

// Before the lists are compacted: every living bridge of a particle that
// leaves ruptures (half back to a partner that stays, by the pair rule), then
// the leaving films count as removed.
void LiquidBook::release_removed(const std::vector<char>& keep, Particles& p, ContactList& pairs,
                                 ContactList& walls, ContactEvents& ev) {
  if (!migrating_) return;
  const std::size_t n = p.size();
  if (pairs.first.size() == n + 1)
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) {
        const std::uint32_t j = pairs.partner[k];
        ContactHistory& h = pairs.history[k];
        if ((keep[i] && keep[j]) || !h.has(ContactHistory::kBridge)) continue;
        return_bridge(p.liquid, h, i, j);
        h.clear(ContactHistory::kBridge);
        ++ev.bridges_ruptured;
      }
  if (walls.first.size() == n + 1)
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = walls.first[i]; k < walls.first[i + 1]; ++k) {
        ContactHistory& h = walls.history[k];
        if (keep[i] || !h.has(ContactHistory::kBridge)) continue;
        return_bridge(p.liquid, h, i, std::nullopt);
        h.clear(ContactHistory::kBridge);
        ++ev.bridges_ruptured;
      }
  for (std::size_t i = 0; i < n; ++i)
    if (!keep[i]) removed += p.liquid[i];
}

LiquidTotals LiquidBook::totals(const Particles& p, const ContactList& pairs, const ContactList& walls) const {
  LiquidTotals t;
  if (!migrating_) return t;
  for (double v : p.liquid) t.films += v;
  for (const auto& h : pairs.history)
    if (h.has(ContactHistory::kBridge)) t.bridges += h.liquid_volume;
  for (const auto& h : walls.history)
    if (h.has(ContactHistory::kBridge)) t.bridges += h.liquid_volume;
  t.removed = removed;
  t.added = added;
  return t;
}

}  // namespace wetsilo
