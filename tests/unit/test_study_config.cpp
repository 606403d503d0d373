// The study config (conditions, axes, xi -> outlet width), a trial's spec as
// the condition's spec with its outlet and seed, trial references, the seeds a
// trial's config carries, the details log, and the report's
// Cochran-Mantel-Haenszel comparison.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <tuple>
#include <string>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/study/study_config.hpp"
#include "wetsilo/study/study_report.hpp"
#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/silo_trial.hpp"

namespace wetsilo {
namespace {

toml::table parse(const std::string& text) { return toml::parse(text); }

constexpr const char* kBase = R"(seed = 42
[sample]
count = 50
radius_min = 0.001
[study]
trials = 3
xi = [3.0, 4.5]
)";

/// kBase with two conditions: "mono" (no overrides, the study's xi) and
/// `name` with the overrides `set` at its own `xi`.
StudyConfig mono_and(const std::string& name, const std::string& set, const std::string& xi) {
  return read_study_config(parse(std::string(kBase) + "[[study.conditions]]\nname = \"mono\"\nset = { }\n" +
                                 "[[study.conditions]]\nname = \"" + name + "\"\nset = " + set + "\nxi = " + xi +
                                 "\n"),
                           "s.toml");
}

TEST(StudyConfig, ConditionsResolveOutletWidthFromXiAndMeanRadius) {
  const StudyConfig st = mono_and("poly-wet",
                                  R"({ sample = { radius_min = 0.0008, radius_max = 0.00125 }, "contact.model" = )"
                                  R"("bridge_linear", "contact.max_bridge_force" = 1.0, "contact.rupture_distance" = 2e-5 })",
                                  "[5.0]");
  ASSERT_EQ(st.conditions.size(), 2U);
  EXPECT_EQ(st.trials, 3U);
  EXPECT_EQ(st.base_seed, 42U);
  EXPECT_DOUBLE_EQ(st.conditions[0].mean_radius, 1.0e-3);
  EXPECT_DOUBLE_EQ(st.conditions[1].mean_radius, 1.025e-3);  // the range's mean, not the paper's 1.00 mm
  EXPECT_EQ(st.conditions[0].xi, (std::vector<double>{3.0, 4.5}));
  EXPECT_EQ(st.conditions[1].xi, (std::vector<double>{5.0}));
  const SiloSpec s = trial_silo_spec(st, 1, 5.0, 1234);
  EXPECT_DOUBLE_EQ(s.geometry.outlet_width, 5.0 * 2.0 * 1.025e-3);
  EXPECT_EQ(s.seed, 1234U);
  EXPECT_EQ(s.contact.model, "bridge_linear");
  EXPECT_EQ(s.sample.count, 50U);

  const auto specs = make_trial_specs(st);
  ASSERT_EQ(specs.size(), 2U * 3U + 1U * 3U);
  EXPECT_EQ(specs[4].condition_name, "mono");
  EXPECT_EQ(specs[4].xi_index, 1U);
  EXPECT_EQ(specs[4].trial, 1U);
  EXPECT_EQ(specs[4].seed, study_trial_seed(42, "mono", 4.5, 1));
  for (const auto& t : specs) EXPECT_LE(t.seed, static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
  // The seed is the derived one with its top bit cleared (it must fit TOML's int64 `seed`).
  EXPECT_EQ(study_trial_seed(42, "mono", 4.5, 1), derive_trial_seed(42, "mono", 4.5, 1) & ~(1ULL << 63));

  const ResolvedTrial r = resolve_trial(st, parse_trial_ref("poly-wet/0/2"));
  EXPECT_EQ(r.spec.seed, study_trial_seed(42, "poly-wet", 5.0, 2));
  EXPECT_EQ(r.table["seed"].value<std::int64_t>(), static_cast<std::int64_t>(r.spec.seed));
  EXPECT_DOUBLE_EQ(r.table["silo"]["outlet_width"].value<double>().value(), 5.0 * 2.0 * 1.025e-3);
  EXPECT_FALSE(r.table.contains("study"));
  EXPECT_THROW(resolve_trial(st, parse_trial_ref("poly-wet/1/0")), ConfigError);  // one xi only
  EXPECT_THROW(resolve_trial(st, parse_trial_ref("mono/0/3")), ConfigError);      // trials 0..2
  EXPECT_THROW(resolve_trial(st, parse_trial_ref("dry/0/0")), ConfigError);
}

TEST(StudyConfig, AxesMakeOneConditionPerCombination) {
  const StudyConfig st = read_study_config(parse(std::string(kBase) + R"(
[[study.axes]]
name = "size"
[[study.axes.levels]]
name = "mono"
set = { }
[[study.axes.levels]]
name = "poly"
set = { "sample.radius_min" = 0.0008, "sample.radius_max" = 0.00125 }
[[study.axes]]
name = "model"
[[study.axes.levels]]
name = "dry"
set = { }
[[study.axes.levels]]
name = "bond"
set = { contact = { model = "bond", max_bridge_force = 4e-4 } }
)"),
                                           "s.toml");
  ASSERT_EQ(st.conditions.size(), 4U);
  EXPECT_EQ(st.conditions[0].name, "mono-dry");
  EXPECT_EQ(st.conditions[1].name, "mono-bond");
  EXPECT_EQ(st.conditions[2].name, "poly-dry");
  EXPECT_EQ(st.conditions[3].name, "poly-bond");
  EXPECT_EQ(st.conditions[3].spec.contact.model, "bond");
  EXPECT_DOUBLE_EQ(st.conditions[3].spec.sample.radius_max, 0.00125);
  // The report pairs dry with wet on the resolved [sample], mono with poly on
  // the resolved [contact].
  EXPECT_EQ(st.conditions[0].size_key, st.conditions[1].size_key);
  EXPECT_NE(st.conditions[0].size_key, st.conditions[2].size_key);
  EXPECT_EQ(st.conditions[0].model_key, st.conditions[2].model_key);
  EXPECT_NE(st.conditions[0].model_key, st.conditions[1].model_key);
  EXPECT_EQ(st.conditions[1].model_key, st.conditions[3].model_key);
}

/// What the trials got before the study kept specs as values: the trial's
/// TOML table read back through read_silo_spec.
SiloSpec spec_through_toml(const StudyConfig& st, std::size_t condition, double xi, std::uint64_t seed) {
  toml::table t = trial_table(st, condition, xi, seed);
  t.erase("pictures");
  ConfigReader r(std::move(t));
  SiloSpec spec = read_silo_spec(r);
  r.finish();
  return spec;
}

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

TEST(StudyConfig, TrialSpecIsTheConditionSpecWithItsOutletAndSeed) {
  const StudyConfig st = mono_and("poly-bond",
                                  R"({ sample = { radius_min = 0.0008, radius_max = 0.00125 }, contact = { model = )"
                                  R"("bond", max_bridge_force = "toroidal", rupture_distance = 2e-5 } })",
                                  "[3.0, 4.0, 4.7]");
  const std::uint64_t seed = study_trial_seed(42, "poly-bond", 4.0, 2);
  const SiloSpec s = trial_silo_spec(st, 1, 4.0, seed);
  // D = xi x 2 R_ave, computed here from the radii the condition sets.
  const double r_ave = 0.5 * (0.0008 + 0.00125);
  EXPECT_EQ(bits(s.geometry.outlet_width), bits(4.0 * 2.0 * r_ave));
  EXPECT_EQ(bits(outlet_width(st.conditions[1], 4.0)), bits(4.0 * 2.0 * r_ave));
  EXPECT_EQ(s.seed, seed);
  // The same spec as the TOML round trip gave, at every xi of both conditions.
  for (std::size_t c = 0; c < st.conditions.size(); ++c)
    for (std::size_t t = 0; t < 2; ++t)
      for (const double xi : st.conditions[c].xi) {
        const std::uint64_t sd = study_trial_seed(42, st.conditions[c].name, xi, t) | (t << 63);  // top bit: cleared
        const SiloSpec v = trial_silo_spec(st, c, xi, sd);
        const SiloSpec old = spec_through_toml(st, c, xi, sd);
        SCOPED_TRACE(st.conditions[c].name + " at xi = " + std::to_string(xi));
        EXPECT_EQ(bits(v.geometry.outlet_width), bits(old.geometry.outlet_width));
        EXPECT_EQ(v.seed, old.seed);
        EXPECT_EQ(v.seed, sd & ~(1ULL << 63));
        EXPECT_EQ(bits(v.dt), bits(old.dt));
        EXPECT_EQ(bits(v.skin), bits(old.skin));
        EXPECT_TRUE(v.contact.params == old.contact.params);  // the law's values, compared exactly
        EXPECT_EQ(v.contact.model, old.contact.model);
        EXPECT_EQ(bits(v.sample.radius_min), bits(old.sample.radius_min));
        EXPECT_EQ(bits(v.sample.radius_max), bits(old.sample.radius_max));
        EXPECT_EQ(v.sample.count, old.sample.count);
        EXPECT_EQ(bits(v.geometry.width), bits(old.geometry.width));
        EXPECT_EQ(bits(v.geometry.height), bits(old.geometry.height));
        EXPECT_EQ(bits(v.probes.bin_width), bits(old.probes.bin_width));
        EXPECT_EQ(bits(v.output_interval), bits(old.output_interval));
      }
  // Only the xi the silo was checked at.
  EXPECT_THROW((void)trial_silo_spec(st, 1, 5.0, seed), std::invalid_argument);
  EXPECT_THROW((void)trial_silo_spec(st, 2, 4.0, seed), std::out_of_range);
}

std::string error_of(const std::string& text) {
  try {
    (void)read_study_config(parse(text), "s.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// study.share_discharges: on unless set false; a boolean, checked.
TEST(StudyConfig, ShareDischargesIsOnUnlessSetFalse) {
  const std::string cond = "[[study.conditions]]\nname = \"dry\"\nset = { }\n";
  EXPECT_TRUE(read_study_config(parse(std::string(kBase) + "samples = \"paired\"\n" + cond), "s.toml").share_discharges);
  EXPECT_FALSE(read_study_config(parse(std::string(kBase) + "samples = \"paired\"\nshare_discharges = false\n" + cond),
                                 "s.toml")
                   .share_discharges);
  try {
    (void)read_study_config(parse(std::string(kBase) + "share_discharges = 1\n" + cond), "s.toml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "config error: study.share_discharges = 1: expected true or false, not an integer");
  }
}

// study.samples = "paired": the conditions whose samples are made alike
// share their leader's seed at each xi and trial; a condition that makes
// its sample otherwise (another friction), or a xi no earlier condition
// lists, keeps its own; the dry leader's trials are its fresh ones; the wet
// conditions are made dry until the gate, in the spec and in the table
// `wetsilo run --trial` reads.
TEST(StudyConfig, PairedSamplesShareTheLeadersSeed) {
  const std::string conds = R"([[study.conditions]]
name = "dry"
set = { }
[[study.conditions]]
name = "wet"
xi = [3.0, 4.5, 6.0]
set = { contact = { model = "bridge_linear", max_bridge_force = 1.0, rupture_distance = 2.0e-5 } }
[[study.conditions]]
name = "slippery"
set = { contact = { friction = 0.3 } }
[[study.conditions]]
name = "bond"
set = { contact = { model = "bond", max_bridge_force = 1.0e-3 } }
)";
  const StudyConfig fresh = read_study_config(parse(std::string(kBase) + conds), "s.toml");
  const StudyConfig paired =
      read_study_config(parse(std::string(kBase) + "samples = \"paired\"\n" + conds), "s.toml");
  EXPECT_FALSE(fresh.paired);
  ASSERT_TRUE(paired.paired);
  EXPECT_EQ(sample_leader(fresh, 1, 3.0), 1U);
  EXPECT_EQ(sample_leader(paired, 1, 3.0), 0U);
  EXPECT_EQ(sample_leader(paired, 1, 6.0), 1U);  // no earlier condition has xi = 6
  EXPECT_EQ(sample_leader(paired, 2, 3.0), 2U);  // friction 0.3: another sample
  EXPECT_EQ(sample_leader(paired, 3, 4.5), 0U);
  EXPECT_FALSE(paired.conditions[0].dry_until_gate);
  EXPECT_TRUE(paired.conditions[1].dry_until_gate);
  EXPECT_FALSE(paired.conditions[2].dry_until_gate);
  EXPECT_TRUE(paired.conditions[3].dry_until_gate);
  EXPECT_FALSE(fresh.conditions[1].dry_until_gate);
  const auto f = make_trial_specs(fresh), p = make_trial_specs(paired);
  ASSERT_EQ(f.size(), p.size());
  std::map<std::tuple<std::size_t, double, std::size_t>, std::uint64_t> seed_of;
  for (const auto& s : p) seed_of[{s.condition, s.xi, s.trial}] = s.seed;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const TrialSpec& s = p[i];
    const std::size_t leader = s.condition == 2 || s.xi == 6.0 ? s.condition : 0;
    EXPECT_EQ(s.seed, study_trial_seed(42, paired.conditions[leader].name, s.xi, s.trial)) << s.condition_name;
    if (leader == s.condition) {
      EXPECT_EQ(s.seed, f[i].seed) << s.condition_name;
    } else {
      EXPECT_NE(s.seed, f[i].seed) << s.condition_name;
    }
    EXPECT_EQ(trial_silo_spec(paired, s.condition, s.xi, s.seed).dry_until_gate, s.condition == 1 || s.condition == 3);
  }
  // `wetsilo run --trial wet/0/2` runs the study's trial: its seed and the key.
  const ResolvedTrial r = resolve_trial(paired, parse_trial_ref("wet/0/2"));
  EXPECT_EQ(r.spec.seed, (seed_of[{0, 3.0, 2}]));
  EXPECT_EQ(r.table["contact"]["dry_until_gate"].value<bool>(), std::optional<bool>(true));
  ConfigReader cr(r.table);
  const SiloSpec from_table = read_silo_spec(cr);
  EXPECT_TRUE(from_table == trial_silo_spec(paired, 1, 3.0, r.spec.seed));

  EXPECT_EQ(error_of(std::string(kBase) + "samples = \"shared\"\n" + conds),
            "config error: study.samples = \"shared\": expected one of \"fresh\" | \"paired\"");
}

TEST(StudyConfig, RefusesWhatAStudyCannotDo) {
  const std::string base(kBase);
  EXPECT_NE(error_of("seed = 1\n").find("no [study] table"), std::string::npos);
  EXPECT_NE(error_of(base).find("no conditions"), std::string::npos);
  EXPECT_NE(error_of(base + "[[study.conditions]]\nname = \"a\"\nset = { seed = 3 }\n").find("set.seed"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[study.conditions]]\nname = \"a\"\nset = { \"silo.outlet_width\" = 0.01 }\n")
                .find("give study.xi instead"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[study.conditions]]\nname = \"a/b\"\nset = { }\n").find("name = \"a/b\""),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[study.conditions]]\nname = \"a\"\nset = { }\n[[study.conditions]]\nname = \"a\"\nset = { }\n")
                .find("two conditions are named \"a\""),
            std::string::npos);
  // A condition's bad value is reported with the condition, the xi and the key.
  const std::string bad = error_of(base + "[[study.conditions]]\nname = \"neg\"\nset = { \"sample.radius_min\" = -1 }\n");
  EXPECT_NE(bad.find("condition \"neg\""), std::string::npos) << bad;
  EXPECT_NE(bad.find("sample.radius_min"), std::string::npos) << bad;
  EXPECT_NE(error_of("seed = 1\n[study]\ntrials = 2\nxi = [3.0, 3.0]\n[[study.conditions]]\nname = \"a\"\nset = { }\n")
                .find("listed twice"),
            std::string::npos);
  EXPECT_NE(error_of("seed = 1\n[study]\ntrials = 2\nxi = [3.0]\nbogus = 1\n[[study.conditions]]\nname = \"a\"\nset = { }\n")
                .find("bogus"),
            std::string::npos);
}

