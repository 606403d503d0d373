// The avalanche run (docs/avalanches.md) on the small silo: the sizes account
// for every exit, the refill keeps the particle count, each avalanche's
// longest pause is that of its exit events and below the quiet time, a seed
// repeats its avalanches, summary.json agrees with avalanches.csv; the
// statistics against a sample of known rate; the [avalanche] config errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/cli.hpp"
#include "support/silo_fixture.hpp"
#include "wetsilo/config/avalanche_config.hpp"
#include "wetsilo/core/rng.hpp"
#include "wetsilo/files/avalanche_results.hpp"
#include "wetsilo/silo/avalanche.hpp"

namespace wetsilo {
namespace {

// Outlet of 3 diameters, where the small silo clogs within a few tens of
// particles; a short quiet time keeps each clog's detection cheap.
std::string avalanche_toml(int seed, const std::string& extra = "") {
  return testing::small_silo_toml(3.0, seed,
                                  "[jam]\nquiet_time = 0.15\n[avalanche]\ncount = 4\nmax_time = 3.0\n" + extra);
}

struct Parsed {
  SiloSpec spec;
  AvalancheSpec aval;
};

Parsed parse(const std::string& text) {
  ConfigReader r(parse_config_text(text, "test.toml"));
  Parsed p;
  p.spec = read_silo_spec(r);
  auto a = read_avalanche_spec(r, p.spec);
  if (!a) throw std::runtime_error("no [avalanche] table");
  p.aval = *a;
  r.finish();
  return p;
}

std::string config_error(const std::string& text) {
  try {
    parse(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<std::vector<std::string>> read_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    rows.push_back(f);
  }
  return rows;
}

TEST(AvalancheStats, MaximumLikelihoodRateOfAKnownExponential) {
  const double rate = 0.04, min = 3.0;
  Rng rng(17);
  std::vector<double> x;
  for (int i = 0; i < 20000; ++i) x.push_back(min - std::log(1.0 - rng.uniform()) / rate);
  for (int i = 0; i < 500; ++i) x.push_back(min * rng.uniform());  // below min: left out of the fit
  const auto f = fit_exponential(x, min);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->n, 20000u);
  // The MLE's standard error is rate / sqrt(n).
  EXPECT_NEAR(f->rate, rate, 4.0 * rate / std::sqrt(20000.0));
  EXPECT_GT(f->ks_p_value, 1e-3);  // the right law is not rejected
  // A uniform sample of the same mean is far from exponential.
  std::vector<double> u;
  for (int i = 0; i < 2000; ++i) u.push_back(min + rng.uniform(0.0, 2.0 / rate));
  const auto g = fit_exponential(u, min);
  ASSERT_TRUE(g.has_value());
  EXPECT_LT(g->ks_p_value, 1e-6);
}

TEST(AvalancheStats, KolmogorovTailAtItsTabulatedPoints) {
  // Large-n critical values of sqrt(n) D: 1.3581 at 5 %, 1.6276 at 1 %.
  const std::size_t n = 1000000;
  EXPECT_NEAR(kolmogorov_smirnov_p_value(1.3581 / std::sqrt(double(n)), n), 0.05, 1e-3);
  EXPECT_NEAR(kolmogorov_smirnov_p_value(1.6276 / std::sqrt(double(n)), n), 0.01, 2e-4);
  EXPECT_EQ(kolmogorov_smirnov_p_value(0.0, 10), 1.0);
}

TEST(AvalancheStats, FirstAvalancheLeftOut) {
  std::vector<AvalancheRecord> a(4);
  a[0].size = 1000;
  a[1].size = 2;
  a[2].size = 4;
  a[3].size = 9;
  const AvalancheStats s = avalanche_statistics(a, 0);
  EXPECT_EQ(s.count, 4u);
  EXPECT_EQ(s.used, 3u);
  EXPECT_DOUBLE_EQ(*s.mean_size, 5.0);
  EXPECT_DOUBLE_EQ(*s.clog_probability, 0.2);
  EXPECT_DOUBLE_EQ(*s.mean_size_stderr, std::sqrt((9.0 + 1.0 + 16.0) / 2.0 / 3.0));
}

TEST(Avalanche, SizesCountEveryExitAndRefillKeepsTheCount) {
  const Parsed p = parse(avalanche_toml(5));
  AvalancheResult out;
  const SiloResult res = run_avalanches(p.spec, p.aval, {}, out);
  ASSERT_GE(out.avalanches.size(), 3u) << "the small silo should clog often at xi = 3";
  std::size_t sum = out.unfinished_size;
  double mass = out.unfinished_mass;
  for (const AvalancheRecord& a : out.avalanches) {
    EXPECT_GT(a.size, 0u);
    EXPECT_GE(a.time_to_clog, a.duration + p.spec.jam.quiet_time - 1e-9);
    sum += a.size;
    mass += a.mass;
  }
  EXPECT_EQ(sum, res.exits.size());
  EXPECT_NEAR(mass, res.discharged_mass, 1e-12 * res.discharged_mass);
  EXPECT_EQ(out.reinserted, res.exits.size() + (p.aval.unclog == "remove_lowest" ? out.avalanches.size() : 0));
  EXPECT_EQ(out.particles_min, p.spec.sample.count);
  EXPECT_EQ(out.particles_max, p.spec.sample.count);
  // The avalanches follow each other: each starts when the one before
  // clogged, or later when breaks failed (one quiet time at least each).
  std::size_t failed = 0;
  for (std::size_t k = 1; k < out.avalanches.size(); ++k) {
    const AvalancheRecord &a = out.avalanches[k], &b = out.avalanches[k - 1];
    ASSERT_GE(a.unclog_attempts, 1u);
    failed += a.unclog_attempts - 1;
    if (a.unclog_attempts == 1)
      EXPECT_DOUBLE_EQ(a.start, b.start + b.time_to_clog);
    else
      EXPECT_GE(a.start, b.start + b.time_to_clog + static_cast<double>(a.unclog_attempts - 1) * p.spec.jam.quiet_time);
  }
  EXPECT_LE(failed, out.failed_unclogs);
}

// The longest pause of each avalanche, recomputed from the exit events the
// run's on_exits sees (one call per removal step that removed something):
// the largest gap between consecutive events of the same avalanche, neither
// the wait from its start (the gate opening or a break) to its first exit nor
// anything across a clog or a failed break counted. It is within the
// avalanche's duration, and in this run below the quiet time: a pause that long
// with the pile still is a clog. (Not a law: the clog also needs the kinetic
// energy below jam.ke_per_particle, so a pause while the pile still moves may
// outlast the quiet time; the study CLI test's silo has one. Should this run
// show one, the quiet time of avalanche_toml is too short for it.)
TEST(Avalanche, LongestPauseIsTheLargestGapBetweenItsExitEvents) {
  const Parsed p = parse(avalanche_toml(5));
  std::vector<double> events;               // the exit events since the last recorded avalanche
  std::vector<std::vector<double>> per;     // those of each recorded avalanche
  std::vector<std::size_t> exits_per_event;
  SiloCallbacks cb;
  cb.on_exits = [&](Simulation& sim, const std::vector<std::pair<ParticleId, double>>& e) {
    ASSERT_FALSE(e.empty());
    events.push_back(sim.time());
    exits_per_event.push_back(e.size());
  };
  AvalancheResult out;
  const SiloResult res = run_avalanches(p.spec, p.aval, cb, out, [&](const AvalancheRecord&) {
    per.push_back(events);
    events.clear();
  });
  ASSERT_GE(out.avalanches.size(), 3u) << "the small silo should clog often at xi = 3";
  ASSERT_EQ(per.size(), out.avalanches.size());
  std::size_t exits = 0;
  for (std::size_t n : exits_per_event) exits += n;
  EXPECT_EQ(exits, res.exits.size()) << "on_exits missed exit events";
  EXPECT_EQ(out.quiet_time, p.spec.jam.quiet_time);
  std::size_t with_pause = 0;
  for (std::size_t k = 0; k < out.avalanches.size(); ++k) {
    const AvalancheRecord& a = out.avalanches[k];
    const std::vector<double>& ev = per[k];
    ASSERT_FALSE(ev.empty()) << "avalanche " << k << " recorded without an exit event";
    double gap = 0.0;
    for (std::size_t i = 1; i < ev.size(); ++i) gap = std::max(gap, ev[i] - ev[i - 1]);
    EXPECT_EQ(a.longest_pause, gap) << "avalanche " << k;
    EXPECT_GE(a.longest_pause, 0.0) << "avalanche " << k;
    EXPECT_LT(a.longest_pause, p.spec.jam.quiet_time) << "avalanche " << k << ": a pause that long is a clog";
    EXPECT_LE(a.longest_pause, a.duration) << "avalanche " << k;
    // From the first exit event to the last, never more than the duration (start to the last exit).
    EXPECT_LE(ev.back() - ev.front(), a.duration + 1e-12) << "avalanche " << k;
    if (ev.size() == 1) {
      EXPECT_EQ(a.longest_pause, 0.0) << "avalanche " << k << ": one exit event, no pause";
    }
    if (a.size >= 2 && ev.size() >= 2) {
      ++with_pause;
      EXPECT_GT(a.longest_pause, 0.0) << "avalanche " << k << ": exits at " << ev.size() << " removal steps";
    }
  }
  EXPECT_GT(with_pause, 0u) << "no avalanche with exits at two removal steps: the test says nothing";
}

TEST(Avalanche, RemoveLowestBreaksClogsToo) {
  const Parsed p = parse(avalanche_toml(5, "unclog = \"remove_lowest\"\n"));
  AvalancheResult out;
  const SiloResult res = run_avalanches(p.spec, p.aval, {}, out);
  ASSERT_GE(out.avalanches.size(), 2u);
  std::size_t sum = out.unfinished_size;
  for (const AvalancheRecord& a : out.avalanches) sum += a.size;
  EXPECT_EQ(sum, res.exits.size());
  EXPECT_EQ(out.particles_min, p.spec.sample.count);
  EXPECT_EQ(out.particles_max, p.spec.sample.count);
}

// A kick too weak to break any arch (10^-6 m/s): the first clog ends the
// first avalanche, and each break after it fails, one every quiet time, until
// avalanche.max_time; no avalanche of size 0 is recorded, and nothing leaves
// after the first clog.
TEST(Avalanche, AFailedKickIsCountedAndStartsNoAvalanche) {
  const Parsed p = parse(avalanche_toml(5, "kick_speed = 1e-6\n"));
  AvalancheResult out;
  const SiloResult res = run_avalanches(p.spec, p.aval, {}, out);
  ASSERT_EQ(out.avalanches.size(), 1u) << "a kick of 1e-6 m/s broke an arch";
  const AvalancheRecord& first = out.avalanches[0];
  EXPECT_EQ(out.ended_by, "max_time");
  EXPECT_EQ(out.unfinished_size, 0u);
  EXPECT_EQ(first.size, res.exits.size());
  EXPECT_EQ(first.unclog_attempts, 0u);  // it started at the gate opening, not at a break
  // The breaks: the first at the first clog, then one each quiet time.
  const double clogged_for = p.aval.max_time - (first.start + first.time_to_clog);
  const double breaks = clogged_for / p.spec.jam.quiet_time;
  ASSERT_GT(breaks, 3.0);
  EXPECT_GE(static_cast<double>(out.failed_unclogs), std::floor(breaks) - 2.0);
  EXPECT_LE(static_cast<double>(out.failed_unclogs), std::floor(breaks));
  EXPECT_EQ(out.particles_min, p.spec.sample.count);
  EXPECT_EQ(out.particles_max, p.spec.sample.count);
}

TEST(Avalanche, SameSeedSameAvalanchesAndSummaryAgreesWithTheCsv) {
  const auto dir = testing::fresh_dir("avalanche_cli");
  testing::write_text(dir / "a.toml", avalanche_toml(7, "") + "[output]\nplots = false\nframes = false\n");
  const auto cli = testing::run_cli("run " + (dir / "a.toml").string() + " --out " + (dir / "out").string() +
                                    " --quiet");
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  const std::string csv = testing::read_text(dir / "out" / "avalanches.csv");
  // The same seed in this process gives the same file.
  const Parsed p = parse(avalanche_toml(7));
  AvalancheResult out;
  run_avalanches(p.spec, p.aval, {}, out);
  EXPECT_EQ(avalanches_csv(out), csv);

  ASSERT_EQ(csv.substr(0, csv.find('\n')),
            "index,size,size_kg,start_s,duration_s,time_to_clog_s,arch_size,arch_span_m,unclog_attempts,"
            "longest_pause_s");
  const auto rows = read_csv(csv);
  ASSERT_GE(rows.size(), 3u);
  std::vector<double> s;
  for (std::size_t k = 1; k < rows.size(); ++k) s.push_back(std::stod(rows[k][1]));
  const double n = static_cast<double>(s.size());
  double mean = 0.0;
  for (double v : s) mean += v / n;
  double ss = 0.0;
  for (double v : s) ss += (v - mean) * (v - mean);
  const nlohmann::json j = nlohmann::json::parse(testing::read_text(dir / "out" / "summary.json"))["avalanches"];
  EXPECT_EQ(j["count"].get<std::size_t>(), rows.size());
  EXPECT_EQ(j["used_in_statistics"].get<std::size_t>(), s.size());
  EXPECT_NEAR(j["mean_size"].get<double>(), mean, 1e-12 * mean);
  EXPECT_NEAR(j["mean_size_stderr"].get<double>(), std::sqrt(ss / (n - 1.0) / n), 1e-9 * mean);
  EXPECT_NEAR(j["clog_probability"].get<double>(), 1.0 / mean, 1e-12 / mean);
  // The longest pause over every avalanche (the first included), beside the quiet time.
  double longest = 0.0;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 10u);
    longest = std::max(longest, std::stod(r[9]));
  }
  EXPECT_GT(longest, 0.0);
  EXPECT_EQ(j["longest_pause_s"].get<double>(), longest);
  EXPECT_EQ(j["quiet_time_s"].get<double>(), p.spec.jam.quiet_time);
  EXPECT_LT(longest, p.spec.jam.quiet_time);
  if (std::any_of(s.begin(), s.end(), [&](double v) { return v != s.front(); }) || s.front() > 0.0) {
    // The exponential over s >= 0: rate 1/<s>, KS distance recomputed from the sorted sizes.
    ASSERT_TRUE(j["exponential_fit"].is_object());
    const double rate = j["exponential_fit"]["rate"].get<double>();
    EXPECT_NEAR(rate, 1.0 / mean, 1e-12 / mean);
    std::sort(s.begin(), s.end());
    double d = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double F = 1.0 - std::exp(-rate * s[i]);
      const double di = static_cast<double>(i);
      d = std::max({d, (di + 1.0) / n - F, F - di / n});
    }
    EXPECT_NEAR(j["exponential_fit"]["ks_statistic"].get<double>(), d, 1e-12);
    EXPECT_GE(j["exponential_fit"]["ks_p_value"].get<double>(), 0.0);
    EXPECT_LE(j["exponential_fit"]["ks_p_value"].get<double>(), 1.0);
  }
}

