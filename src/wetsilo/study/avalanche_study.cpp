#include "wetsilo/study/avalanche_study.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/core/cpu_time.hpp"
#include "wetsilo/core/text.hpp"
#include "wetsilo/files/avalanche_results.hpp"
#include "wetsilo/pictures/plot.hpp"
#include "wetsilo/study/avalanche_laws.hpp"
#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/silo_trial.hpp"

namespace wetsilo {

namespace {

/// The fields of an AvalancheTrial in wire order, one list for writing and reading.
template <class Trial, class Field>
void each_trial_field(Trial& t, Field&& field) {
  field(t.failed_unclogs);
  field(t.reinserted);
  field(t.unfinished_size);
  field(t.cpu_s);
}
template <class Record, class Field>
void each_record_field(Record& a, Field&& field) {
  field(a.index);
  field(a.size);
  field(a.mass);
  field(a.start);
  field(a.duration);
  field(a.time_to_clog);
  field(a.arch_size);
  field(a.arch_span);
  field(a.unclog_attempts);
  field(a.longest_pause);
}

constexpr std::string_view kPayloadTag = "wetsilo-avalanche-trial-2";  // 2: with longest_pause


/// The fields of an avalanche_trials.csv row after condition, xi, trial; n: its avalanche count.
bool parse_trial_fields(const std::vector<std::string_view>& f, AvalancheTrial& t, std::size_t& n) {
  if (f.size() != 6 || (f[1] != "count" && f[1] != "max_time")) return false;
  t.ended_by = std::string(f[1]);
  return parse_number(f[0], n) && parse_number(f[2], t.failed_unclogs) && parse_number(f[3], t.reinserted) &&
         parse_number(f[4], t.unfinished_size) && parse_number(f[5], t.cpu_s);
}

std::string trial_fields(const AvalancheTrial& t) {
  return fmt::format("{},{},{},{},{},{}", t.avalanches.size(), t.ended_by, t.failed_unclogs, t.reinserted,
                     t.unfinished_size, t.cpu_s);
}

}  // namespace

std::string encode_avalanche_trial(const AvalancheTrial& t) {
  BinaryWriter w;
  w.put_string(kPayloadTag);
  w.put<std::uint64_t>(t.avalanches.size());
  for (const auto& a : t.avalanches) each_record_field(a, [&](const auto& v) { w.put(v); });
  w.put_string(t.ended_by);
  each_trial_field(t, [&](const auto& v) { w.put(v); });
  return w.take();
}

std::optional<AvalancheTrial> decode_avalanche_trial(std::string_view bytes) {
  BinaryReader r(bytes);
  AvalancheTrial t;
  try {
    if (r.get_string() != kPayloadTag) return std::nullopt;
    const auto n = r.get<std::uint64_t>();
    if (n > bytes.size()) return std::nullopt;  // more records than bytes: not ours
    t.avalanches.resize(static_cast<std::size_t>(n));
    for (auto& a : t.avalanches) each_record_field(a, [&](auto& v) { r.get(v); });
    t.ended_by = r.get_string();
    each_trial_field(t, [&](auto& v) { r.get(v); });
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
  if (!r.at_end()) return std::nullopt;
  return t;
}

TrialFn make_avalanche_trial_fn(const StudyConfig& study) {
  return [&study](const TrialSpec& t) {
    const SiloSpec spec = trial_silo_spec(study, t.condition, t.xi, t.seed);
    const AvalancheSpec& a = study.conditions.at(t.condition).avalanche.value();
    const double cpu0 = thread_cpu_seconds();
    AvalancheResult out;
    const SiloResult res = run_avalanches(spec, a, {}, out);  // SimulationError -> outcome "error"
    AvalancheTrial at;
    at.avalanches = std::move(out.avalanches);
    at.ended_by = out.ended_by;
    at.failed_unclogs = out.failed_unclogs;
    at.reinserted = out.reinserted;
    at.unfinished_size = out.unfinished_size;
    at.cpu_s = thread_cpu_seconds() - cpu0;
    TrialResult r = trial_result_of(res, spec);
    r.payload = encode_avalanche_trial(at);
    return r;
  };
}

AvalancheTrialLog::AvalancheTrialLog(const std::filesystem::path& dir)
    : rows_(dir / rows_file, fmt::format("condition,xi,trial,{}", avalanche_fields_header),
            [](const std::vector<std::string_view>& f) { return avalanche_from_fields(f).has_value(); }, false),
      trials_(dir / trials_file, std::string(trials_header),
              [](const std::vector<std::string_view>& f) {
                AvalancheTrial t;
                std::size_t n = 0;
                return parse_trial_fields(f, t, n);
              },
              true) {}

void AvalancheTrialLog::append(const TrialSpec& spec, const AvalancheTrial& t) {
  std::vector<std::string> rows;
  for (const auto& a : t.avalanches) rows.push_back(avalanche_fields(a));
  rows_.append(spec, rows);
  trials_.append(spec, {trial_fields(t)});
}

namespace {

/// A trial's record and its avalanches' rows: the last run of rows with the
/// indices 0 .. n-1 that the trial's row announces (a trial redone after a
/// crash may have left an earlier, possibly partial, run of rows).
struct SavedTrial {
  AvalancheTrial trial;
  std::vector<std::string> rows;
};
std::optional<SavedTrial> saved_trial(const std::optional<std::vector<std::string>>& trial_rows,
                                      const std::optional<std::vector<std::string>>& rows) {
  if (!trial_rows || trial_rows->empty()) return std::nullopt;
  SavedTrial s;
  std::size_t n = 0;
  if (!parse_trial_fields(split_fields(trial_rows->back()), s.trial, n)) return std::nullopt;
  if (n == 0) return s;
  if (!rows || rows->size() < n) return std::nullopt;
  for (std::size_t start = rows->size() - n + 1; start-- > 0;) {
    std::vector<AvalancheRecord> block;
    for (std::size_t k = 0; k < n; ++k) {
      const auto a = avalanche_from_fields(split_fields((*rows)[start + k]));
      if (!a || a->index != k) break;
      block.push_back(*a);
    }
    if (block.size() != n) continue;
    s.trial.avalanches = std::move(block);
    s.rows.assign(rows->begin() + static_cast<std::ptrdiff_t>(start),
                  rows->begin() + static_cast<std::ptrdiff_t>(start + n));
    return s;
  }
  return std::nullopt;
}

}  // namespace

std::optional<AvalancheTrial> AvalancheTrialLog::find(const TrialSpec& spec) const {
  auto s = saved_trial(trials_.find(spec), rows_.find(spec));
  if (!s) return std::nullopt;
  return std::move(s->trial);
}

void AvalancheTrialLog::rewrite(const std::vector<TrialSpec>& specs) {
  for (const auto& spec : specs) {
    auto s = saved_trial(trials_.find(spec), rows_.find(spec));
    rows_.set(spec, s ? std::optional(std::move(s->rows)) : std::nullopt);
    if (!s) trials_.set(spec, std::nullopt);
  }
  rows_.rewrite(specs);
  trials_.rewrite(specs);
}

std::vector<AvalanchePoint> avalanche_points(const StudyConfig& study, const std::vector<TrialRecord>& records,
                                             const std::map<TrialKey, AvalancheTrial>& data) {
  std::vector<AvalanchePoint> points;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    const StudyCondition& cond = study.conditions[c];
    for (std::size_t x = 0; x < cond.xi.size(); ++x) {
      AvalanchePoint p;
      p.condition = c;
      p.condition_name = cond.name;
      p.xi = cond.xi[x];
      std::vector<double>& sizes = p.sizes;
      for (const auto& rec : records) {
        if (rec.spec.condition != c || rec.spec.xi_index != x) continue;
        const auto it = data.find(key_of(rec.spec));
        if (it == data.end()) continue;
        const AvalancheTrial& t = it->second;
        ++p.trials;
        p.recorded += t.avalanches.size();
        for (std::size_t k = 1; k < t.avalanches.size(); ++k) sizes.push_back(static_cast<double>(t.avalanches[k].size));
        p.failed_unclogs += t.failed_unclogs;
        p.trials_cut += t.ended_by == "max_time";
        p.unfinished_size += t.unfinished_size;
        p.cpu_s += t.cpu_s;
        if (!t.avalanches.empty())
          p.longest_pause = std::max(p.longest_pause.value_or(0.0), longest_pause(t.avalanches));
      }
      p.quiet_time = cond.spec.jam.quiet_time;
      p.stats = size_statistics(sizes, cond.avalanche ? cond.avalanche->fit_min_size : 0);
      if (p.stats.mean_size)
        p.mean_size_censored = *p.stats.mean_size + static_cast<double>(p.unfinished_size) / static_cast<double>(p.stats.used);
      if (p.stats.mean_size && p.stats.mean_size_stderr)
        p.clog_probability_stderr = *p.stats.mean_size_stderr / (*p.stats.mean_size * *p.stats.mean_size);
      points.push_back(std::move(p));
    }
  }
  return points;
}

namespace {
std::string opt_field(const std::optional<double>& v) { return v ? fmt::format("{}", *v) : ""; }
}  // namespace

std::string avalanche_points_csv(const std::vector<AvalanchePoint>& points) {
  std::string s =
      "condition,xi,trials,avalanches_recorded,avalanches_used,mean_size,mean_size_stderr,clog_probability,"
      "clog_probability_stderr,fit_min_size,fit_n,fit_rate,ks_statistic,ks_p_value,failed_unclogs,trials_cut,"
      "unfinished_size,mean_size_censored,cpu_s,cpu_s_per_avalanche,longest_pause_s,quiet_time_s\n";
  for (const auto& p : points) {
    const auto& f = p.stats.fit;
    s += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", p.condition_name, p.xi,
                     p.trials, p.recorded, p.stats.used, opt_field(p.stats.mean_size), opt_field(p.stats.mean_size_stderr),
                     opt_field(p.stats.clog_probability), opt_field(p.clog_probability_stderr),
                     f ? fmt::format("{}", f->min) : "", f ? fmt::format("{}", f->n) : "",
                     f ? fmt::format("{}", f->rate) : "", f ? fmt::format("{}", f->ks_statistic) : "",
                     f ? fmt::format("{}", f->ks_p_value) : "", p.failed_unclogs, p.trials_cut, p.unfinished_size,
                     opt_field(p.mean_size_censored), p.cpu_s,
                     p.recorded ? fmt::format("{}", p.cpu_s / static_cast<double>(p.recorded)) : "",
                     opt_field(p.longest_pause), p.quiet_time);
  }
  return s;
}