TEST(StudyConfig, PictureKeysAreCheckedThoughAStudyDrawsNone) {
  // For `wetsilo run --trial`, which draws them: a study accepts the picture
  // keys of [output] and checks them as a run would.
  const std::string one = "[[study.conditions]]\nname = \"a\"\nset = { }\n";
  const StudyConfig st =
      read_study_config(parse(std::string(kBase) + "[output]\nmovie = true\nplots = false\n" + one), "s.toml");
  EXPECT_EQ(st.conditions.size(), 1U);
  const std::string format = error_of(std::string(kBase) + "[output]\nsnapshot_format = \"gif\"\n" + one);
  EXPECT_NE(format.find("output.snapshot_format"), std::string::npos) << format;
  EXPECT_NE(format.find("\"gif\""), std::string::npos) << format;
  EXPECT_NE(format.find("\"png\""), std::string::npos) << format;
  const std::string unknown = error_of(std::string(kBase) + "[output]\nmovi = true\n" + one);
  EXPECT_NE(unknown.find("unknown key 'output.movi'"), std::string::npos) << unknown;
  // The same checks for a condition's override.
  const std::string over =
      error_of(std::string(kBase) + "[[study.conditions]]\nname = \"b\"\nset = { \"output.vtk_every\" = -1 }\n");
  EXPECT_NE(over.find("condition \"b\""), std::string::npos) << over;
  EXPECT_NE(over.find("output.vtk_every"), std::string::npos) << over;
}

