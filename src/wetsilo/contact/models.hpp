// The closed set of contact models the engine is compiled for. The run-time
// choice (config keyword -> model) is made once, in registry.cpp, and the
// engine loop is instantiated per alternative (docs/architecture.md).
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "wetsilo/contact/laws/bond.hpp"
#include "wetsilo/contact/laws/bridge_linear.hpp"
#include "wetsilo/contact/laws/capillary_bridge.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/pipeline.hpp"

namespace wetsilo {

using DryModel = ContactModel<NoCohesion>;
using BondModel = ContactModel<ContactBond>;
using LinearBridgeModel = ContactModel<LinearBridge>;
using WillettModel = ContactModel<CapillaryBridge<WillettCapillary>>;
using RabinovichModel = ContactModel<CapillaryBridge<RabinovichCapillary>>;
using SoulieModel = ContactModel<CapillaryBridge<SoulieCapillary>>;
// The same laws with liquid migration (laws/liquid_migration.hpp).
using WillettMigrationModel = ContactModel<CapillaryBridge<WillettCapillary, true>>;
using RabinovichMigrationModel = ContactModel<CapillaryBridge<RabinovichCapillary, true>>;
using SoulieMigrationModel = ContactModel<CapillaryBridge<SoulieCapillary, true>>;

/// The particle-particle and the particle-wall instance of one model.
template <class Model>
struct ModelSet {
  Model particle;
  Model wall;
  bool wet_walls = false;  ///< the cohesion also acts on wall contacts once wetting starts
};

using AnyModelSet = std::variant<ModelSet<DryModel>, ModelSet<BondModel>, ModelSet<LinearBridgeModel>,
                                 ModelSet<WillettModel>, ModelSet<RabinovichModel>, ModelSet<SoulieModel>,
                                 ModelSet<WillettMigrationModel>, ModelSet<RabinovichMigrationModel>,
                                 ModelSet<SoulieMigrationModel>>;

/// Everything needed to build a model set, as plain values (filled by config/silo_config.cpp).
struct ContactSpec {
  std::string model = "dry";
  LinearSpringDashpot particle;
  LinearSpringDashpot wall;
  double max_bridge_force = 0.0;  ///< F_cmax (N): bond strengths, bridge attraction
  double rupture_distance = 0.0;  ///< delta_n (m)
  double rupture_fraction = 0.1;
  bool bond_new_contacts = false;
  bool wet_walls = false;
  // Literature capillary laws (willett, rabinovich, soulie):
  double bridge_volume = 0.0;  ///< V (m^3); with liquid migration the largest bridge volume V_max
  /// Liquid migration (capillary laws only): initial film of every particle
  /// (m^3); 0 = off, every bridge holds bridge_volume.
  double liquid_per_particle = 0.0;
  double surface_tension = 0.0728;
  double contact_angle = 0.0;  ///< rad
  double viscosity = 0.0;      ///< Pa s
  double viscous_cutoff = 1e-6;
};

struct ModelInfo {
  const char* keyword;
  const char* description;
};

/// The keywords `contact.model` accepts, in the order of the table.
const std::vector<ModelInfo>& contact_models();
/// Builds the model set named by spec.model; throws std::invalid_argument for an unknown name.
AnyModelSet make_model_set(const ContactSpec& spec);
/// True when the model has a cohesion law (needs wetting).
bool is_wet_model(const std::string& keyword);

}  // namespace wetsilo
