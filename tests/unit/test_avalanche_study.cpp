// The pieces of an avalanche study (docs/avalanches.md §7): the two laws of
// <s>(xi) recover the constants of exact synthetic data, the chi^2 p-value at
// tabulated points, J(N) and its error beside a P_J, the payload and its MPI
// wire form, the avalanche logs after a crash, and the exact messages of
// bad avalanche-study keys.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "support/cli.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/study/avalanche_laws.hpp"
#include "wetsilo/study/avalanche_study.hpp"
#include "wetsilo/study/mpi_runner.hpp"
#include "wetsilo/study/study_config.hpp"

namespace wetsilo {
namespace {

TEST(AvalancheLaws, XiSquaredLawRecoversItsConstants) {
  const double a = -1.5, b = 0.6;
  const std::vector<double> xi{2.5, 3.0, 3.5, 4.0};
  std::vector<double> mean, se;
  for (double x : xi) {
    mean.push_back(std::exp(a + b * x * x));
    se.push_back(0.1 * mean.back());  // sigma of ln<s> = 0.1
  }
  const auto f = fit_xi_squared(xi, mean, se);
  ASSERT_TRUE(f.has_value());
  EXPECT_TRUE(f->weighted);
  EXPECT_NEAR(f->intercept, a, 1e-12);
  EXPECT_NEAR(f->slope, b, 1e-12);
  EXPECT_LT(f->chi2, 1e-20);
  // Equal weights 1/0.1^2: Var(b) = 0.01 / sum (x^2 - mean x^2)^2.
  double m = 0.0, ss = 0.0;
  for (double x : xi) m += x * x / 4.0;
  for (double x : xi) ss += (x * x - m) * (x * x - m);
  EXPECT_NEAR(f->se_slope, std::sqrt(0.01 / ss), 1e-12);
  // One point moved up by 2 sigma: a residual of about that, a chi^2 > 0.
  mean[1] *= std::exp(0.2);
  const auto g = fit_xi_squared(xi, mean, se);
  ASSERT_TRUE(g.has_value());
  EXPECT_GT(g->chi2, 1.0);
  EXPECT_GT(g->residuals[1], 1.0);
  EXPECT_FALSE(fit_xi_squared({3.0}, {10.0}, {1.0}).has_value());
}

TEST(AvalancheLaws, PowerLawDivergenceRecoversItsConstants) {
  const double A = 2.0, gamma = 1.7, xi_c = 4.8;
  const std::vector<double> xi{3.0, 3.5, 4.0, 4.4};
  std::vector<double> mean, se;
  for (double x : xi) {
    mean.push_back(A * std::pow(xi_c - x, -gamma));
    se.push_back(0.05 * mean.back());
  }
  const auto f = fit_power_law(xi, mean, se);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->xi_c, xi_c, 1e-6);
  EXPECT_NEAR(f->gamma, gamma, 1e-5);
  EXPECT_NEAR(f->amplitude, A, 1e-5);
  EXPECT_FALSE(f->at_bound);
  EXPECT_LT(f->line.chi2, 1e-8);
  // Data of the xi^2 law have no divergence near the xi: the power law fits them worse.
  std::vector<double> gauss;
  for (double x : xi) gauss.push_back(std::exp(-1.0 + 0.5 * x * x));
  const auto t = fit_xi_squared(xi, gauss, se);
  const auto z = fit_power_law(xi, gauss, se);
  ASSERT_TRUE(t && z);
  EXPECT_LT(t->chi2, 1e-20);
  EXPECT_GT(z->line.chi2, 1e-6);
  EXPECT_FALSE(fit_power_law({3.0, 3.5}, {10.0, 20.0}, {1.0, 2.0}).has_value());
}

TEST(AvalancheLaws, ChiSquaredPValueAtTabulatedPoints) {
  // 5 % critical values of chi^2: 3.841 (1 dof), 5.991 (2), 18.307 (10); 1 %: 6.635 (1).
  EXPECT_NEAR(chi2_p_value(3.841459, 1), 0.05, 1e-6);
  EXPECT_NEAR(chi2_p_value(5.991465, 2), 0.05, 1e-6);
  EXPECT_NEAR(chi2_p_value(18.30704, 10), 0.05, 1e-6);
  EXPECT_NEAR(chi2_p_value(6.634897, 1), 0.01, 1e-6);
  EXPECT_EQ(chi2_p_value(0.0, 3), 1.0);
  EXPECT_EQ(chi2_p_value(5.0, 0), 1.0);
}

TEST(AvalancheStudy, JOfNWithItsErrorBesideAFreshSampleP) {
  AvalanchePoint p;
  p.condition_name = "mono-dry";
  p.xi = 3.5;
  p.stats.mean_size = 1000.0;
  p.stats.clog_probability = 0.001;
  p.clog_probability_stderr = 0.0001;
  JammingRow fresh;
  fresh.condition_name = "mono-dry";
  fresh.xi = 3.5;
  fresh.n_trials = 100;
  fresh.n_jammed = 63;
  fresh.p_jam = 0.63;
  fresh.wilson_lo = 0.53;
  fresh.wilson_hi = 0.72;
  JammingRow other = fresh;
  other.xi = 4.0;
  const auto c = compare_with_jamming(p, 1000, {other, fresh});
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->j, 1.0 - std::pow(0.999, 1000.0), 1e-15);
  EXPECT_NEAR(c->j_stderr, 1000.0 * std::pow(0.999, 999.0) * 0.0001, 1e-15);
  EXPECT_NEAR(c->j_lo, c->j - 1.959963984540054 * c->j_stderr, 1e-15);
  EXPECT_TRUE(c->agree);
  fresh.wilson_lo = 0.75;  // above J's interval [0.56, 0.70]
  fresh.wilson_hi = 0.85;
  EXPECT_FALSE(compare_with_jamming(p, 1000, {fresh})->agree);
  EXPECT_FALSE(compare_with_jamming(p, 1000, {other}).has_value());  // no row of that xi
}