std::vector<const AvalanchePoint*> points_near_their_quiet_time(const std::vector<AvalanchePoint>& points) {
  std::vector<const AvalanchePoint*> near;
  for (const auto& p : points)
    if (p.longest_pause && *p.longest_pause > 0.5 * p.quiet_time) near.push_back(&p);
  return near;
}

std::optional<JammingComparison> compare_with_jamming(const AvalanchePoint& point, std::size_t particles,
                                                      const std::vector<JammingRow>& fresh) {
  if (!point.stats.clog_probability || !point.clog_probability_stderr) return std::nullopt;
  const auto it = std::find_if(fresh.begin(), fresh.end(), [&](const JammingRow& r) {
    return r.condition_name == point.condition_name && quantize_xi(r.xi) == quantize_xi(point.xi);
  });
  if (it == fresh.end() || it->n_trials == 0) return std::nullopt;
  JammingComparison c;
  c.condition_name = point.condition_name;
  c.xi = point.xi;
  c.particles = particles;
  c.fresh = *it;
  const double p = *point.stats.clog_probability, q = 1.0 - p, n = static_cast<double>(particles);
  c.j = 1.0 - std::pow(q, n);
  c.j_stderr = n * std::pow(q, n - 1.0) * *point.clog_probability_stderr;
  c.j_lo = std::max(0.0, c.j - wilson_z95 * c.j_stderr);
  c.j_hi = std::min(1.0, c.j + wilson_z95 * c.j_stderr);
  c.agree = c.j_lo <= it->wilson_hi && it->wilson_lo <= c.j_hi;
  return c;
}

