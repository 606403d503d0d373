// Simulation::save_state / load_state: the whole dynamic state of a run,
// byte for byte, so that a resumed run repeats the uninterrupted one bit for
// bit. Everything the next step reads is kept: the force and torque of the
// last evaluation (the first half kick uses them), the contact lists in slot
// order with their histories (summation order), the positions at the last
// list build and the build counter (when the next rebuild and spatial sort
// happen), a pending removal's history archive, the walls' active flags, and
// whether wetting has started.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {
namespace {

constexpr std::uint32_t kSimMagic = 0x4D495357;  // "WSIM"
// 2: liquid films and budget; 3: 2D shear spring as its tangential component;
// 4: no pair normal forces (computed on demand)
// 5: removals keep the lists (no archived flag); 6: entries in reach;
// 7: radius growth since the build (set_radius); 8: the model by its keyword;
// 9: the wall loads apart from the wall list
constexpr std::uint32_t kSimVersion = 9;

// The arrays of a list and of an archive, in file order: one place, so that
// save and load cannot disagree.
template <class List, class F>
void list_arrays(List& l, F&& f) {
  f(l.first);
  f(l.partner);
  f(l.history);
}

template <class Loads, class F>
void load_arrays(Loads& l, F&& f) {
  f(l.normal_force);
  f(l.point);
  f(l.force);
}

template <class Archive, class F>
void archive_arrays(Archive& a, F&& f) {
  f(a.first_by_id);
  f(a.key);
  f(a.history);
}

// The histories as the dry law sees them (Simulation::save_state_as_dry):
// field by field (no padding bytes), the flags only those that outputs count.
void put_histories_as_dry(BinaryWriter& w, const std::vector<ContactHistory>& hs) {
  w.put<std::uint64_t>(hs.size());
  for (const ContactHistory& h : hs) {
    w.put(h.shear);
    w.put(h.liquid_volume);
    w.put<std::uint32_t>(h.flags & (ContactHistory::kBridge | ContactHistory::kBonded));
  }
}

void save_list(BinaryWriter& w, const ContactList& l, bool as_dry) {
  if (!as_dry) return list_arrays(l, [&](const auto& v) { w.put_vector(v); });
  w.put_vector(l.first);
  w.put_vector(l.partner);
  put_histories_as_dry(w, l.history);
}
void load_list(BinaryReader& r, ContactList& l) {
  list_arrays(l, [&](auto& v) { r.get_vector(v); });
}
void save_archive(BinaryWriter& w, const HistoryArchive& a, bool as_dry) {
  if (!as_dry) return archive_arrays(a, [&](const auto& v) { w.put_vector(v); });
  w.put_vector(a.first_by_id);
  w.put_vector(a.key);
  put_histories_as_dry(w, a.history);
}
void load_archive(BinaryReader& r, HistoryArchive& a) {
  archive_arrays(a, [&](auto& v) { r.get_vector(v); });
}

}  // namespace

void Simulation::save_state(BinaryWriter& w) const { write_state(w, false); }

void Simulation::save_state_as_dry(BinaryWriter& w) const {
  if (law_->wet() && !spent_)
    throw std::logic_error("Simulation::save_state_as_dry: the law \"" + std::string(law_->keyword()) +
                           "\" is not running as the dry law");
  write_state(w, true);
}

// as_dry: without the law's keyword, the wetting switch, the event counters
// and the flags that no output counts (save_state_as_dry).
void Simulation::write_state(BinaryWriter& w, bool as_dry) const {
  w.put(kSimMagic);
  w.put(kSimVersion);
  if (!as_dry) w.put_string(std::string(law_->keyword()));
  w.put<std::uint64_t>(walls_.size());
  for (const Segment& s : walls_) w.put<std::uint8_t>(s.active ? 1 : 0);
  w.put_vector(p_.id);
  w.put_vector(p_.position);
  w.put_vector(p_.velocity);
  w.put_vector(p_.force);
  w.put_vector(p_.angular_velocity);
  w.put_vector(p_.torque);
  w.put_vector(p_.radius);
  w.put_vector(p_.mass);
  w.put_vector(p_.inv_mass);
  w.put_vector(p_.inv_inertia);
  w.put_vector(p_.sqrt_mass);
  w.put_vector(p_.liquid);
  save_list(w, pairs_, as_dry);
  save_list(w, wall_list_, as_dry);
  load_arrays(force_.wall_loads(), [&](const auto& v) { w.put_vector(v); });
  save_archive(w, search_.archive_pairs(), as_dry);
  save_archive(w, search_.archive_walls(), as_dry);
  w.put_vector(built_at_);
  w.put<std::uint8_t>(dirty_ ? 1 : 0);
  if (!as_dry) w.put<std::uint8_t>(wet_ ? 1 : 0);
  w.put(next_id_);
  w.put(time_);
  w.put(steps_);
  w.put(builds_);
  w.put(force_.max_overlap());
  w.put<std::uint64_t>(force_.pairs_in_reach());
  if (!as_dry) w.put(events_);
  w.put(liquid_.added);
  w.put(liquid_.removed);
  w.put(grown_);
  w.put(step_grown_);
}