AvalancheTrial sample_trial() {
  AvalancheTrial t;
  for (std::size_t k = 0; k < 3; ++k) {
    AvalancheRecord a;
    a.index = k;
    a.size = 10 * k + 3;
    a.mass = 0.1 * static_cast<double>(k) + 1.0 / 3.0;
    a.start = 0.7 * static_cast<double>(k);
    a.duration = 0.1;
    a.time_to_clog = 0.3;
    a.arch_size = 4;
    a.arch_span = 0.00712345678901;
    a.unclog_attempts = k ? 1 : 0;
    a.longest_pause = k ? 0.1 / 7.0 * static_cast<double>(k) : 0.0;  // 17 significant digits to carry
    t.avalanches.push_back(a);
  }
  t.ended_by = "count";
  t.failed_unclogs = 2;
  t.reinserted = 33;
  t.unfinished_size = 0;
  t.cpu_s = 1.25;
  return t;
}

void expect_same(const AvalancheTrial& a, const AvalancheTrial& b) {
  ASSERT_EQ(a.avalanches.size(), b.avalanches.size());
  for (std::size_t k = 0; k < a.avalanches.size(); ++k) {
    EXPECT_EQ(a.avalanches[k].index, b.avalanches[k].index);
    EXPECT_EQ(a.avalanches[k].size, b.avalanches[k].size);
    EXPECT_EQ(a.avalanches[k].mass, b.avalanches[k].mass);
    EXPECT_EQ(a.avalanches[k].start, b.avalanches[k].start);
    EXPECT_EQ(a.avalanches[k].arch_span, b.avalanches[k].arch_span);
    EXPECT_EQ(a.avalanches[k].unclog_attempts, b.avalanches[k].unclog_attempts);
    EXPECT_EQ(a.avalanches[k].longest_pause, b.avalanches[k].longest_pause) << k;  // bit for bit
  }
  EXPECT_EQ(a.ended_by, b.ended_by);
  EXPECT_EQ(a.failed_unclogs, b.failed_unclogs);
  EXPECT_EQ(a.reinserted, b.reinserted);
  EXPECT_EQ(a.cpu_s, b.cpu_s);
}

