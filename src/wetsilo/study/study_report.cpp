#include "wetsilo/study/study_report.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "wetsilo/sim/laws.hpp"
#include "wetsilo/pictures/plot.hpp"
#include "wetsilo/study/seeds.hpp"

namespace wetsilo {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double fisher_greater(std::size_t j_b, std::size_t n_b, std::size_t j_a, std::size_t n_a) {
  const auto lchoose = [](double n, double k) { return std::lgamma(n + 1) - std::lgamma(k + 1) - std::lgamma(n - k + 1); };
  const double m = static_cast<double>(j_a + j_b);  // jams in all
  const double n = static_cast<double>(n_a + n_b);
  const double nb = static_cast<double>(n_b);
  const double denom = lchoose(n, nb);
  double p = 0.0;
  const std::size_t hi = std::min(j_a + j_b, n_b);
  for (std::size_t x = j_b; x <= hi; ++x) {
    const double xd = static_cast<double>(x);
    if (m - xd > n - nb) continue;  // more jams left for a than a has trials
    p += std::exp(lchoose(m, xd) + lchoose(n - m, nb - xd) - denom);
  }
  return std::min(1.0, p);
}

ProportionComparison compare_jamming(const std::vector<JammingRow>& a, const std::vector<JammingRow>& b) {
  ProportionComparison c;
  double num = 0.0;
  double var = 0.0;
  for (const auto& ra : a) {
    const auto it = std::find_if(b.begin(), b.end(),
                                 [&](const JammingRow& rb) { return quantize_xi(rb.xi) == quantize_xi(ra.xi); });
    if (it == b.end() || ra.n_trials == 0 || it->n_trials == 0) continue;
    const JammingRow& rb = *it;
    ++c.strata;
    c.n_a += ra.n_trials;
    c.n_b += rb.n_trials;
    c.j_a += ra.n_jammed;
    c.j_b += rb.n_jammed;
    XiComparison x;
    x.xi = ra.xi;
    x.j_a = ra.n_jammed;
    x.n_a = ra.n_trials;
    x.j_b = rb.n_jammed;
    x.n_b = rb.n_trials;
    x.p_greater = fisher_greater(x.j_b, x.n_b, x.j_a, x.n_a);
    x.p_less = fisher_greater(x.j_a, x.n_a, x.j_b, x.n_b);
    c.per_xi.push_back(x);
    if (rb.wilson_lo > ra.wilson_hi) ++c.separated_up;
    if (rb.wilson_hi < ra.wilson_lo) ++c.separated_down;
    // 2x2 table of this xi: rows b / a, columns jammed / not.
    const double nb = static_cast<double>(rb.n_trials);
    const double na = static_cast<double>(ra.n_trials);
    const double m1 = static_cast<double>(ra.n_jammed + rb.n_jammed);
    const double t = na + nb;
    num += static_cast<double>(rb.n_jammed) - nb * m1 / t;
    if (t > 1.0) var += na * nb * m1 * (t - m1) / (t * t * (t - 1.0));
  }
  c.pooled_a = c.n_a ? static_cast<double>(c.j_a) / static_cast<double>(c.n_a) : 0.0;
  c.pooled_b = c.n_b ? static_cast<double>(c.j_b) / static_cast<double>(c.n_b) : 0.0;
  if (var > 0.0) {
    c.z = num / std::sqrt(var);
    c.p_greater = 1.0 - normal_cdf(c.z);
    c.p_two_sided = std::min(1.0, 2.0 * (1.0 - normal_cdf(std::fabs(c.z))));
  } else {
    c.z = 0.0;  // no jams or no passes anywhere: nothing to tell apart
    c.p_greater = 1.0;
    c.p_two_sided = 1.0;
  }
  return c;
}

namespace {

struct ConditionInfo {
  std::size_t index = 0;
  std::string name;
  bool mono = true;
  bool wet = false;
  std::string model;
  std::string generation;  ///< sample.generation: "fall" or "expansion"
  double fcmax = 0.0;
  std::string size_key;   ///< StudyCondition::size_key
  std::string model_key;  ///< StudyCondition::model_key
  std::vector<JammingRow> rows;
  std::vector<const TrialDetails*> details;
  std::vector<double> detail_xi;  ///< the xi of each of `details`
  double realised_mean_radius = 0.0;  ///< mean over trials (0 if no details)
};

std::string fmt_p(double p) { return p < 1e-4 ? "< 1e-4" : fmt::format("{:.2g}", p); }

std::string verdict_greater(const ProportionComparison& c) {
  if (c.strata == 0) return "**not tested** (no shared xi with trials)";
  if (c.p_greater < 0.05) return fmt::format("**supported** at 95 % (CMH z = {:.2f}, one-sided p = {})", c.z, fmt_p(c.p_greater));
  if (c.z < 0 && c.p_two_sided < 0.05)
    return fmt::format("**contradicted**: significantly the other way (CMH z = {:.2f}, two-sided p = {})", c.z,
                       fmt_p(c.p_two_sided));
  return fmt::format("**not shown** at 95 % (CMH z = {:.2f}, one-sided p = {})", c.z, fmt_p(c.p_greater));
}

/// "; per xi, b vs a ...: xi = 3.5: 9/20 vs 15/20 (b lower, p = 0.05); ..."
std::string per_xi_text(const ProportionComparison& c, const std::string& a, const std::string& b) {
  std::string per_xi;
  for (const auto& x : c.per_xi) {
    const std::string what = x.p_greater < 0.05 ? fmt::format("{} higher, p = {}", b, fmt_p(x.p_greater))
                             : x.p_less < 0.05  ? fmt::format("{} lower, p = {}", b, fmt_p(x.p_less))
                                                : fmt::format("no difference at 95 %, p = {}",
                                                             fmt_p(std::min(1.0, 2.0 * std::min(x.p_greater, x.p_less))));
    per_xi += fmt::format("{}xi = {}: {}/{} vs {}/{} ({})", per_xi.empty() ? "" : "; ", x.xi, x.j_b, x.n_b, x.j_a,
                          x.n_a, what);
  }
  if (per_xi.empty()) return "";
  return fmt::format(". Per xi, {} vs {} (Fisher exact test, uncorrected for the {} xi: one-sided p of a direction significant at "
                     "95 %, else the two-sided p): {}",
                     b, a, c.per_xi.size(), per_xi);
}

std::string comparison_numbers(const ProportionComparison& c, const std::string& a, const std::string& b) {
  return fmt::format(
      "pooled over {} xi: P_J({}) = {}/{} = {:.3f}, P_J({}) = {}/{} = {:.3f} (difference {:+.3f}); Wilson intervals "
      "separate at {} xi in this direction, {} the other way",
      c.strata, b, c.j_b, c.n_b, c.pooled_b, a, c.j_a, c.n_a, c.pooled_a, c.pooled_b - c.pooled_a, c.separated_up,
      c.separated_down);
}

struct MeanSd {
  std::size_t n = 0;
  double mean = 0.0;
  double var = 0.0;  ///< sample variance
};
MeanSd mean_sd(const std::vector<double>& v) {
  MeanSd m;
  m.n = v.size();
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    for (double x : v) m.var += (x - m.mean) * (x - m.mean);
    m.var /= static_cast<double>(v.size() - 1);
  }
  return m;
}

std::vector<io::ErrorBarSeries> plot_series(const std::vector<ConditionInfo>& conds, const std::vector<std::size_t>& which) {
  std::vector<io::ErrorBarSeries> out;
  for (std::size_t k = 0; k < which.size(); ++k) {
    const ConditionInfo& c = conds[which[k]];
    io::ErrorBarSeries s;
    s.label = c.name;
    s.color = io::series_color(which[k]);
    for (const auto& r : c.rows)
      if (r.n_trials > 0) s.points.push_back({r.xi, r.p_jam, r.wilson_lo, r.wilson_hi});
    if (!s.points.empty()) out.push_back(std::move(s));
  }
  return out;
}

void write_plot(const std::filesystem::path& path, const std::string& title, const std::vector<io::ErrorBarSeries>& s) {
  double lo = 1e300, hi = -1e300;
  for (const auto& se : s)
    for (const auto& p : se.points) {
      lo = std::min(lo, p.x);
      hi = std::max(hi, p.x);
    }
  io::ErrorBarOptions o;
  o.plot.title = title;
  o.plot.x_label = "xi = D / 2R_ave";
  o.plot.y_label = "jamming probability P_J (95 % Wilson interval)";
  o.plot.y_min = 0.0;
  o.plot.y_max = 1.05;
  const double span = hi > lo ? hi - lo : 1.0;
  o.plot.x_min = lo - 0.08 * span;
  o.plot.x_max = hi + 0.08 * span;
  o.dodge = s.size() > 1 ? 0.012 * span : 0.0;
  io::plot_points_with_error_bars(s, o, path);
}

/// What each condition is (from its resolved spec and its pairing keys), its
/// rows of the jamming table and the details of its trials.
std::vector<ConditionInfo> describe_conditions(const StudyReportInput& in, const std::vector<JammingRow>& table) {
  const StudyConfig& st = *in.study;
  std::vector<ConditionInfo> conds;
  for (std::size_t i = 0; i < st.conditions.size(); ++i) {
    const auto& c = st.conditions[i];
    ConditionInfo info;
    info.index = i;
    info.name = c.name;
    info.mono = c.spec.sample.radius_max == c.spec.sample.radius_min;
    info.model = c.spec.contact.model;
    info.generation = c.spec.sample.generation;
    info.wet = is_wet_model(info.model);
    info.fcmax = c.spec.contact.params.number_or("max_bridge_force", 0.0);
    info.size_key = c.size_key;
    info.model_key = c.model_key;
    for (const auto& r : table)
      if (r.condition == i) info.rows.push_back(r);
    double sum = 0.0;
    for (const auto& rec : in.records) {
      if (rec.spec.condition != i) continue;
      const auto it = in.details.find(key_of(rec.spec));
      if (it == in.details.end()) continue;
      info.details.push_back(&it->second);
      info.detail_xi.push_back(rec.spec.xi);
      sum += it->second.mean_radius;
    }
    if (!info.details.empty()) info.realised_mean_radius = sum / static_cast<double>(info.details.size());
    conds.push_back(std::move(info));
  }
  return conds;
}

/// The study's wet models, in the order of their first condition.
std::vector<std::string> wet_models_of(const std::vector<ConditionInfo>& conds) {
  std::vector<std::string> wet_models;
  for (const auto& c : conds)
    if (c.wet && std::find(wet_models.begin(), wet_models.end(), c.model) == wet_models.end())
      wet_models.push_back(c.model);
  return wet_models;
}

/// jamming.png (every condition) and one jamming-MODEL.png per wet model (the
/// paper's Fig. 7 is the contact bond, Fig. 8 the user-defined bridge): that
/// model's conditions with the dry conditions of the same size distribution
/// (and other settings) as one of them. Appends the files drawn to `written`.
void write_jamming_plots(const std::filesystem::path& dir, const std::string& title,
                         const std::vector<ConditionInfo>& conds, const std::vector<std::string>& wet_models,
                         std::vector<std::filesystem::path>& written) {
  std::vector<std::size_t> all(conds.size());
  for (std::size_t i = 0; i < conds.size(); ++i) all[i] = i;
  const auto plot = [&](const std::string& file, const std::string& plot_title, const std::vector<std::size_t>& which) {
    const auto s = plot_series(conds, which);
    if (s.empty()) return;
    write_plot(dir / file, plot_title, s);
    written.push_back(dir / file);
  };
  plot("jamming.png", title, all);
  for (const auto& m : wet_models) {
    std::vector<std::size_t> which;
    for (const auto& c : conds) {
      bool take = c.model == m;
      if (!c.wet)
        for (const auto& w : conds) take = take || (w.model == m && w.size_key == c.size_key);
      if (take) which.push_back(c.index);
    }
    const std::string what = m == "bond"            ? "contact-bond model (paper Fig. 7)"
                             : m == "bridge_linear" ? "user-defined liquid-bridge model (paper Fig. 8)"
                                                    : m + " model";
    plot(fmt::format("jamming-{}.png", m), title + ": dry vs " + what, which);
  }
}

/// The cost lines: this run's, and every run's on the folder (runs.csv).
void report_cost(std::ostringstream& md, const StudyReportInput& in) {
  const std::size_t done = in.records.size();
  double trial_wall = 0.0;
  for (const auto& r : in.records) trial_wall += r.result.wall_s;
  if (in.ran > 0 && in.wall_s > 0)
    md << fmt::format("- this run: {} trials in {:.0f} s wall on {} workers = {:.0f} trials/hour (mean {:.1f} s of "
                      "wall time per trial)\n",
                      in.ran, in.wall_s, in.workers, 3600.0 * static_cast<double>(in.ran) / in.wall_s,
                      done ? trial_wall / static_cast<double>(done) : 0.0);
  if (in.history.size() > 1 || (in.history.size() == 1 && in.ran == 0)) {
    std::size_t ran = 0;
    double wall = 0.0;
    for (const auto& h : in.history) {
      ran += h.ran;
      wall += h.wall_s;
    }
    md << fmt::format("- all {} runs on this folder (runs.csv): {} trials in {:.0f} s wall = {:.0f} trials/hour; ",
                      in.history.size(), ran, wall, wall > 0 ? 3600.0 * static_cast<double>(ran) / wall : 0.0);
    std::string list;
    for (std::size_t i = 0; i < in.history.size(); ++i)
      if (in.history[i].ran > 0)
        list += fmt::format("{}run {}: {} trials in {:.0f} s on {} {}", list.empty() ? "" : ", ", i + 1,
                            in.history[i].ran, in.history[i].wall_s, in.history[i].workers, in.history[i].how);
    md << list;
    md << "\n";
  }
}

/// Title, completeness, the command, the counts, the cost, the seed, the notes.
void report_header(std::ostringstream& md, const StudyReportInput& in) {
  const StudyConfig& st = *in.study;
  const std::size_t done = in.records.size();
  std::size_t errors = 0;
  for (const auto& r : in.records)
    if (r.result.outcome == trial_outcome::error) ++errors;
  md << fmt::format("# {} study: {}\n\n", st.avalanches ? "Avalanche" : "Jamming", st.title);
  if (done < in.total_trials)
    md << fmt::format("**Incomplete: {} of {} trials.** Resume with `{}`.\n\n", done, in.total_trials, in.command);
  md << fmt::format("- config: `{}`; command: `{}`\n", st.source, in.command);
  md << fmt::format("- {} conditions, {} trials per (condition, xi), {} trials in all; {} done ({} failed with an error "
                    "and are left out of N)\n",
                    st.conditions.size(), st.trials, in.total_trials, done, errors);
  report_cost(md, in);
  if (in.shared_discharges)
    md << fmt::format("- paired samples with shared discharges: {} of the {} trials took the discharge of another "
                      "condition's trial of their sample from the first rows after the gate on, bit for bit "
                      "(`shared_discharges.csv`; their wall time is their own part)\n",
                      *in.shared_discharges, done);
  md << fmt::format("- base seed {}; each trial's seed is derived from (base seed, condition name, xi, trial)\n",
                    st.base_seed);
  if (!st.notes.empty()) md << "\n" << st.notes << "\n";
}

void report_conditions(std::ostringstream& md, const StudyConfig& st, const std::vector<ConditionInfo>& conds) {
  md << "\n## Conditions\n\n"
        "xi = D / (2 R_ave) with R_ave = (radius_min + radius_max) / 2 of the condition's radius range (for the "
        "paper's [0.80, 1.25] mm sample 1.025 mm, not the paper's stated 1.00 mm: docs/physics.md §4); the realised mean is the "
        "mean radius of the generated samples, averaged over the trials.\n\n"
        "| condition | radii (mm) | R_ave (mm) | realised mean (mm) | model | F_cmax (N) | particles | xi |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < conds.size(); ++i) {
    const auto& c = st.conditions[i];
    std::string xis;
    for (double x : c.xi) xis += (xis.empty() ? "" : ", ") + fmt::format("{}", x);
    md << fmt::format("| {} | {}{} | {:.4g} | {} | {} | {} | {} | {} |\n", c.name, c.spec.sample.radius_min * 1e3,
                      conds[i].mono ? "" : fmt::format(" - {}", c.spec.sample.radius_max * 1e3), c.mean_radius * 1e3,
                      conds[i].details.empty() ? "-" : fmt::format("{:.4f}", conds[i].realised_mean_radius * 1e3),
                      conds[i].model, conds[i].wet ? fmt::format("{:.4g}", conds[i].fcmax) : "-",
                      c.spec.sample.count, xis);
  }
}

