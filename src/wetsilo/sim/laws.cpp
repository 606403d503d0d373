// The one list of the built-in contact laws (docs/architecture.md §3, "Adding a cohesion
// law"): each law's file holds its keyword, parameters, reading and formula;
// adding one here is one line. The force pass is instantiated for each.
#include "wetsilo/sim/laws.hpp"

#include <stdexcept>
#include <tuple>

#include "wetsilo/contact/laws/bond.hpp"
#include "wetsilo/contact/laws/bridge_linear.hpp"
#include "wetsilo/contact/laws/capillary_bridge.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/sim/law_engine_impl.hpp"

namespace wetsilo {
namespace {

using BuiltinLaws = std::tuple<NoCohesion, ContactBond, LinearBridge, CapillaryBridge<WillettCapillary>,
                               CapillaryBridge<RabinovichCapillary>, CapillaryBridge<SoulieCapillary>>;

template <class... Law>
std::vector<LawEntry> entries_of(std::tuple<Law...>*) {
  return {law_entry<Law>()...};
}

std::vector<LawEntry>& table() {
  static std::vector<LawEntry> laws = entries_of(static_cast<BuiltinLaws*>(nullptr));
  return laws;
}

}  // namespace

const std::vector<LawEntry>& contact_laws() { return table(); }

const LawEntry* find_law(std::string_view keyword) {
  for (const LawEntry& e : table())
    if (e.keyword == keyword) return &e;
  return nullptr;
}

bool register_law(LawEntry entry) {
  if (find_law(entry.keyword))
    throw std::invalid_argument("register_law: contact model '" + std::string(entry.keyword) + "' is already known");
  table().push_back(std::move(entry));
  return true;
}

std::vector<LawKeyOwner> law_key_owners() {
  std::vector<LawKeyOwner> v;
  for (const LawEntry& e : table()) v.push_back({e.keyword, e.keys});
  return v;
}

LawHandle make_law(const ContactSpec& spec) {
  const LawEntry* e = find_law(spec.model);
  if (!e) throw std::invalid_argument("unknown contact model '" + spec.model + "'");
  ParamMap params = spec.params;
  params.forget_reads();
  LawHandle law = e->make(params, spec);
  for (const std::string& key : params.unread())
    throw std::invalid_argument("contact law: " + unused_key_message(key, spec.model));
  return law;
}

std::string unused_key_message(std::string_view key, std::string_view model) {
  const std::string who = key_owners(key, law_key_owners());
  return "contact." + std::string(key) + " is set but contact.model = \"" + std::string(model) +
         "\" does not use it (" + (who.empty() ? std::string("no law does") : "only " + who + " do") + ")";
}

bool is_wet_model(std::string_view keyword) {
  const LawEntry* e = find_law(keyword);
  return e && e->wet;
}

}  // namespace wetsilo