TEST(AvalancheStudy, PayloadTravelsWholeThroughTheMpiWireForm) {
  const AvalancheTrial t = sample_trial();
  ASSERT_EQ(t.avalanches[2].longest_pause, 0.2 / 7.0);
  TrialResult r;
  r.outcome = trial_outcome::jammed;
  r.payload = encode_avalanche_trial(t);
  const auto back = decode_trial_result(encode_trial_result(5, r));
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->second.payload, r.payload);
  const auto d = decode_avalanche_trial(back->second.payload);
  ASSERT_TRUE(d.has_value());
  expect_same(*d, t);
  EXPECT_FALSE(decode_avalanche_trial(r.payload.substr(0, r.payload.size() - 1)).has_value());
  EXPECT_FALSE(decode_avalanche_trial(r.payload + "x").has_value());
  EXPECT_FALSE(decode_avalanche_trial("").has_value());
}

// avalanche_points.csv ends with the longest pause (empty without an
// avalanche) and the quiet time; the report warns for the points whose longest
// pause is above half their quiet time, and only for those.
TEST(AvalancheStudy, PointsShowTheLongestPauseBesideTheQuietTime) {
  std::vector<AvalanchePoint> points(3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    points[i].condition_name = "dry";
    points[i].xi = 2.0 + 0.5 * static_cast<double>(i);
    points[i].quiet_time = 0.1;
  }
  points[0].recorded = 4;
  points[0].longest_pause = 0.05;  // half: not above it
  points[1].recorded = 3;
  points[1].longest_pause = 0.1 / 7.0 * 4.0;  // 0.0571...: above half
  const std::string csv = avalanche_points_csv(points);
  const auto lines = testing::split(csv, '\n');
  ASSERT_EQ(lines.size(), 4u) << csv;
  const std::string tail = ",cpu_s,cpu_s_per_avalanche,longest_pause_s,quiet_time_s";
  ASSERT_EQ(lines[0].substr(lines[0].size() - tail.size()), tail);
  const auto last_two = [](const std::string& line) {
    const auto f = testing::split(line + ",", ',');
    return std::make_pair(f[f.size() - 2], f[f.size() - 1]);
  };
  EXPECT_EQ(last_two(lines[1]), std::make_pair(std::string("0.05"), std::string("0.1")));
  EXPECT_EQ(std::stod(last_two(lines[2]).first), 0.1 / 7.0 * 4.0);  // shortest round trip: every bit
  EXPECT_EQ(last_two(lines[3]), std::make_pair(std::string(""), std::string("0.1")));
  const auto near = points_near_their_quiet_time(points);
  ASSERT_EQ(near.size(), 1u);
  EXPECT_EQ(near[0], &points[1]);
}

TEST(AvalancheStudy, LogKeepsTheLastWholeRunOfATrialsRows) {
  const auto dir = testing::fresh_dir("avalanche_log");
  const TrialSpec spec{0, "dry", 0, 2.5, 1, 99};
  const TrialSpec other{0, "dry", 0, 2.5, 2, 98};
  const AvalancheTrial t = sample_trial();
  {
    AvalancheTrialLog log(dir);
    log.append(spec, t);
    EXPECT_FALSE(log.find(other).has_value());
  }
  // A rerun of the trial that crashed after two of its rows, and a trial
  // whose rows were written but not its trial row, then a torn line.
  std::string rows = testing::read_text(dir / "avalanches.csv");
  const auto lines = [&](std::size_t n) {
    std::string out;
    std::size_t pos = rows.find('\n') + 1;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t nl = rows.find('\n', pos);
      out += rows.substr(pos, nl + 1 - pos);
      pos = nl + 1;
    }
    return out;
  };
  std::string other_rows = lines(3);
  for (std::size_t p = 0; (p = other_rows.find("dry,2.5,1,", p)) != std::string::npos;) other_rows.replace(p, 10, "dry,2.5,2,");
  testing::write_text(dir / "avalanches.csv", rows + lines(2) + other_rows + "dry,2.5,1,0,3,0.3");
  {
    AvalancheTrialLog log(dir);
    const auto f = log.find(spec);
    ASSERT_TRUE(f.has_value());
    expect_same(*f, t);
    EXPECT_FALSE(log.find(other).has_value()) << "rows without their trial row are not a saved trial";
    log.rewrite({spec, other});
  }
  EXPECT_EQ(testing::read_text(dir / "avalanches.csv"), rows);
  // A trial row whose rows are missing is not a saved trial.
  const std::string header = rows.substr(0, rows.find('\n') + 1);
  testing::write_text(dir / "avalanches.csv", header + lines(2));
  AvalancheTrialLog log(dir);
  EXPECT_FALSE(log.find(spec).has_value());
}