TEST(StudyConfig, ABadXiIsReportedWithTheConditionAndTheOutletKey) {
  // Each xi goes through the silo's checks, not only the first (whose spec
  // the trials take): 0.9 x 2 mm is narrower than one particle, 200 x 2 mm
  // wider than the silo.
  const auto study_with = [](const std::string& xi) {
    return "seed = 1\n[study]\ntrials = 2\nxi = " + xi + "\n[[study.conditions]]\nname = \"a\"\nset = { }\n";
  };
  const std::string narrow = error_of(study_with("[3.0, 0.9]"));
  EXPECT_NE(narrow.find("condition \"a\" at xi = 0.9: config error: silo.outlet_width = 0.0018"), std::string::npos)
      << narrow;
  EXPECT_NE(narrow.find("at least one particle diameter"), std::string::npos) << narrow;
  const std::string wide = error_of(study_with("[3.0, 200.0]"));
  EXPECT_NE(wide.find("condition \"a\" at xi = 200: config error: silo.outlet_width = 0.4"), std::string::npos)
      << wide;
  EXPECT_NE(wide.find("silo.width = 0.25 m"), std::string::npos) << wide;
}

TEST(StudyConfig, TrialReferences) {
  const TrialRef r = parse_trial_ref("poly-wet-0.0005N/2/17");
  EXPECT_EQ(r.condition, "poly-wet-0.0005N");
  EXPECT_EQ(r.xi_index, 2U);
  EXPECT_EQ(r.trial, 17U);
  EXPECT_EQ(format_trial_ref(r.condition, r.xi_index, r.trial), "poly-wet-0.0005N/2/17");
  for (const char* bad : {"", "a", "a/1", "/1/2", "a/x/2", "a/1/", "a/1/2x", "a/-1/2"})
    EXPECT_THROW(parse_trial_ref(bad), ConfigError) << bad;
}