namespace {

/// P(S >= s) at each distinct size s of the avalanches after each trial's first.
io::Series ccdf_series(std::vector<double> sizes) {
  io::Series s;
  std::sort(sizes.begin(), sizes.end());
  const double n = static_cast<double>(sizes.size());
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    if (i > 0 && sizes[i] == sizes[i - 1]) continue;
    s.x.push_back(sizes[i]);
    s.y.push_back(static_cast<double>(sizes.size() - i) / n);
  }
  s.markers = true;
  return s;
}

/// avalanches.png: one panel per condition (stacked), one curve per xi, and
/// the fitted exponential of each as a thin line.
bool write_distribution_plot(const std::filesystem::path& path, const StudyConfig& study,
                             const std::vector<AvalanchePoint>& points) {
  std::vector<io::Image> panels;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    std::vector<io::Series> series;
    std::size_t k = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto& p = points[i];
      if (p.condition != c) continue;
      const io::Rgb color = io::series_color(k++);
      if (p.sizes.empty()) continue;
      io::Series s = ccdf_series(p.sizes);
      s.label = fmt::format("xi = {} (n = {}, <s> = {:.4g})", p.xi, p.stats.used, *p.stats.mean_size);
      s.color = color;
      series.push_back(std::move(s));
      if (p.stats.fit) {
        const auto& f = *p.stats.fit;
        // P(S >= s) of the fit, scaled by the fraction of sizes >= its minimum.
        const double frac = static_cast<double>(f.n) / static_cast<double>(p.sizes.size());
        io::Series fit;
        fit.color = color;
        fit.line_width_pt = 0.6;
        const double hi = *std::max_element(p.sizes.begin(), p.sizes.end());
        for (int j = 0; j <= 50; ++j) {
          const double x = f.min + (hi - f.min) * j / 50.0;
          fit.x.push_back(x);
          fit.y.push_back(frac * std::exp(-f.rate * (x - f.min)));
        }
        series.push_back(std::move(fit));
      }
    }
    if (series.empty()) continue;
    io::PlotOptions o;
    o.height_px = 600;
    o.title = fmt::format("{}: avalanche sizes, {} (thin lines: the fitted exponentials)", study.title,
                          study.conditions[c].name);
    o.x_label = "avalanche size s (particles)";
    o.y_label = "P(S >= s)";
    o.log_y = true;
    o.x_min = 0.0;
    panels.push_back(io::render_plot_lines(series, o));
  }
  if (panels.empty()) return false;
  io::Image all;
  all.width = panels.front().width;
  for (const auto& p : panels) all.height += p.height;
  for (const auto& p : panels) all.bgra.insert(all.bgra.end(), p.bgra.begin(), p.bgra.end());
  io::write_png(all, path, io::PlotOptions{}.dpi);
  return true;
}

