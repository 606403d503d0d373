// The contact laws the program knows (docs/architecture.md, "Adding a cohesion law"):
// the built-in ones, from one list of law types in laws.cpp, and any that a
// program or a test registers (register_law, law_engine_impl.hpp). Nothing
// else names a model: the config reader asks here for keywords, keys and
// whether a law is wet; a Simulation gets its LawHandle from make_law.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "wetsilo/contact/law_params.hpp"
#include "wetsilo/contact/models.hpp"
#include "wetsilo/sim/law_engine.hpp"

namespace wetsilo {

struct LawEntry {
  std::string_view keyword;
  std::string_view description;
  bool wet = false;
  std::span<const LawKey> keys;
  /// Reads the law's parameters (checking them) and makes its engine with
  /// the dry spring-dashpots and wet_walls of `spec`.
  std::function<LawHandle(LawParams&, const ContactSpec& spec)> make;
  /// Reads and checks the law's parameters only (the config reader: the run
  /// makes its engine later, from the spec).
  std::function<void(LawParams&)> check;
};

/// Every law, built-in first, in the order of the table (contact.model's choices).
const std::vector<LawEntry>& contact_laws();
/// The law named `keyword`, or nullptr.
const LawEntry* find_law(std::string_view keyword);
/// Adds a law (a keyword already known is an error: std::invalid_argument).
/// Returns true, so that a file can register one at static initialisation.
bool register_law(LawEntry entry);
/// The laws' keywords and key lists, for "only ... do" messages.
std::vector<LawKeyOwner> law_key_owners();

/// The engine of spec.model, its parameters read from spec.params (the same
/// checks as a config's); throws std::invalid_argument for an unknown model,
/// a bad or missing value, or a key the model does not use.
LawHandle make_law(const ContactSpec& spec);
/// "contact.KEY is set but contact.model = "MODEL" does not use it (only ... do)".
std::string unused_key_message(std::string_view key, std::string_view model);
/// True when the model has a cohesion law (needs wetting).
bool is_wet_model(std::string_view keyword);

}  // namespace wetsilo
