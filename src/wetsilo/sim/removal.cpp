// Removal of particles (Simulation::remove_if): the lists are compacted in
// place, with their histories, instead of rebuilt (docs/architecture.md).
#include <cstdint>
#include <vector>

#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {
namespace {

// Drops the rows of the particles that leave and, in the pair list, the
// entries that point to one; renumbers the partners to the new slots. The
// entries that stay keep their order and histories. In place: the write
// position never passes the read position.
// A wall list's loads (the last pass's force and point per entry) are
// compacted with it (loads != nullptr).
void compact_list(ContactList& l, const std::vector<char>& keep, const std::vector<std::uint32_t>& slot,
                  bool pairs, WallLoads* loads = nullptr) {
  const std::size_t n = keep.size();
  std::uint32_t out = 0, begin = l.first[0];
  std::size_t row = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t end = l.first[i + 1];
    if (keep[i]) {
      l.first[row++] = out;
      for (std::uint32_t k = begin; k < end; ++k) {
        if (pairs && !keep[l.partner[k]]) continue;
        l.partner[out] = pairs ? slot[l.partner[k]] : l.partner[k];
        l.history[out] = l.history[k];
        if (loads) {
          loads->normal_force[out] = loads->normal_force[k];
          loads->point[out] = loads->point[k];
          loads->force[out] = loads->force[k];
        }
        ++out;
      }
    }
    begin = end;
  }
  l.first[row] = out;
  l.first.resize(row + 1);
  l.partner.resize(out);
  l.history.resize(out);
  if (loads) {
    loads->normal_force.resize(out);
    loads->point.resize(out);
    loads->force.resize(out);
  }
}

}  // namespace

// Called by remove_if with keep_ set. Lists that match the particles are
// compacted and stay valid: every pair within reach + skin of the last
// build's positions is still in them, and built_at_ keeps those positions.
// (Lists that do not match, never built or older than added particles, are
// rebuilt at the next step as before.)
void Simulation::compact_removed() {
  const std::size_t n = p_.size();
  const bool lists_match = pairs_.first.size() == n + 1 && wall_list_.first.size() == n + 1;
  std::vector<std::uint32_t> slot;
  if (lists_match) {
    slot.assign(n, 0);
    std::uint32_t next = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (keep_[i]) slot[i] = next++;
  } else {
    pairs_ = {};
    wall_list_ = {};
    dirty_ = true;
  }
  // Independent parts: with threads, the pair list on one, the rest (wall
  // list, built_at_, particles) on the other; each part alone as serially.
  const auto particles_part = [&] {
    if (lists_match) compact_list(wall_list_, keep_, slot, false, &force_.wall_loads());
    std::size_t out = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (keep_[i]) built_at_[out++] = built_at_[i];
    built_at_.resize(out);
    p_.compact(keep_);
  };
  const int nt = std::min(particle_threads(n), 2);
#pragma omp parallel for num_threads(nt) schedule(static, 1) if (nt > 1)
  for (int part = 0; part < 2; ++part) {
    if (part == 0 && lists_match)
      compact_list(pairs_, keep_, slot, true);
    else if (part == 1)
      particles_part();
  }
  if (lists_match) force_.index(pairs_, p_.size(), params_);
  force_.lists_changed();
}

}  // namespace wetsilo