/// mean-avalanche.png: <s> +- SE vs xi, log y, one series per condition.
bool write_mean_plot(const std::filesystem::path& path, const StudyConfig& study,
                     const std::vector<AvalanchePoint>& points) {
  std::vector<io::ErrorBarSeries> series;
  double lo = 1e300, hi = -1e300;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    io::ErrorBarSeries s;
    s.label = study.conditions[c].name;
    s.color = io::series_color(c);
    for (const auto& p : points) {
      if (p.condition != c || !p.stats.mean_size) continue;
      const double m = *p.stats.mean_size, e = p.stats.mean_size_stderr.value_or(0.0);
      s.points.push_back({p.xi, m, m - e, m + e});
      lo = std::min(lo, p.xi);
      hi = std::max(hi, p.xi);
    }
    if (!s.points.empty()) series.push_back(std::move(s));
  }
  if (series.empty()) return false;
  io::ErrorBarOptions o;
  o.plot.title = study.title + ": mean avalanche size";
  o.plot.x_label = "xi = D / 2R_ave";
  o.plot.y_label = "<s> (particles; bars: standard error)";
  o.plot.log_y = true;
  o.plot.legend_position = io::LegendPosition::top_left;
  const double span = hi > lo ? hi - lo : 1.0;
  o.plot.x_min = lo - 0.08 * span;
  o.plot.x_max = hi + 0.08 * span;
  o.dodge = series.size() > 1 ? 0.012 * span : 0.0;
  io::plot_points_with_error_bars(series, o, path);
  return true;
}

std::string pm(const std::optional<double>& v, const std::optional<double>& e, const char* f = "{:.4g}") {
  if (!v) return "-";
  std::string s = fmt::format(fmt::runtime(f), *v);
  if (e) s += fmt::format(fmt::runtime(std::string(" ± ") + f), *e);
  return s;
}