void report_jamming_table(std::ostringstream& md, const StudyConfig& st, const std::vector<JammingRow>& table,
                          const std::vector<std::string>& wet_models) {
  md << "\n## Jamming probability\n\n![P_J vs xi](jamming.png)\n\n";
  for (const auto& m : wet_models) md << fmt::format("![P_J vs xi, dry vs {0}](jamming-{0}.png)\n\n", m);
  md << "| condition | xi | D (mm) | N | N_J | P_J | 95 % Wilson | timeouts | errors |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : table)
    md << fmt::format("| {} | {} | {:.3f} | {} | {} | {:.3f} | [{:.3f}, {:.3f}] | {} | {} |\n", r.condition_name,
                      r.xi, outlet_width(st.conditions[r.condition], r.xi) * 1e3, r.n_trials, r.n_jammed, r.p_jam,
                      r.wilson_lo, r.wilson_hi, r.n_timeout, r.n_error);
}

/// (a): per condition and over all, how often the discharge peak is the higher one.
/// How the conditions' samples were made, for the reading of (a).
std::string generation_note(const std::vector<ConditionInfo>& conds) {
  const bool fall = std::any_of(conds.begin(), conds.end(), [](const auto& c) { return c.generation == "fall"; });
  const bool grown = std::any_of(conds.begin(), conds.end(), [](const auto& c) { return c.generation != "fall"; });
  if (fall && grown)
    return "some conditions' samples fall from a loose placement, whose impacts are part of filling, and some are "
           "grown in place by radius expansion, as the paper's PFC samples are";
  if (fall)
    return "our samples are dropped from a loose random placement, so filling includes the impacts of a falling "
           "sample, which the paper's in-place PFC generation does not have";
  return "our samples are grown in place by radius expansion without gravity, as the paper's PFC samples are, so "
         "filling has no falling impacts";
}