TEST(StudyTrialDetails, RoundTripThroughTheLog) {
  TrialDetails d;
  d.mean_radius = 1.0192e-3;
  d.outlet_width = 0.0041;
  d.settled = true;
  d.fill_height = 0.0145;
  d.porosity = 0.2473;
  d.p1_peak_fill = 872.3208568595843;
  d.p1_peak_settle = 301.5;
  d.p1_peak_discharge = 2876.1858209146285;
  const auto dir = std::filesystem::temp_directory_path() / "wetsilo_test_details_log";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const TrialSpec a{0, "mono", 0, 3.0, 0, 11};
  const TrialSpec b{0, "mono", 0, 3.0, 1, 12};
  {
    TrialDetailsLog log(dir / "trial_details.csv");
    log.append(a, d);
    log.append(b, d);
  }
  {  // a torn last line (a crash mid-write) is dropped; the complete row stays
    std::ifstream in(dir / "trial_details.csv");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.resize(text.size() - 5);
    std::ofstream(dir / "trial_details.csv", std::ios::trunc) << text;
  }
  TrialDetailsLog log(dir / "trial_details.csv");
  const auto back = log.find(a);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->mean_radius, d.mean_radius);
  EXPECT_EQ(back->outlet_width, d.outlet_width);
  EXPECT_EQ(back->settled, true);
  EXPECT_EQ(back->fill_height, d.fill_height);
  EXPECT_EQ(back->porosity, d.porosity);
  EXPECT_EQ(back->p1_peak_fill, d.p1_peak_fill);
  EXPECT_EQ(back->p1_peak_settle, d.p1_peak_settle);
  EXPECT_EQ(back->p1_peak_discharge, d.p1_peak_discharge);
  EXPECT_FALSE(log.find(b));
}

