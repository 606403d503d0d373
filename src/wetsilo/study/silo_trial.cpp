#include "wetsilo/study/silo_trial.hpp"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/core/text.hpp"
#include "wetsilo/study/runner.hpp"
#include "wetsilo/study/seeds.hpp"

namespace wetsilo {

std::uint64_t study_trial_seed(std::uint64_t base_seed, std::string_view condition, double xi, std::size_t trial) {
  return derive_trial_seed(base_seed, condition, xi, trial) &
         static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
}

std::vector<TrialSpec> make_trial_specs(const StudyConfig& study) {
  std::vector<TrialSpec> specs;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    const auto& cond = study.conditions[c];
    std::vector<std::string_view> seed_names;  // per xi: the condition whose sample it discharges
    for (const double xi : cond.xi) seed_names.push_back(study.conditions[sample_leader(study, c, xi)].name);
    for (std::size_t x = 0; x < cond.xi.size(); ++x)
      for (std::size_t t = 0; t < study.trials; ++t)
        specs.push_back({c, cond.name, x, cond.xi[x], t, study_trial_seed(study.base_seed, seed_names[x], cond.xi[x], t)});
  }
  return specs;
}

ResolvedTrial resolve_trial(const StudyConfig& study, const TrialRef& ref) {
  std::string names;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    const auto& cond = study.conditions[c];
    names += (names.empty() ? "" : ", ") + cond.name;
    if (cond.name != ref.condition) continue;
    if (ref.xi_index >= cond.xi.size())
      throw ConfigError(fmt::format("--trial {}: xi index {} is out of range: condition \"{}\" has {} xi (0..{})",
                                    format_trial_ref(ref.condition, ref.xi_index, ref.trial), ref.xi_index, cond.name,
                                    cond.xi.size(), cond.xi.size() - 1));
    if (ref.trial >= study.trials)
      throw ConfigError(fmt::format("--trial {}: trial {} is out of range: study.trials = {} (0..{})",
                                    format_trial_ref(ref.condition, ref.xi_index, ref.trial), ref.trial, study.trials,
                                    study.trials - 1));
    const double xi = cond.xi[ref.xi_index];
    ResolvedTrial r;
    const std::string& seed_name = study.conditions[sample_leader(study, c, xi)].name;
    r.spec = {c, cond.name, ref.xi_index, xi, ref.trial, study_trial_seed(study.base_seed, seed_name, xi, ref.trial)};
    r.table = trial_table(study, c, xi, r.spec.seed);
    return r;
  }
  throw ConfigError(fmt::format("--trial {}: no condition \"{}\" in the study (conditions: {})",
                                format_trial_ref(ref.condition, ref.xi_index, ref.trial), ref.condition, names));
}

namespace {


/// The eight detail values, from the text fields of a trial_details.csv row after condition, xi, trial.
constexpr std::size_t kDetailFields = 8;
bool parse_details(const std::vector<std::string_view>& f, TrialDetails& d) {
  if (f.size() != kDetailFields) return false;
  int settled = 0;
  bool ok = parse_number(f[0], d.mean_radius) && parse_number(f[1], d.outlet_width) && parse_number(f[2], settled) &&
            parse_number(f[3], d.fill_height) && parse_number(f[4], d.porosity) && parse_number(f[5], d.p1_peak_fill) &&
            parse_number(f[6], d.p1_peak_settle) && parse_number(f[7], d.p1_peak_discharge);
  d.settled = settled != 0;
  return ok && (settled == 0 || settled == 1);
}

/// The fields of a row after condition, xi, trial (fmt "{}": the shortest
/// text that reads back to the same double).
std::string details_fields(const TrialDetails& d) {
  return fmt::format("{},{},{},{},{},{},{},{}", d.mean_radius, d.outlet_width, d.settled ? 1 : 0, d.fill_height,
                     d.porosity, d.p1_peak_fill, d.p1_peak_settle, d.p1_peak_discharge);
}

}  // namespace

TrialDetails details_of(const SiloResult& res, const SiloSpec& spec) {
  TrialDetails d;
  d.mean_radius = res.mean_radius;
  d.outlet_width = spec.geometry.outlet_width;
  d.settled = res.settled;
  d.fill_height = res.fill_height;
  d.porosity = res.settled_porosity;
  for (const auto& row : res.rows) {
    if (row.pressure.empty()) continue;
    double& peak = row.phase == Phase::discharge ? d.p1_peak_discharge : d.p1_peak_fill;
    peak = std::max(peak, row.pressure[0]);
    if (row.phase == Phase::settling) d.p1_peak_settle = std::max(d.p1_peak_settle, row.pressure[0]);
  }
  return d;
}