void report_peak_phase(std::ostringstream& md, const std::vector<ConditionInfo>& conds) {
  md << "### (a) The peak bottom-wall pressure occurs during discharge, not during filling\n\n"
     << fmt::format("Two readings, per trial: the discharge peak against the peak of the whole time before the gate "
                    "opens (filling and settling: the claim as worded; {}), and against the peak of the settling "
                    "phase alone (the packing at rest).\n\n",
                    generation_note(conds))
     << "| condition | trials | discharge > fill+settle peak [95 % Wilson] | discharge > settling peak [95 % Wilson] "
        "| mean fill+settle peak (Pa) | mean settling peak (Pa) | mean discharge peak (Pa) |\n"
        "|---|---|---|---|---|---|---|\n";
  std::size_t k_all = 0, k_settle_all = 0, n_all = 0;
  for (const auto& c : conds) {
    std::size_t k = 0, ks = 0;
    std::vector<double> f, se, d;
    for (const auto* t : c.details) {
      if (t->p1_peak_discharge > t->p1_peak_fill) ++k;
      if (t->p1_peak_discharge > t->p1_peak_settle) ++ks;
      f.push_back(t->p1_peak_fill);
      se.push_back(t->p1_peak_settle);
      d.push_back(t->p1_peak_discharge);
    }
    const std::size_t n = c.details.size();
    k_all += k;
    k_settle_all += ks;
    n_all += n;
    const auto frac = [n](std::size_t x) {
      const Interval ci = wilson_interval(x, n);
      return fmt::format("{}/{} = {:.2f} [{:.2f}, {:.2f}]", x, n,
                         n ? static_cast<double>(x) / static_cast<double>(n) : 0.0, ci.lo, ci.hi);
    };
    md << fmt::format("| {} | {} | {} | {} | {:.0f} | {:.0f} | {:.0f} |\n", c.name, n, frac(k), frac(ks),
                      mean_sd(f).mean, mean_sd(se).mean, mean_sd(d).mean);
  }
  const auto verdict = [&](std::size_t k) {
    const Interval ci = wilson_interval(k, n_all);
    const std::string v = n_all == 0    ? "**not tested** (no trial details)"
                          : ci.lo > 0.5 ? "**supported** at 95 %"
                          : ci.hi < 0.5 ? "**contradicted** at 95 %"
                                        : "**not shown** at 95 %";
    return fmt::format("{} of {} trials ({:.3f}, 95 % Wilson [{:.3f}, {:.3f}]): {}", k, n_all,
                       n_all ? static_cast<double>(k) / static_cast<double>(n_all) : 0.0, ci.lo, ci.hi, v);
  };
  md << fmt::format("\nAll conditions (the claim holds for most trials if the interval lies above 1/2): the "
                    "discharge peak is above the filling-and-settling peak in {}; above the settling peak in {}.\n\n",
                    verdict(k_all), verdict(k_settle_all));
}