JammingRow row(double xi, std::size_t n, std::size_t j) {
  JammingRow r;
  r.xi = xi;
  r.n_trials = n;
  r.n_jammed = j;
  r.p_jam = static_cast<double>(j) / static_cast<double>(n);
  const Interval ci = wilson_interval(j, n);
  r.wilson_lo = ci.lo;
  r.wilson_hi = ci.hi;
  return r;
}

TEST(StudyReport, MantelHaenszelComparison) {
  // Identical tables: no difference.
  const auto same = compare_jamming({row(3, 20, 10), row(4, 20, 5)}, {row(3, 20, 10), row(4, 20, 5)});
  EXPECT_EQ(same.strata, 2U);
  EXPECT_DOUBLE_EQ(same.z, 0.0);
  EXPECT_NEAR(same.p_greater, 0.5, 1e-12);
  // One stratum, 2x2 table by hand: a = 5/20, b = 15/20; E[b_J] = 20*20/40 = 10,
  // Var = 20*20*20*20/(40^2*39) = 2.5641; z = 5/sqrt(2.5641) = 3.1225.
  const auto one = compare_jamming({row(3, 20, 5)}, {row(3, 20, 15)});
  EXPECT_NEAR(one.z, 5.0 / std::sqrt(160000.0 / (1600.0 * 39.0)), 1e-12);
  EXPECT_NEAR(one.p_greater, 1.0 - normal_cdf(one.z), 1e-15);
  EXPECT_EQ(one.separated_up, 1U);
  EXPECT_DOUBLE_EQ(one.pooled_b, 0.75);
  // Strata only where both have the xi; all-jammed strata carry no information.
  const auto partial = compare_jamming({row(3, 10, 10), row(5, 10, 0)}, {row(3, 10, 10), row(4, 10, 3)});
  EXPECT_EQ(partial.strata, 1U);
  EXPECT_DOUBLE_EQ(partial.z, 0.0);
  EXPECT_DOUBLE_EQ(partial.p_greater, 1.0);
  EXPECT_NEAR(normal_cdf(1.959963984540054), 0.975, 1e-12);
  ASSERT_EQ(one.per_xi.size(), 1U);
  EXPECT_LT(one.per_xi[0].p_greater, 0.05);
  EXPECT_GT(one.per_xi[0].p_less, 0.95);
}