constexpr const char* kBase = R"(seed = 4
[silo]
height = 0.1
width = 0.03
[sample]
count = 60
radius_min = 0.001
[jam]
quiet_time = 0.1
[study]
trials = 2
xi = [2.0, 2.5]
)";

std::string study_error(const std::string& text) {
  try {
    (void)read_study_config(toml::parse(text), "s.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(AvalancheStudy, ExactMessagesForBadAvalancheStudyKeys) {
  const std::string dry = "[[study.conditions]]\nname = \"dry\"\nset = { }\n";
  const std::string with_table = std::string(kBase) + "[avalanche]\ncount = 5\nmax_time = 2.0\n";
  // A valid avalanche study.
  const StudyConfig ok = read_study_config(toml::parse(with_table + dry), "s.toml");
  EXPECT_TRUE(ok.avalanches);
  ASSERT_TRUE(ok.conditions[0].avalanche.has_value());
  EXPECT_EQ(ok.conditions[0].avalanche->count, 5U);
  EXPECT_EQ(ok.conditions[0].spec.discharge.max_time, 2.0);

  EXPECT_EQ(study_error(std::string(kBase) + "[avalanche]\ncount = 0\n" + dry),
            "condition \"dry\" at xi = 2: config error: avalanche.count = 0: expected an integer: a value in "
            "[1, 1000000]");
  EXPECT_EQ(study_error(std::string(kBase) + "[discharge]\nmax_time = 3.0\n[avalanche]\n" + dry),
            "condition \"dry\" at xi = 2: config error: discharge.max_time = 3: expected no value with [avalanche] "
            "(the run lasts avalanche.max_time)");
  EXPECT_EQ(study_error(std::string(kBase) + dry +
                        "[[study.conditions]]\nname = \"kicked\"\nset = { \"avalanche.count\" = 5 }\n"),
            "config error: condition \"kicked\" has an [avalanche] table and condition \"dry\" has none: a study runs "
            "avalanche trials for every condition or for none (put [avalanche] in the base config)");
  EXPECT_EQ(study_error(std::string(kBase) + "compare_jamming = \"j.csv\"\n" + dry),
            "config error: study.compare_jamming = \"j.csv\": expected no value in a jamming study (it sets an "
            "avalanche study's J(N) beside a jamming study's P_J; this study has no [avalanche] table)");
  const std::string missing = (testing::fresh_dir("avalanche_keys") / "none.csv").string();
  const std::string cfg = std::string(kBase) + "compare_jamming = \"" + missing + "\"\n[avalanche]\ncount = 5\n" + dry;
  EXPECT_EQ(study_error(cfg), "config error: study.compare_jamming = \"" + missing +
                                  "\": expected the jamming.csv of a wetsilo study (cannot read '" + missing +
                                  "': No such file or directory)");
  const std::string bad = (testing::fresh_dir("avalanche_keys2") / "trials.csv").string();
  testing::write_text(bad, "condition,xi,trial\n");
  EXPECT_EQ(study_error(std::string(kBase) + "compare_jamming = \"" + bad + "\"\n[avalanche]\ncount = 5\n" + dry),
            "config error: study.compare_jamming = \"" + bad + "\": expected the jamming.csv of a wetsilo study ('" +
                bad +
                "' does not begin with the header "
                "condition,xi,n_trials,n_jammed,p_jam,wilson_lo,wilson_hi,n_timeout,n_error)");
}

}  // namespace
}  // namespace wetsilo