/// Two conditions the report compares: a the reference, b the other.
struct Pair {
  std::size_t a, b;
};

/// (b): the discharge peaks of each dry/wet pair, by Welch's z.
void report_dry_wet_pressure(std::ostringstream& md, const std::vector<ConditionInfo>& conds,
                             const std::vector<Pair>& dry_wet) {
  md << "### (b) The peak bottom-wall pressure is higher for dry than for wet particles\n\n";
  if (dry_wet.empty()) md << "Not tested: the study has no dry and wet conditions of the same size distribution.\n";
  for (const auto& p : dry_wet) {
    // The peak depends on xi: pooled over the xi both conditions have, so
    // that a condition with a longer xi list is not weighted by its extra xi.
    std::set<std::uint64_t> xa, shared;
    for (double x : conds[p.a].detail_xi) xa.insert(quantize_xi(x));
    for (double x : conds[p.b].detail_xi)
      if (xa.count(quantize_xi(x)) != 0) shared.insert(quantize_xi(x));
    if (shared.empty() && !conds[p.a].details.empty() && !conds[p.b].details.empty()) {
      md << fmt::format("- {} vs {}: not tested (the two conditions have no xi in common)\n", conds[p.a].name,
                        conds[p.b].name);
      continue;
    }
    std::size_t left_out = 0;
    const auto peaks = [&](const ConditionInfo& c) {
      std::vector<double> v;
      for (std::size_t k = 0; k < c.details.size(); ++k) {
        if (shared.count(quantize_xi(c.detail_xi[k])) != 0)
          v.push_back(c.details[k]->p1_peak_discharge);
        else
          ++left_out;
      }
      return v;
    };
    const std::vector<double> da = peaks(conds[p.a]), db = peaks(conds[p.b]);
    const MeanSd ma = mean_sd(da), mb = mean_sd(db);
    if (ma.n < 2 || mb.n < 2) {
      md << fmt::format("- {} vs {}: not tested (too few trials with details at the {} xi both have: {} and {})\n",
                        conds[p.a].name, conds[p.b].name, shared.size(), ma.n, mb.n);
      continue;
    }
    const double se = std::sqrt(ma.var / static_cast<double>(ma.n) + mb.var / static_cast<double>(mb.n));
    const double z = se > 0 ? (ma.mean - mb.mean) / se : 0.0;
    const double pg = 1.0 - normal_cdf(z);
    const std::string v = pg < 0.05 ? fmt::format("**supported** at 95 % (Welch z = {:.2f}, one-sided p = {})", z, fmt_p(pg))
                          : (z < 0 && 2 * (1 - normal_cdf(-z)) < 0.05)
                              ? fmt::format("**contradicted**: wet significantly higher (Welch z = {:.2f})", z)
                              : fmt::format("**not shown** at 95 % (Welch z = {:.2f}, one-sided p = {})", z, fmt_p(pg));
    md << fmt::format("- {} (dry) vs {} (wet, {}): mean discharge peak {:.0f} ± {:.0f} Pa vs {:.0f} ± {:.0f} Pa "
                      "(mean ± standard error; {} and {} trials, pooled over the {} xi both have{}; difference "
                      "{}): {}\n",
                      conds[p.a].name, conds[p.b].name, conds[p.b].model, ma.mean,
                      std::sqrt(ma.var / static_cast<double>(ma.n)), mb.mean,
                      std::sqrt(mb.var / static_cast<double>(mb.n)), ma.n, mb.n, shared.size(),
                      left_out == 0 ? "" : fmt::format(", {} trials at the other xi left out", left_out),
                      mb.mean > 0 ? fmt::format("{:+.1f} %", 100.0 * (ma.mean - mb.mean) / mb.mean)
                                  : std::string("undefined, the wet mean is 0"),
                      v);
  }
  md << "\n";
}