TEST(StudyReport, FisherExactMatchesTheHypergeometric) {
  // 6 of 20 jam against 0 of 20: P(X >= 6) = C(20,6) C(20,0) / C(40,6) = 38760 / 3838380.
  EXPECT_NEAR(fisher_greater(6, 20, 0, 20), 38760.0 / 3838380.0, 1e-12);
  EXPECT_NEAR(fisher_greater(0, 20, 6, 20), 1.0, 1e-12);  // the other way: certain
  // 1 of 1 vs 0 of 1: P = 1/2.
  EXPECT_NEAR(fisher_greater(1, 1, 0, 1), 0.5, 1e-12);
  // 3/5 vs 1/5: m = 4, n = 10; P(X = 3) = C(4,3) C(6,2) / C(10,5) = 60/252, P(X >= 3) = (60 + 6)/252.
  EXPECT_NEAR(fisher_greater(3, 5, 1, 5), 66.0 / 252.0, 1e-12);
  // The other tail of the same table: P(X <= 3) = 1 - P(X = 4) = 1 - 6/252, and the
  // two one-sided p of one table sum to 1 + P(observed) = 1 + 60/252.
  EXPECT_NEAR(fisher_greater(1, 5, 3, 5), 246.0 / 252.0, 1e-12);
  EXPECT_NEAR(fisher_greater(3, 5, 1, 5) + fisher_greater(1, 5, 3, 5), 1.0 + 60.0 / 252.0, 1e-12);
}