std::string fmt_p_value(double p) { return p < 1e-4 ? "< 1e-4" : fmt::format("{:.3g}", p); }

void report_points(std::ostringstream& md, const StudyConfig& st, const std::vector<AvalanchePoint>& points,
                   bool distributions, bool means) {
  md << "\n## Avalanche sizes\n\n"
        "Per (condition, xi), pooled over the trials: the avalanches after each trial's first (which starts from "
        "the settled packing, not from a broken arch); <s> ± its standard error; p = 1/<s> ± SE<s>/<s>²; the "
        "maximum-likelihood exponential over the sizes >= fit_min_size with its Kolmogorov-Smirnov distance D and "
        "p-value (below 0.05: the sizes are not exponential; docs/avalanches.md §3); failed kicks; the trials "
        "avalanche.max_time cut, with the particles of their unfinished last avalanches and <s> counting those as "
        "censored sizes (sum of sizes and unfinished over the avalanches used: when it is well above <s>, the time "
        "limit cuts off large avalanches and <s> is biased low: raise avalanche.max_time); the CPU time of the "
        "trials and per avalanche recorded; the longest pause between two exits inside one avalanche (each "
        "trial's first included) beside jam.quiet_time: a clog is no exit for the quiet time, so a flowing "
        "avalanche must never pause that long, and a longest pause above half of it says the quiet time may be "
        "splitting avalanches (raise jam.quiet_time).\n\n";
  if (distributions) md << "![P(S >= s), one panel per condition](avalanches.png)\n\n";
  if (means) md << "![<s> vs xi](mean-avalanche.png)\n\n";
  md << "| condition | xi | D (mm) | trials | avalanches (used) | <s> | p = 1/<s> | fitted rate | KS D | KS p | failed "
        "kicks | cut (unfinished) | <s> censored | CPU s | CPU s / avalanche | longest pause (s) | quiet time (s) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : points) {
    const auto& f = p.stats.fit;
    md << fmt::format("| {} | {} | {:.3f} | {} | {} ({}) | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {:.0f} | {} "
                      "| {} | {} |\n",
                      p.condition_name, p.xi, outlet_width(st.conditions[p.condition], p.xi) * 1e3, p.trials,
                      p.recorded, p.stats.used, pm(p.stats.mean_size, p.stats.mean_size_stderr),
                      pm(p.stats.clog_probability, p.clog_probability_stderr, "{:.3g}"),
                      f ? fmt::format("{:.3g}", f->rate) : "-", f ? fmt::format("{:.3f}", f->ks_statistic) : "-",
                      f ? fmt_p_value(f->ks_p_value) : "-", p.failed_unclogs, p.trials_cut, p.unfinished_size,
                      pm(p.mean_size_censored, std::nullopt), p.cpu_s,
                      p.recorded ? fmt::format("{:.1f}", p.cpu_s / static_cast<double>(p.recorded)) : "-",
                      pm(p.longest_pause, std::nullopt, "{:.3g}"), p.quiet_time);
  }
  const auto near = points_near_their_quiet_time(points);
  if (!near.empty()) {
    std::string list;
    for (const AvalanchePoint* p : near)
      list += fmt::format("{}{} xi = {} (longest pause {:.3g} s, quiet time {} s)", list.empty() ? "" : "; ",
                          p->condition_name, p->xi, *p->longest_pause, p->quiet_time);
    md << fmt::format("\n**Warning**: the quiet time may split avalanches: an avalanche paused between two exits "
                      "for more than half of jam.quiet_time at {}. A pause of the quiet time with the pile still is "
                      "taken for a clog and cuts the avalanche in two (smaller sizes, a larger p): raise "
                      "jam.quiet_time and compare.\n",
                      list);
  }
}

/// Akaike's criterion of a fit of k constants: chi^2 + 2k (weighted), n ln(RSS/n) + 2k otherwise.
double aic(const LineFit& f, std::size_t k) {
  const double n = static_cast<double>(f.n);
  return (f.weighted ? f.chi2 : n * std::log(std::max(f.chi2, 1e-300) / n)) + 2.0 * static_cast<double>(k);
}