/// (c): P_J of each poly condition against the mono one of the same model.
void report_mono_poly_jamming(std::ostringstream& md, const std::vector<ConditionInfo>& conds,
                              const std::vector<Pair>& mono_poly) {
  md << "### (c) P_J of the polydisperse sample > P_J of the monodisperse one\n\n";
  if (mono_poly.empty()) md << "Not tested: the study has no mono/poly pair with the same contact model.\n";
  for (const auto& p : mono_poly) {
    const auto c = compare_jamming(conds[p.a].rows, conds[p.b].rows);
    md << fmt::format("- {} vs {}: {}: {}{}\n", conds[p.b].name, conds[p.a].name,
                      comparison_numbers(c, conds[p.a].name, conds[p.b].name), verdict_greater(c),
                      per_xi_text(c, conds[p.a].name, conds[p.b].name));
  }
  md << "\n";
}

/// One weak-liquid condition against its dry one: "close to dry", with how close.
void report_close_to_dry(std::ostringstream& md, const ConditionInfo& dry, const ConditionInfo& w,
                         const ProportionComparison& c, const std::string& nums) {
  const bool close = c.strata > 0 && c.p_two_sided >= 0.05;
  // How close: Newcombe's hybrid score interval (1998, method 10) of
  // the pooled difference, from the two Wilson intervals.
  const Interval ia = wilson_interval(c.j_a, c.n_a), ib = wilson_interval(c.j_b, c.n_b);
  const double d = c.pooled_b - c.pooled_a;
  const double d_lo = d - std::sqrt((c.pooled_b - ib.lo) * (c.pooled_b - ib.lo) +
                                    (ia.hi - c.pooled_a) * (ia.hi - c.pooled_a));
  const double d_hi = d + std::sqrt((ib.hi - c.pooled_b) * (ib.hi - c.pooled_b) +
                                    (c.pooled_a - ia.lo) * (c.pooled_a - ia.lo));
  md << fmt::format(
      "- {} ({}, F_cmax = {:.4g} N) is close to {}: {}: {} (two-sided CMH p = {}; \"close\" = no difference "
      "detected at 95 %, which bounds it only as tightly as N allows: the pooled difference is {:+.3f}, 95 % "
      "Newcombe interval [{:+.3f}, {:+.3f}]){}{}\n",
      w.name, w.model, w.fcmax, dry.name, nums,
      c.strata == 0 ? "**not tested**" : close ? "**supported**" : "**not supported**: it differs",
      fmt_p(c.p_two_sided), d, d_lo, d_hi, per_xi_text(c, dry.name, w.name),
      w.model == "bond" ? fmt::format("; one-sided test of wet > dry (the paper's Fig. 7 claim for the "
                                      "monodisperse sample): {}",
                                      verdict_greater(c))
                        : "");
}