// report.md of a study of "mono" (dry, xi 3.0 and 4.5) and "wet" (a 1 N
// bridge at wet_xi), three discharged trials a point whose discharge peaks
// are 1000, 1010 and 990 Pa, a tenth of that above xi = 5 (a wide outlet).
std::string dry_wet_report(const std::string& wet_xi, const std::string& dir_name) {
  const StudyConfig st = mono_and("wet",
                                  R"({ "contact.model" = "bridge_linear", "contact.max_bridge_force" = 1.0, )"
                                  R"("contact.rupture_distance" = 2e-5 })",
                                  wet_xi);
  StudyReportInput in;
  in.study = &st;
  in.command = "wetsilo study s.toml";
  in.rerun_prefix = "wetsilo run s.toml";
  const double peaks[3] = {1000.0, 1010.0, 990.0};
  for (std::size_t c = 0; c < st.conditions.size(); ++c)
    for (std::size_t x = 0; x < st.conditions[c].xi.size(); ++x)
      for (std::size_t t = 0; t < 3; ++t) {
        TrialRecord r;
        r.spec = {c, st.conditions[c].name, x, st.conditions[c].xi[x], t, 100 * c + 10 * x + t};
        r.result.outcome = trial_outcome::discharged;
        r.result.particles_discharged = 50;
        TrialDetails d;
        d.settled = true;
        d.p1_peak_fill = d.p1_peak_settle = 500.0;
        d.p1_peak_discharge = st.conditions[c].xi[x] > 5.0 ? peaks[t] / 10.0 : peaks[t];
        in.details[key_of(r.spec)] = d;
        in.records.push_back(r);
      }
  in.total_trials = in.records.size();
  in.ran = in.records.size();
  const auto dir = std::filesystem::temp_directory_path() / dir_name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  (void)write_study_outputs(dir, in);
  std::ifstream f(dir / "report.md");
  return {(std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>()};
}

TEST(StudyReport, DryWetPressurePoolsOnlyTheXiBothConditionsHave) {
  // The wet condition also runs xi = 9.0, where its peaks are far lower.
  // Claim (b) compares the discharge peaks over the xi both have, where they
  // are equal: not shown. Pooled over every trial, the wet's extra xi would
  // make dry look higher.
  const std::string md = dry_wet_report("[3.0, 4.5, 9.0]", "wetsilo_test_report_shared_xi");
  EXPECT_NE(md.find("- mono (dry) vs wet (wet, bridge_linear): mean discharge peak 1000 ± 4 Pa vs 1000 ± 4 Pa "
                    "(mean ± standard error; 6 and 6 trials, pooled over the 2 xi both have, 3 trials at the other xi "
                    "left out; difference +0.0 %): **not shown** at 95 %"),
            std::string::npos)
      << md;
}

TEST(StudyReport, DryWetPressureIsNotTestedWithoutACommonXi) {
  // Disjoint xi lists: nothing to compare, and the report says why instead
  // of blaming missing trial details.
  const std::string md = dry_wet_report("[6.0, 9.0]", "wetsilo_test_report_no_shared_xi");
  EXPECT_NE(md.find("- mono vs wet: not tested (the two conditions have no xi in common)\n"), std::string::npos) << md;
  EXPECT_EQ(md.find("mean discharge peak 1000"), std::string::npos) << md;
}
}  // namespace
}  // namespace wetsilo