std::string residual_list(const std::vector<double>& xi, const LineFit& f) {
  std::string s;
  for (std::size_t i = 0; i < f.residuals.size() && i < xi.size(); ++i)
    s += fmt::format("{}xi = {}: {:+.3g}", s.empty() ? "" : ", ", xi[i], f.residuals[i]);
  return s;
}

std::string goodness(const LineFit& f, std::size_t k) {
  const std::size_t dof = f.n > k ? f.n - k : 0;
  if (!f.weighted) return fmt::format("sum of squares {:.4g} (unweighted: a point lacks a standard error)", f.chi2);
  if (dof == 0) return fmt::format("chi² = {:.3g} with no degree of freedom left ({} constants, {} points)", f.chi2, k, f.n);
  return fmt::format("chi² = {:.4g} for {} degrees of freedom (p = {})", f.chi2, dof,
                     fmt_p_value(chi2_p_value(f.chi2, dof)));
}

void report_laws(std::ostringstream& md, const StudyConfig& st, const std::vector<AvalanchePoint>& points) {
  md << "\n## <s> against xi: the two laws\n\n"
        "Both are fitted to y = ln<s> with the weights 1/σ², σ = SE<s>/<s> (docs/avalanches.md §7): "
        "Thomas & Durian (2015), 2D: ln<s> = a + b ξ², a weighted straight line in ξ²; Zuriguel et al. (2005): "
        "<s> = A (ξ_c − ξ)^(−γ), for each ξ_c > max ξ a weighted straight line in ln(ξ_c − ξ), ξ_c by a 1-D "
        "search of the χ². Residuals are in units of σ. The better law is the one with the lower Akaike "
        "criterion AIC = χ² + 2k (k = 2 and 3 constants), decided only when the power law has a degree of "
        "freedom left (four ξ or more).\n";
  for (std::size_t c = 0; c < st.conditions.size(); ++c) {
    std::vector<double> xi, mean, se;
    for (const auto& p : points)
      if (p.condition == c && p.stats.mean_size && *p.stats.mean_size > 0.0) {
        xi.push_back(p.xi);
        mean.push_back(*p.stats.mean_size);
        se.push_back(p.stats.mean_size_stderr.value_or(0.0));
      }
    md << fmt::format("\n### {}\n\n", st.conditions[c].name);
    const auto t = fit_xi_squared(xi, mean, se);
    const auto z = fit_power_law(xi, mean, se);
    if (t)
      md << fmt::format("- ln<s> = a + b ξ²: a = {:.4g} ± {:.2g}, b = {:.4g} ± {:.2g}; {}; AIC = {:.3g}; residuals "
                        "{}\n",
                        t->intercept, t->se_intercept, t->slope, t->se_slope, goodness(*t, 2), aic(*t, 2),
                        residual_list(xi, *t));
    else
      md << fmt::format("- ln<s> = a + b ξ²: not fitted ({} ξ with a mean size; it needs 2)\n", xi.size());
    if (z)
      md << fmt::format("- <s> = A (ξ_c − ξ)^(−γ): ξ_c = {:.4g}{}, γ = {:.4g} ± {:.2g} (at that ξ_c), A = {:.4g}; {}; "
                        "AIC = {:.3g}; residuals {}\n",
                        z->xi_c, z->at_bound ? " (at an end of the search: no divergence found)" : "", z->gamma,
                        z->line.se_slope, z->amplitude, goodness(z->line, 3), aic(z->line, 3),
                        residual_list(xi, z->line));
    else
      md << fmt::format("- <s> = A (ξ_c − ξ)^(−γ): not fitted ({} ξ with a mean size; it needs 3)\n", xi.size());
    if (t && z && xi.size() > 3) {
      const double d = aic(z->line, 3) - aic(*t, 2);
      md << fmt::format("- better: **{}** (AIC lower by {:.3g})\n", d < 0 ? "the power-law divergence" : "ln<s> linear in ξ²",
                        std::fabs(d));
    } else if (t && z) {
      md << "- better: **not decided**: with 3 ξ the power law has no degree of freedom left; the ξ² law's χ² above "
            "says whether a line in ξ² is enough. More ξ decide it.\n";
    }
  }
}