TEST(Avalanche, ConfigErrors) {
  const std::string base = testing::small_silo_toml(3.0, 1);
  EXPECT_EQ(config_error(base + "[avalanche]\ncount = 0\n"),
            "config error: avalanche.count = 0: expected an integer: a value in [1, 1000000]");
  EXPECT_EQ(config_error(base + "[avalanche]\nunclog = \"blow\"\n"),
            "config error: avalanche.unclog = \"blow\": expected one of \"kick\" | \"remove_lowest\"");
  EXPECT_EQ(config_error(base + "[avalanche]\nkick_speed = 0.0\n"),
            "config error: avalanche.kick_speed = 0.0: expected a value in (0, 10] (m/s)");
  EXPECT_EQ(config_error(base + "[avalanche]\nkick_radius = 0.5\n"),
            "config error: avalanche.kick_radius = 0.5: expected a value in [0, 0.025] (m from an arch "
            "particle's centre)");
  EXPECT_EQ(config_error(base + "[avalanche]\nunclog = \"remove_lowest\"\nkick_speed = 0.5\n"),
            "config error: avalanche.kick_speed is set but avalanche.unclog = \"remove_lowest\" does not use it "
            "(only avalanche.unclog = \"kick\")");
  EXPECT_EQ(config_error(base + "[discharge]\nmax_time = 5.0\n[avalanche]\n"),
            "config error: discharge.max_time = 5: expected no value with [avalanche] (the run lasts "
            "avalanche.max_time)");
  EXPECT_EQ(config_error(base + "[jam]\nquiet_time = 0.5\n[avalanche]\nmax_time = 0.4\n"),
            "config error: avalanche.max_time = 0.4: expected a value > jam.quiet_time = 0.5 s (a clog is seen "
            "only after it)");
  EXPECT_EQ(config_error(base + "[avalanche]\ncuont = 3\n"),
            "config error: unknown key 'avalanche.cuont' = 3 (did you mean 'avalanche.count'?)");
  // A valid table: the run's length is avalanche.max_time.
  const Parsed p = parse(base + "[avalanche]\nmax_time = 7.5\n");
  EXPECT_EQ(p.spec.discharge.max_time, 7.5);
  EXPECT_EQ(p.aval.unclog, "kick");
  EXPECT_EQ(p.aval.kick_radius, 4.0 * p.spec.sample.radius_max);
}

TEST(Avalanche, NoCheckpointsForAnAvalancheRun) {
  const auto dir = testing::fresh_dir("avalanche_ckpt");
  testing::write_text(dir / "a.toml", avalanche_toml(7));
  const auto cli = testing::run_cli("run " + (dir / "a.toml").string() + " --out " + (dir / "out").string() +
                                    " --quiet --checkpoint-every 0.1");
  EXPECT_EQ(cli.exit_code, 2) << cli.output;
  EXPECT_NE(cli.output.find("[avalanche] cannot be run with --checkpoint-every or --resume"), std::string::npos) << cli.output;
}

}  // namespace
}  // namespace wetsilo
