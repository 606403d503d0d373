// The one keyword -> contact model table (docs/architecture.md). Adding a law: add
// its alternative to AnyModelSet in models.hpp and one row here.
#include <functional>
#include <stdexcept>

#include "wetsilo/contact/models.hpp"

namespace wetsilo {
namespace {

template <class Model>
ModelSet<Model> with_dry(const ContactSpec& s, Model p, Model w) {
  p.dry = s.particle;
  w.dry = s.wall;
  return {p, w, s.wet_walls};
}

template <class Law, bool Migrate>
AnyModelSet capillary_with(const ContactSpec& s) {
  ContactModel<CapillaryBridge<Law, Migrate>> m;
  m.cohesion.volume = s.bridge_volume;
  m.cohesion.surface_tension = s.surface_tension;
  m.cohesion.contact_angle = s.contact_angle;
  m.cohesion.viscosity = s.viscosity;
  m.cohesion.viscous_cutoff = s.viscous_cutoff;
  m.cohesion.migration.max_bridge_volume = s.bridge_volume;
  m.cohesion.migration.liquid_per_particle = s.liquid_per_particle;
  return with_dry(s, m, m);
}

/// Fixed-volume bridges, or liquid migration when particles carry liquid.
template <class Law>
AnyModelSet capillary(const ContactSpec& s) {
  if (s.liquid_per_particle > 0.0) return capillary_with<Law, true>(s);
  return capillary_with<Law, false>(s);
}

struct Row {
  ModelInfo info;
  bool wet;
  std::function<AnyModelSet(const ContactSpec&)> make;
};

const std::vector<Row>& table() {
  static const std::vector<Row> rows = {
      {{"dry", "linear spring-dashpot with Coulomb friction (docs/physics.md §2)"}, false,
       [](const ContactSpec& s) -> AnyModelSet { return with_dry(s, DryModel{}, DryModel{}); }},
      {{"bond", "contact bond at every contact when wetting starts (paper 2.1)"}, true,
       [](const ContactSpec& s) -> AnyModelSet {
         BondModel m;
         m.cohesion.normal_strength = s.max_bridge_force;
         m.cohesion.shear_strength = s.max_bridge_force;
         m.cohesion.bond_new_contacts = s.bond_new_contacts;
         return with_dry(s, m, m);
       }},
      {{"bridge_linear", "the paper's user-defined liquid bridge, linear in the gap (paper 2.2)"}, true,
       [](const ContactSpec& s) -> AnyModelSet {
         LinearBridgeModel m;
         m.cohesion.max_force = s.max_bridge_force;
         m.cohesion.rupture_distance = s.rupture_distance;
         m.cohesion.rupture_fraction = s.rupture_fraction;
         return with_dry(s, m, m);
       }},
      {{"willett", "Willett et al. 2000 capillary bridge, closed form, unequal spheres"}, true,
       capillary<WillettCapillary>},
      {{"rabinovich", "Rabinovich et al. 2005 capillary bridge (immersion-height form)"}, true,
       capillary<RabinovichCapillary>},
      {{"soulie", "Soulie et al. 2006 capillary bridge for unequal spheres"}, true, capillary<SoulieCapillary>},
  };
  return rows;
}

}  // namespace

const std::vector<ModelInfo>& contact_models() {
  static const std::vector<ModelInfo> infos = [] {
    std::vector<ModelInfo> v;
    for (const auto& r : table()) v.push_back(r.info);
    return v;
  }();
  return infos;
}

AnyModelSet make_model_set(const ContactSpec& spec) {
  for (const auto& r : table())
    if (spec.model == r.info.keyword) return r.make(spec);
  throw std::invalid_argument("unknown contact model '" + spec.model + "'");
}

bool is_wet_model(const std::string& keyword) {
  for (const auto& r : table())
    if (keyword == r.info.keyword) return r.wet;
  return false;
}

}  // namespace wetsilo
