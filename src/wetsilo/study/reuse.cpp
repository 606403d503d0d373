#include "wetsilo/study/reuse.hpp"

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <toml++/toml.h>

#include "wetsilo/core/text.hpp"
#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/silo_trial.hpp"
#include "wetsilo/study/trial_log.hpp"
#include "wetsilo/study/trial_rows.hpp"

namespace wetsilo {

namespace {

using Key = std::tuple<std::string, std::uint64_t, std::size_t>;  // condition name, quantize_xi, trial

Key key(const std::string& name, double xi, std::size_t trial) { return {name, quantize_xi(xi), trial}; }

[[noreturn]] void refuse(const std::filesystem::path& from, const std::string& why) {
  throw std::runtime_error(fmt::format("--reuse-from {}: {}", from.string(), why));
}

/// The lines of a file after its header, which must be `header`.
std::vector<std::string> body_lines(const std::filesystem::path& from, const std::filesystem::path& file,
                                    std::string_view header) {
  std::ifstream in(file, std::ios::binary);
  if (!in) refuse(from, fmt::format("cannot read {}", file.string()));
  std::vector<std::string> lines;
  std::string line;
  if (!std::getline(in, line) || line != header)
    refuse(from, fmt::format("{} has another header than this wetsilo's {}", file.string(), file.filename().string()));
  // A last line without its newline is a torn write: left out, as a resume does.
  std::stringstream rest;
  rest << in.rdbuf();
  const std::string text = rest.str();
  std::size_t pos = 0;
  for (std::size_t nl; (nl = text.find('\n', pos)) != std::string::npos; pos = nl + 1)
    lines.emplace_back(text, pos, nl - pos);
  return lines;
}

toml::table parse_key(const std::string& text, const std::string& what, const std::filesystem::path& from) {
  try {
    return toml::parse(text);
  } catch (const toml::parse_error& e) {
    refuse(from, fmt::format("{} cannot be read: {}", what, e.description()));
  }
}

}  // namespace

ReusedTrials reuse_trials(const std::filesystem::path& from, const std::filesystem::path& out, const std::string& key_text,
                          const std::vector<TrialSpec>& specs) {
  const std::filesystem::path their_key_path = from / "study-key.toml";
  std::ifstream kf(their_key_path, std::ios::binary);
  if (!kf) refuse(from, "no study-key.toml there (not the output folder of a wetsilo study)");
  std::stringstream ks;
  ks << kf.rdbuf();
  toml::table theirs = parse_key(ks.str(), their_key_path.string(), from);
  toml::table ours = parse_key(key_text, "this study's key", from);
  const toml::table their_conditions = theirs["condition"].as_table() ? *theirs["condition"].as_table() : toml::table{};
  const toml::table our_conditions = ours["condition"].as_table() ? *ours["condition"].as_table() : toml::table{};
  theirs.erase("condition");
  ours.erase("condition");
  if (theirs != ours)
    refuse(from, fmt::format("its base config differs from this study's (compare {} with this study's): only the "
                             "trials of a study with the same base config and seed can be reused",
                             their_key_path.string()));

  ReusedTrials r;
  std::set<std::string> shared;
  for (const auto& [name, set] : our_conditions) {
    const toml::node* other = their_conditions.get(name.str());
    const toml::table* their_set = other ? other->as_table() : nullptr;
    const toml::table* our_set = set.as_table();
    if (their_set && our_set && *their_set == *our_set) {
      shared.insert(std::string(name.str()));
      r.conditions.emplace_back(name.str());
    }
  }
  if (shared.empty()) refuse(from, "it has no condition with the name and the overrides of one of this study's");

  std::map<Key, const TrialSpec*> wanted;
  for (const TrialSpec& s : specs)
    if (shared.count(s.condition_name) != 0) wanted[key(s.condition_name, s.xi, s.trial)] = &s;

  // Their finished rows of our trials (the last row of a key wins, as in a resume).
  std::map<Key, LoggedTrial> found;
  for (const std::string& line : body_lines(from, from / "trials.csv", trial_log_header)) {
    const std::optional<LoggedTrial> t = parse_trial_line(line);
    if (!t) continue;
    const auto it = wanted.find(key(t->condition_name, t->xi, t->trial));
    if (it == wanted.end()) continue;
    if (t->seed != it->second->seed)
      refuse(from, fmt::format("its trial {}/xi = {}/{} has seed {} where this study derives {}", t->condition_name,
                               t->xi, t->trial, t->seed, it->second->seed));
    if (t->result.outcome == trial_outcome::error) {
      found.erase(it->first);
      continue;
    }
    found[it->first] = *t;
  }
  std::map<Key, std::string> details;
  for (const std::string& line : body_lines(from, from / "trial_details.csv", TrialDetailsLog::header)) {
    const auto f = split_fields(line);
    double xi = 0.0;
    std::size_t trial = 0;
    if (f.size() < 4 || !parse_number(f[1], xi) || !parse_number(f[2], trial)) continue;
    const Key k = key(std::string(f[0]), xi, trial);
    if (wanted.count(k) != 0) details[k] = std::string(line.substr(static_cast<std::size_t>(f[3].data() - line.data())));
  }

  TrialLog log(out / "trials.csv");
  TrialRowLog out_details(out / "trial_details.csv", std::string(TrialDetailsLog::header), nullptr, true);
  const std::set<TrialKey> done = log.finished_keys(specs);
  for (const auto& [k, t] : found) {
    const TrialSpec& s = *wanted.at(k);
    if (done.count(key_of(s)) != 0) {
      ++r.already;
      continue;
    }
    // Its details first: a trial row is never left without them.
    if (const auto d = details.find(k); d != details.end()) out_details.append(s, {d->second});
    log.append(s, t.result);
    ++r.copied;
  }
  return r;
}

}  // namespace wetsilo