void Simulation::load_state(BinaryReader& r) {
  if (r.get<std::uint32_t>() != kSimMagic) throw std::runtime_error("checkpoint: not a simulation state");
  if (r.get<std::uint32_t>() != kSimVersion) throw std::runtime_error("checkpoint: unsupported simulation state version");
  if (const std::string model = r.get_string(); model != law_->keyword())
    throw std::runtime_error("checkpoint: the contact model \"" + model + "\" differs from the config's \"" +
                             std::string(law_->keyword()) + "\"");
  if (r.get<std::uint64_t>() != walls_.size()) throw std::runtime_error("checkpoint: the walls differ from the config's");
  for (Segment& s : walls_) s.active = r.get<std::uint8_t>() != 0;
  r.get_vector(p_.id);
  r.get_vector(p_.position);
  r.get_vector(p_.velocity);
  r.get_vector(p_.force);
  r.get_vector(p_.angular_velocity);
  r.get_vector(p_.torque);
  r.get_vector(p_.radius);
  r.get_vector(p_.mass);
  r.get_vector(p_.inv_mass);
  r.get_vector(p_.inv_inertia);
  r.get_vector(p_.sqrt_mass);
  r.get_vector(p_.liquid);
  const std::size_t n = p_.id.size();
  if (p_.position.size() != n || p_.velocity.size() != n || p_.force.size() != n ||
      p_.angular_velocity.size() != n || p_.torque.size() != n || p_.radius.size() != n || p_.mass.size() != n ||
      p_.inv_mass.size() != n || p_.inv_inertia.size() != n || p_.sqrt_mass.size() != n || p_.liquid.size() != n)
    throw std::runtime_error("checkpoint: inconsistent particle arrays");
  load_list(r, pairs_);
  load_list(r, wall_list_);
  load_arrays(force_.wall_loads(), [&](auto& v) { r.get_vector(v); });
  load_archive(r, search_.archive_pairs());
  load_archive(r, search_.archive_walls());
  r.get_vector(built_at_);
  dirty_ = r.get<std::uint8_t>() != 0;
  wet_ = r.get<std::uint8_t>() != 0;
  r.get(next_id_);
  r.get(time_);
  r.get(steps_);
  r.get(builds_);
  force_.set_max_overlap(r.get<double>());
  force_.set_pairs_in_reach(r.get<std::uint64_t>());
  force_.lists_changed();  // the mass roots are derived from the lists: refilled by the next pass
  r.get(events_);
  r.get(liquid_.added);
  r.get(liquid_.removed);
  r.get(grown_);
  r.get(step_grown_);
  if (!(grown_ >= 0.0) || !(step_grown_ >= 0.0)) throw std::runtime_error("checkpoint: corrupt radius growth");
  if (built_at_.size() != n) throw std::runtime_error("checkpoint: inconsistent neighbour-list state");
  const auto check_list = [&](const ContactList& l, std::size_t partners) {
    if (l.first.empty() && l.partner.empty()) return;  // never built, built at the next step
    if (l.first.size() != n + 1 || l.history.size() != l.partner.size() || l.first.back() != l.partner.size())
      throw std::runtime_error("checkpoint: inconsistent contact list");
    for (std::uint32_t k : l.partner)
      if (k >= partners) throw std::runtime_error("checkpoint: contact partner out of range");
  };
  check_list(pairs_, n);
  check_list(wall_list_, walls_.size());
  const WallLoads& loads = force_.wall_loads();  // a wall entry's last force and point
  if (loads.normal_force.size() != wall_list_.size() || loads.point.size() != wall_list_.size() ||
      loads.force.size() != wall_list_.size())
    throw std::runtime_error("checkpoint: inconsistent wall loads");
  // Derived from the walls, normally refreshed at each list build.
  walls_prepared_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) walls_prepared_[w] = prepare(walls_[w]);
  if (pairs_.first.size() == p_.size() + 1) force_.index(pairs_, p_.size(), params_);
  // The model is rebuilt from the config; only its on/off switch is state.
  law_->set_wet(wet_);
  update_spent();
}

}  // namespace wetsilo