/// (d): P_J of each wet condition against its dry one: strong bridges jam
/// more, weak ones (F_cmax < 0.1 N) are close to dry.
void report_wet_dry_jamming(std::ostringstream& md, const std::vector<ConditionInfo>& conds,
                            const std::vector<Pair>& dry_wet) {
  md << "### (d) P_J(wet, F_cmax = 1 N) > P_J(dry); F_cmax = 0.0005 N is close to dry\n\n";
  if (dry_wet.empty()) md << "Not tested: the study has no dry and wet conditions of the same size distribution.\n";
  for (const auto& p : dry_wet) {
    const auto& w = conds[p.b];
    const auto c = compare_jamming(conds[p.a].rows, w.rows);
    const std::string nums = comparison_numbers(c, conds[p.a].name, w.name);
    if (w.fcmax >= 0.1) {
      md << fmt::format("- {} ({}, F_cmax = {:.4g} N) jams more than {}: {}: {}{}\n", w.name, w.model, w.fcmax,
                        conds[p.a].name, nums, verdict_greater(c), per_xi_text(c, conds[p.a].name, w.name));
    } else {
      report_close_to_dry(md, conds[p.a], w, c, nums);
    }
  }
  md << "\n";
}

/// The paper's conclusions (a)-(d), each with its test and verdict. Pairs:
/// dry vs wet of the same size distribution; mono vs poly of the same model.
void report_conclusions(std::ostringstream& md, const std::vector<ConditionInfo>& conds) {
  md << "\n## The paper's conclusions (docs/physics.md §6 a-d)\n\n"
        "Tests at 95 %: differences in P_J by a Cochran-Mantel-Haenszel test stratified by xi (pooled over the shared "
        "xi grid), one-sided in the paper's direction; per xi, whether the two 95 % Wilson intervals separate. "
        "Pressures: the bottom probe (point 1, the lowest tenth of the right hopper wall) of every trial, its peak "
        "before the gate opens (filling and settling) and after (discharge), from the trials themselves "
        "(trial_details.csv), not from extra runs.\n\n";
  report_peak_phase(md, conds);
  std::vector<Pair> dry_wet, mono_poly;
  for (const auto& a : conds)
    for (const auto& b : conds) {
      if (!a.wet && b.wet && a.size_key == b.size_key) dry_wet.push_back({a.index, b.index});
      if (a.mono && !b.mono && a.model_key == b.model_key) mono_poly.push_back({a.index, b.index});
    }
  report_dry_wet_pressure(md, conds, dry_wet);
  report_mono_poly_jamming(md, conds, mono_poly);
  report_wet_dry_jamming(md, conds, dry_wet);
}