TrialResult trial_result_of(const SiloResult& res, const SiloSpec& spec) {
  TrialResult r;
  r.outcome = res.outcome;
  r.particles_discharged = res.discharged;
  r.time_s = res.discharge_time;
  r.arch_size = res.arch.particles.size();
  r.details = details_of(res, spec);
  return r;
}

TrialFn make_silo_trial_fn(const StudyConfig& study) {
  return [&study](const TrialSpec& t) {
    const SiloSpec spec = trial_silo_spec(study, t.condition, t.xi, t.seed);
    const SiloResult res = run_silo(spec);  // SimulationError -> outcome "error" (run_one_trial)
    return trial_result_of(res, spec);
  };
}

TrialGroupFn make_silo_group_fn(const StudyConfig& study) {
  return [&study](const std::vector<TrialSpec>& group) {
    std::vector<SiloSpec> specs;
    for (const TrialSpec& t : group) specs.push_back(trial_silo_spec(study, t.condition, t.xi, t.seed));
    std::vector<TrialResult> out;
    std::vector<double> wall;
    std::vector<SiloResult> results;
    try {
      results = run_silo_group(specs, wall, {}, study.share_discharges);
    } catch (const SimulationError&) {
      // One discharge blew up: each trial alone (the same bits), so that
      // only that one is an error.
      const TrialFn one = make_silo_trial_fn(study);
      for (const TrialSpec& t : group) out.push_back(run_one_trial(one, t));
      return out;
    }
    for (std::size_t i = 0; i < specs.size(); ++i) {
      TrialResult r = trial_result_of(results[i], specs[i]);
      r.wall_s = wall[i];
      if (const auto& from = results[i].shared_from)
        r.payload = encode_shared_discharge(
            {group[*from].condition_name, results[i].shared_at - results[i].gate_open_time});
      out.push_back(std::move(r));
    }
    return out;
  };
}

void use_paired_samples(const StudyConfig& study, RunOptions& opts) {
  if (!study.paired) return;
  opts.group_of = [](const TrialSpec& s) { return s.seed; };  // the sample's seed (its leader's, sample_leader)
  opts.run_group = make_silo_group_fn(study);
}

std::string encode_shared_discharge(const SharedDischarge& s) { return fmt::format("{},{}", s.same_as, s.from_s); }

std::optional<SharedDischarge> decode_shared_discharge(std::string_view payload) {
  const std::size_t comma = payload.rfind(',');
  if (comma == std::string_view::npos || comma == 0) return std::nullopt;
  SharedDischarge s;
  s.same_as = std::string(payload.substr(0, comma));
  if (!parse_number(payload.substr(comma + 1), s.from_s) || !(s.from_s >= 0.0)) return std::nullopt;
  return s;
}

SharedDischargeLog::SharedDischargeLog(std::filesystem::path path)
    : rows_(std::move(path), std::string(header),
            [](const std::vector<std::string_view>& f) {
              return f.size() == 2 && decode_shared_discharge(fmt::format("{},{}", f[0], f[1])).has_value();
            },
            true) {}

void SharedDischargeLog::append(const TrialSpec& spec, const SharedDischarge& s) {
  rows_.append(spec, {encode_shared_discharge(s)});
}

std::size_t SharedDischargeLog::count(const std::vector<TrialSpec>& specs) const {
  return static_cast<std::size_t>(
      std::count_if(specs.begin(), specs.end(), [this](const TrialSpec& s) { return rows_.find(s).has_value(); }));
}

TrialDetailsLog::TrialDetailsLog(std::filesystem::path path)
    : rows_(std::move(path), std::string(header),
            [](const std::vector<std::string_view>& f) {
              TrialDetails d;
              return parse_details(f, d);
            },
            true) {}

void TrialDetailsLog::append(const TrialSpec& s, const TrialDetails& d) { rows_.append(s, {details_fields(d)}); }

std::optional<TrialDetails> TrialDetailsLog::find(const TrialSpec& s) const {
  const auto rows = rows_.find(s);
  TrialDetails d;
  if (!rows || rows->empty() || !parse_details(split_fields(rows->back()), d)) return std::nullopt;
  return d;
}

}  // namespace wetsilo
