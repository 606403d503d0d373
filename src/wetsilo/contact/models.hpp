// Contact models: the dry linear spring-dashpot with one cohesion law
// (contact/pipeline.hpp), short names for the built-in ones (the laws' own
// tests use them), and the plain-value spec a run is made from. Which laws
// exist is the registry's business (sim/laws.hpp), not this file's.
#pragma once

#include <string>
#include <vector>

#include "wetsilo/contact/laws/bond.hpp"
#include "wetsilo/contact/laws/bridge_linear.hpp"
#include "wetsilo/contact/laws/capillary_bridge.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/law_params.hpp"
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

/// A contact model as a config or a program gives it, as plain values
/// (config/silo_config.cpp fills it): the law's keyword, the dry laws, and
/// the law's own parameters, which the law reads itself (its read(), through
/// contact/law_params.hpp) whenever an engine is made from the spec
/// (sim/laws.hpp, make_law). params holds the keys without "contact.".
struct ContactSpec {
  std::string model = "dry";
  LinearSpringDashpot particle;
  LinearSpringDashpot wall;
  bool wet_walls = false;
  ParamMap params;
  friend bool operator==(const ContactSpec&, const ContactSpec&) = default;
};

}  // namespace wetsilo