/// The files, and how to re-run one trial (with up to three jams as examples).
void report_outputs(std::ostringstream& md, const StudyReportInput& in) {
  md << "## Outputs and re-running a trial\n\n"
        "- `trials.csv`: one row per trial (condition, xi, trial, seed, outcome, particles discharged, time to the "
        "jam or to empty after the gate opened (s), arch size, wall time); `trial_details.csv`: realised mean radius, "
        "outlet width, settled flag, fill height, porosity and the bottom probe's peaks before and after the gate "
        "opened; `jamming.csv`: N, N_J, P_J and the 95 % Wilson interval per (condition, xi).\n"
        "- Any trial alone, with the same overrides and seed (XI_INDEX counts from 0 in the condition's xi list):\n\n"
     << fmt::format("      {} --trial CONDITION/XI_INDEX/TRIAL --out DIR\n\n", in.rerun_prefix);
  std::size_t shown = 0;
  for (const auto& r : in.records) {
    if (r.result.outcome != trial_outcome::jammed || shown >= 3) continue;
    md << fmt::format("  e.g. the jam {}/{}/{} (xi = {}, {} discharged, arch of {}): `{} --trial {}`\n",
                      r.spec.condition_name, r.spec.xi_index, r.spec.trial, r.spec.xi, r.result.particles_discharged,
                      r.result.arch_size, in.rerun_prefix,
                      format_trial_ref(r.spec.condition_name, r.spec.xi_index, r.spec.trial));
    ++shown;
  }
}

}  // namespace

std::string report_preamble(const StudyReportInput& in) {
  std::ostringstream md;
  report_header(md, in);
  report_conditions(md, *in.study, describe_conditions(in, {}));
  return md.str();
}

std::vector<std::filesystem::path> write_study_outputs(const std::filesystem::path& dir, const StudyReportInput& in) {
  const StudyConfig& st = *in.study;
  std::vector<std::filesystem::path> written;
  const std::vector<JammingRow> table = jamming_table(in.records);
  write_jamming_csv(dir / "jamming.csv", table);
  written.push_back(dir / "jamming.csv");

  const std::vector<ConditionInfo> conds = describe_conditions(in, table);
  const std::vector<std::string> wet_models = wet_models_of(conds);
  write_jamming_plots(dir, st.title, conds, wet_models, written);

  std::ostringstream md;
  report_header(md, in);
  report_conditions(md, st, conds);
  report_jamming_table(md, st, table, wet_models);
  report_conclusions(md, conds);
  report_outputs(md, in);
  write_file_atomically(dir / "report.md", md.str());
  written.push_back(dir / "report.md");
  return written;
}

}  // namespace wetsilo