void report_jamming_comparison(std::ostringstream& md, const StudyConfig& st, const std::vector<AvalanchePoint>& points) {
  if (st.compare_jamming.empty()) return;
  const std::vector<JammingRow> fresh = read_jamming_csv(st.compare_jamming);
  md << fmt::format(
      "\n## J(N) from the avalanches against the fresh-sample P_J\n\n"
      "J(N) = 1 − (1 − p)^N, N = the condition's sample.count, with SE_J = N (1 − p)^(N−1) SE_p and its 95 % "
      "interval J ± 1.96 SE_J (cut to [0, 1]), beside P_J of the same condition name and ξ in `{}` with its 95 % "
      "Wilson interval. They agree when the two intervals overlap.\n\n"
      "| condition | xi | N | p | J(N) ± SE | J 95 % | P_J (fresh) | N_J / N | Wilson 95 % | agree |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n",
      st.compare_jamming);
  std::size_t shown = 0, agree = 0;
  for (const auto& p : points) {
    const auto c = compare_with_jamming(p, st.conditions[p.condition].spec.sample.count, fresh);
    if (!c) continue;
    ++shown;
    agree += c->agree;
    md << fmt::format("| {} | {} | {} | {:.3g} | {:.3f} ± {:.3f} | [{:.3f}, {:.3f}] | {:.3f} | {}/{} | [{:.3f}, {:.3f}] | "
                      "{} |\n",
                      c->condition_name, c->xi, c->particles, *p.stats.clog_probability, c->j, c->j_stderr, c->j_lo,
                      c->j_hi, c->fresh.p_jam, c->fresh.n_jammed, c->fresh.n_trials, c->fresh.wilson_lo,
                      c->fresh.wilson_hi, c->agree ? "yes" : "**no**");
  }
  if (shown == 0)
    md << "\nNo point of this study has both a p with an error and a row of the same condition name and ξ in that "
          "file.\n";
  else
    md << fmt::format("\nVerdict: **{}** ({} of {} points agree within their 95 % intervals).\n",
                      agree == shown ? "they agree" : agree == 0 ? "they disagree" : "they agree at some points only",
                      agree, shown);
}

void report_files(std::ostringstream& md, const StudyReportInput& in) {
  md << "\n## Outputs and re-running a trial\n\n"
        "- `avalanches.csv`: every avalanche of every trial (condition, xi, trial, then the columns of a run's "
        "avalanches.csv: index, size, size_kg, start_s, duration_s, time_to_clog_s, arch_size, arch_span_m, "
        "unclog_attempts, longest_pause_s); `avalanche_trials.csv`: per trial the avalanches recorded, what ended "
        "it, failed kicks, refills, the unfinished avalanche's size and the CPU s; `avalanche_points.csv`: the table above with every "
        "digit; `trials.csv`, `trial_details.csv` as in any study.\n"
        "- Any trial alone, with the same overrides and seed (its avalanches.csv has that trial's rows):\n\n"
     << fmt::format("      {} --trial CONDITION/XI_INDEX/TRIAL --out DIR\n", in.rerun_prefix);
}

}  // namespace

std::vector<std::filesystem::path> write_avalanche_study_outputs(const std::filesystem::path& dir,
                                                                 const StudyReportInput& in,
                                                                 const std::map<TrialKey, AvalancheTrial>& data) {
  const StudyConfig& st = *in.study;
  std::vector<std::filesystem::path> written;
  const std::vector<AvalanchePoint> points = avalanche_points(st, in.records, data);
  write_file_atomically(dir / "avalanche_points.csv", avalanche_points_csv(points));
  written.push_back(dir / "avalanche_points.csv");
  const bool distributions = write_distribution_plot(dir / "avalanches.png", st, points);
  if (distributions) written.push_back(dir / "avalanches.png");
  const bool means = write_mean_plot(dir / "mean-avalanche.png", st, points);
  if (means) written.push_back(dir / "mean-avalanche.png");

  std::ostringstream md;
  md << report_preamble(in);
  report_points(md, st, points, distributions, means);
  report_laws(md, st, points);
  report_jamming_comparison(md, st, points);
  report_files(md, in);
  write_file_atomically(dir / "report.md", md.str());
  written.push_back(dir / "report.md");
  return written;
}

}  // namespace wetsilo
