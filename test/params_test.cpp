// The parameter tables (navmap/params/table.hpp) and the key = value configuration generated
// from them (navmap/params/config.hpp): every kind of rule, overflow, non-finite values, errors
// naming file:line and the key, the exact round trip of the printed configuration, and the
// docs' parameter list.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "navmap/eval/relations.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/live/clock_sync.hpp"
#include "navmap/live/cola.hpp"
#include "navmap/live/live_tracker.hpp"
#include "navmap/live/lms2xx.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/matching/loop_closure.hpp"
#include "navmap/params/config.hpp"
#include "navmap/sim/simulator.hpp"

namespace navmap {
namespace {

using params::ConfigKeys;

/// The rule broken by `field`, or "" when it is not among the violations.
std::string RuleOf(const std::vector<Violation>& v, const std::string& field) {
  for (const Violation& x : v) {
    if (x.field == field) return x.value + ": " + x.rule;
  }
  return "";
}

TEST(ParamTables, DefaultsAreValid) {
  EXPECT_TRUE(MapperParams{}.Validate().empty());
  EXPECT_TRUE(SefParams{}.Validate().empty());
  EXPECT_TRUE(LtParams{}.Validate().empty());
  EXPECT_TRUE(IepfParams{}.Validate().empty());
}

TEST(ParamTables, EveryKindOfRuleIsGeneratedFromTheTable) {
  CorrelatorParams c;
  c.point_sigma_m = 0.0;           // > 0
  c.rounds = 0;                    // int >= 1
  c.strong_match_fraction = 1.5;   // (0, 1]
  c.final_gate_m = 0.6;            // (0, another field]
  c.huber_sigmas = std::numeric_limits<double>::infinity();  // not finite
  c.max_prior_mahalanobis = std::nan("");                    // NaN
  const auto v = c.Validate();
  EXPECT_EQ(RuleOf(v, "CorrelatorParams.point_sigma_m"), "0: must be > 0");
  EXPECT_EQ(RuleOf(v, "CorrelatorParams.rounds"), "0: must be >= 1");
  EXPECT_EQ(RuleOf(v, "CorrelatorParams.strong_match_fraction"), "1.5: must be in (0, 1]");
  EXPECT_EQ(RuleOf(v, "CorrelatorParams.final_gate_m"), "0.6: must be in (0, initial_gate_m]");
  EXPECT_EQ(RuleOf(v, "CorrelatorParams.huber_sigmas"), "inf: must be finite and > 0");
  EXPECT_EQ(RuleOf(v, "CorrelatorParams.max_prior_mahalanobis"), "nan: must be > 0");
  EXPECT_EQ(v.size(), 6u);

  MapParams m;
  m.merge_gap_m = -0.1;               // >= 0
  m.merge_max_angle_rad = 0.01;       // [another field, pi/2)
  m.cell_size_m = 1e-4;               // [limits::kMinIndexCellM, 1e6)
  m.point_cell_m = 1e300;
  m.no_return_free_m = 2000.0;        // [0, limits::kMaxRangeM]
  m.visibility_min_new_fraction = 1.5;  // [0, 1]
  const auto w = m.Validate();
  EXPECT_EQ(RuleOf(w, "MapParams.merge_gap_m"), "-0.1: must be >= 0");
  EXPECT_EQ(RuleOf(w, "MapParams.merge_max_angle_rad"),
            "0.01: must be in [merge_angle_rad, pi/2)");
  EXPECT_EQ(RuleOf(w, "MapParams.cell_size_m"), "0.0001: must be in [0.1, 1e6)");
  EXPECT_EQ(RuleOf(w, "MapParams.point_cell_m"), "1e+300: must be in [0.01, 1e6)");
  EXPECT_EQ(RuleOf(w, "MapParams.no_return_free_m"), "2000: must be in [0, 1000]");
  EXPECT_EQ(RuleOf(w, "MapParams.visibility_min_new_fraction"), "1.5: must be in [0, 1]");
  EXPECT_EQ(w.size(), 6u);

  // Nested structs without a name of their own are checked under their owner's.
  LtParams lt;
  lt.breakpoint.lambda_rad = 2.0;  // (0, pi/2]
  lt.post.min_points = 1;
  lt.distance.per_range = -1.0;
  const auto x = lt.Validate();
  EXPECT_EQ(RuleOf(x, "LtParams.breakpoint.lambda_rad"), "2: must be in (0, pi/2]");
  EXPECT_EQ(RuleOf(x, "LtParams.post.min_points"), "1: must be >= 2");
  EXPECT_EQ(RuleOf(x, "LtParams.distance.per_range"), "-1: must be >= 0");
  IepfParams iepf;
  iepf.noise_alpha = 1.0;  // [0, 1)
  EXPECT_EQ(RuleOf(iepf.Validate(), "IepfParams.noise_alpha"), "1: must be in [0, 1)");
  MapperParams mp;
  mp.retry_below_fraction = -0.5;
  mp.motion.constant_velocity_scale = 0.5;
  EXPECT_EQ(RuleOf(mp.Validate(), "MapperParams.retry_below_fraction"), "-0.5: must be in [0, 1]");
  EXPECT_EQ(RuleOf(mp.Validate(), "MotionModelParams.constant_velocity_scale"),
            "0.5: must be >= 1");
}

TEST(ParamTables, TheBoundsThemselvesAreValidWhereTheRangeIsClosed) {
  CorrelatorParams c;
  c.final_gate_m = c.initial_gate_m;
  c.strong_match_fraction = 1.0;
  EXPECT_TRUE(c.Validate().empty());
  LtParams lt;
  lt.breakpoint.lambda_rad = 1.5707963267948966;
  lt.post.min_points = 2;
  EXPECT_TRUE(lt.Validate().empty());
  MapParams m;
  m.cell_size_m = limits::kMinIndexCellM;
  m.point_cell_m = limits::kMinCellSizeM;
  m.no_return_free_m = limits::kMaxRangeM;
  EXPECT_TRUE(m.Validate().empty());
  m.cell_size_m = 1e6;  // open
  EXPECT_FALSE(m.Validate().empty());
}

TEST(ParamTables, TheDefaultsOfTheOtherStructsAreValid) {
  EXPECT_TRUE(live::ClockSyncParams{}.Validate().empty());
  EXPECT_TRUE(live::OdometryBufferParams{}.Validate().empty());
  EXPECT_TRUE(live::LiveTrackerParams{}.Validate().empty());
  EXPECT_TRUE(live::ColaParserParams{}.Validate().empty());
  EXPECT_TRUE(live::Lms2xxParserParams{}.Validate().empty());
  EXPECT_TRUE(sim::SimSensorParams{}.Validate().empty());
  EXPECT_TRUE(eval::RelationsParams{}.Validate().empty());
  EXPECT_TRUE(io::SensorOverrides{}.Validate().empty());
}

TEST(ParamTables, CountsAreCheckedAndPrintedInFull) {
  live::ColaParserParams p;
  p.max_telegram_bytes = 3000000;
  EXPECT_EQ(RuleOf(p.Validate(), "ColaParserParams.max_telegram_bytes"),
            "3000000: must be in [1, 2097152]");
  p.max_telegram_bytes = 0;
  EXPECT_EQ(RuleOf(p.Validate(), "ColaParserParams.max_telegram_bytes"),
            "0: must be in [1, 2097152]");
  live::OdometryBufferParams o;
  o.max_samples = 1;
  EXPECT_EQ(RuleOf(o.Validate(), "OdometryBufferParams.max_samples"), "1: must be >= 2");
}

TEST(ParamTables, AnOptionalNumberIsCheckedOnlyWhenGiven) {
  io::SensorOverrides o;
  EXPECT_TRUE(o.Validate().empty());
  o.range_noise_m = 0.0;
  o.fov_rad = std::nan("");
  EXPECT_EQ(RuleOf(o.Validate(), "SensorOverrides.range_noise_m"), "0: must be in [0.0001, 1]");
  EXPECT_EQ(RuleOf(o.Validate(), "SensorOverrides.fov_rad"), "nan: must be in (0, 2 pi]");
  o.fov_rad = HUGE_VAL;
  EXPECT_EQ(RuleOf(o.Validate(), "SensorOverrides.fov_rad"),
            "inf: must be finite and in (0, 2 pi]");
  o.range_noise_m.reset();
  o.fov_rad.reset();
  EXPECT_TRUE(o.Validate().empty());
}

TEST(ParamTables, AFieldMayBeBoundedByAnotherFromAboveStrictly) {
  sim::SimSensorParams p;
  p.min_range_m = 5.0;
  p.max_range_m = 5.0;
  EXPECT_EQ(RuleOf(p.Validate(), "SimSensorParams.max_range_m"), "5: must be > min_range_m");
  p.max_range_m = 5.5;
  EXPECT_EQ(RuleOf(p.Validate(), "SimSensorParams.max_range_m"), "");
}

TEST(ConfigOptional, NumbersReadAutoOrANumber) {
  io::SensorOverrides o;
  ConfigKeys keys;
  keys.Add("sensor.", o);
  EXPECT_EQ(keys.Set("sensor.max_range_m", "30"), "");
  EXPECT_EQ(o.max_range_m, 30.0);
  EXPECT_EQ(keys.Set("sensor.max_range_m", "inf"), "not a finite number");
  EXPECT_EQ(keys.Set("sensor.min_range_m", "auto"), "");
  EXPECT_FALSE(o.min_range_m);
  EXPECT_EQ(keys.Print(),
            "sensor.max_range_m = 30\nsensor.min_range_m = auto\nsensor.range_noise_m = auto\n"
            "sensor.range_noise_per_m = auto\n"
            "sensor.fov_rad = auto\n");
  EXPECT_EQ(keys.Set("sensor.max_range_m", "auto"), "");
  EXPECT_FALSE(o.max_range_m);
}

TEST(ConfigNumbers, IntegersAreParsedWithOverflowChecks) {
  int v = 7;
  EXPECT_EQ(params::ParseNumber("2147483647", v), "");
  EXPECT_EQ(v, 2147483647);
  EXPECT_EQ(params::ParseNumber("-2147483648", v), "");
  EXPECT_EQ(v, -2147483647 - 1);
  for (const char* text : {"4294967297", "4294967295", "2147483648", "-2147483649",
                           "99999999999999999999999"}) {
    v = 7;
    EXPECT_EQ(params::ParseNumber(text, v).rfind("out of the range of an integer", 0), 0u) << text;
    EXPECT_EQ(v, 7) << text;
  }
  for (const char* text : {"", "1.5", "12abc", "0x10", " 3", "1e3", "+", "-"}) {
    EXPECT_EQ(params::ParseNumber(text, v), "not an integer") << text;
    EXPECT_EQ(v, 7) << text;
  }
}

TEST(ConfigNumbers, CountsAreParsedWithOverflowChecks) {
  std::size_t v = 7;
  EXPECT_EQ(params::ParseNumber("18446744073709551615", v), "");
  EXPECT_EQ(v, SIZE_MAX);
  for (const char* text : {"18446744073709551616", "99999999999999999999999"}) {
    v = 7;
    EXPECT_EQ(params::ParseNumber(text, v).rfind("out of the range of a count", 0), 0u) << text;
    EXPECT_EQ(v, 7u) << text;
  }
  for (const char* text : {"", "-1", "1.5", "12abc", " 3", "1e3", "+"}) {
    EXPECT_EQ(params::ParseNumber(text, v), "not a count") << text;
    EXPECT_EQ(v, 7u) << text;
  }
}

TEST(ConfigNumbers, DoublesMustBeFiniteNumbers) {
  double v = 0.5;
  for (const char* text : {"inf", "-inf", "infinity", "nan", "NaN"}) {
    EXPECT_EQ(params::ParseNumber(text, v), "not a finite number") << text;
  }
  EXPECT_EQ(params::ParseNumber("1e999", v), "out of the range of a double");
  for (const char* text : {"", "abc", "1.5x", "1,5", "0.5 "}) {
    EXPECT_EQ(params::ParseNumber(text, v), "not a number") << text;
  }
  EXPECT_EQ(v, 0.5);
  EXPECT_EQ(params::ParseNumber("-2.5e-3", v), "");
  EXPECT_EQ(v, -2.5e-3);
}

TEST(ConfigNumbers, PrintedNumbersReadBackBitIdentical) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int i = 0; i < 20000; ++i) {
    const double x = std::ldexp(mantissa(rng), exponent(rng));
    double y = 0.0;
    ASSERT_EQ(params::ParseNumber(params::FormatNumber(x), y), "") << "seed 20261218, i " << i;
    ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0) << params::FormatNumber(x) << ", i " << i;
  }
}

/// The ParseError that applying `text` as "a.cfg" to a fresh MapperParams gives.
std::string ApplyError(const std::string& text) {
  MapperParams p;
  ConfigKeys keys;
  keys.Add("", p);
  try {
    keys.Apply(text, "a.cfg");
    keys.ThrowIfInvalid(p.Validate());
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "a.cfg");
    return e.what();
  }
  return "no error";
}

TEST(ConfigFile, AnAliasSetsItsKeyAndCountsAsIt) {
  MapperParams p;
  ConfigKeys keys;
  keys.Add("", p);
  keys.AddAlias("matcher", "correlator.matcher");
  keys.Apply("matcher = point-point\n", "a.cfg");
  EXPECT_EQ(p.correlator.matcher, Matcher::kPointPoint);
  EXPECT_EQ(keys.Print().find("\nmatcher ="), std::string::npos) << "an alias is never printed";
  try {
    keys.Apply("matcher = point-point\ncorrelator.matcher = segment-point\n", "a.cfg");
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_STREQ(e.what(), "a.cfg:2: duplicate key 'correlator.matcher'");
  }
  EXPECT_THROW(keys.AddAlias("x", "no.such.key"), Error);
}

TEST(ConfigFile, ARetiredKeyStillReadsAndIsNamed) {
  MapperParams p;
  ConfigKeys keys;
  keys.Add("", p);
  keys.AddRetired("correlator.degenerate_ratio", "replaced by correlator.min_observed_points");
  keys.Apply("correlator.rounds = 7\ncorrelator.degenerate_ratio = 0.001\n", "old.cfg");
  EXPECT_EQ(p.correlator.rounds, 7);
  ASSERT_EQ(keys.retired_lines().size(), 1u);
  EXPECT_EQ(keys.retired_lines()[0],
            "old.cfg:2: correlator.degenerate_ratio is no longer used: replaced by "
            "correlator.min_observed_points");
  EXPECT_EQ(keys.Print().find("degenerate_ratio"), std::string::npos) << "never printed";
  try {
    keys.Apply("correlator.degenerate_ratio = x\n", "old.cfg");
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_STREQ(e.what(), "old.cfg:1: correlator.degenerate_ratio: bad value 'x' (not a number)");
  }
  EXPECT_THROW(keys.AddRetired("correlator.rounds", "a key of today"), Error);
}

TEST(ConfigFile, ErrorsNameTheFileAndTheLine) {
  EXPECT_EQ(ApplyError("# c\n\ncorrelator.roundz = 3\n"),
            "a.cfg:3: unknown key 'correlator.roundz'");
  EXPECT_EQ(ApplyError("use_prior = true\nuse_prior = false\n"),
            "a.cfg:2: duplicate key 'use_prior'");
  EXPECT_EQ(ApplyError("correlator.rounds\n"), "a.cfg:1: expected key = value");
  EXPECT_EQ(ApplyError(" = 3\n"), "a.cfg:1: expected key = value");
  EXPECT_EQ(ApplyError("map.cell_size_m = 1\x01\n"), "a.cfg:1: control character 0x01");
  EXPECT_EQ(ApplyError(std::string("map.cell_size_m = 1\0", 20) + "\n"),
            "a.cfg:1: control character 0x00");
  EXPECT_EQ(ApplyError("x = " + std::string(limits::kMaxLineBytes, '1')),
            "a.cfg:1: line longer than 1048576 bytes");
  EXPECT_EQ(ApplyError("correlator.rounds = 4294967297\n"),
            "a.cfg:1: correlator.rounds: bad value '4294967297' (out of the range of an integer "
            "[-2147483648, 2147483647])");
  EXPECT_EQ(ApplyError("correlator.initial_gate_m = inf\n"),
            "a.cfg:1: correlator.initial_gate_m: bad value 'inf' (not a finite number)");
  EXPECT_EQ(ApplyError("use_prior = yes\n"),
            "a.cfg:1: use_prior: bad value 'yes' (expected true or false)");
  EXPECT_EQ(ApplyError("correlator.matcher = icp\n"),
            "a.cfg:1: correlator.matcher: bad value 'icp' (expected segment-segment, segment-point "
            "or point-point)");
  // CRLF line ends and comments after values are fine.
  EXPECT_EQ(ApplyError("correlator.rounds = 3 # three\r\nuse_prior = false\r\n"), "no error");
}

TEST(ConfigFile, RangeViolationsNameTheFileTheLineAndTheKey) {
  EXPECT_EQ(ApplyError("# c\ncorrelator.rounds = 0\n"),
            "a.cfg:2: correlator.rounds: CorrelatorParams.rounds = 0: must be >= 1");
  EXPECT_EQ(ApplyError("map.cell_size_m = 1e-4\n"),
            "a.cfg:1: map.cell_size_m: MapParams.cell_size_m = 0.0001: must be in [0.1, 1e6)");
  // A rule between two fields: the line of the one the file set.
  EXPECT_EQ(ApplyError("use_prior = true\ncorrelator.initial_gate_m = 0.1\n"),
            "a.cfg:2: correlator.final_gate_m: CorrelatorParams.final_gate_m = 0.15: must be in "
            "(0, initial_gate_m]");
  // Every violation, each with its own line.
  EXPECT_EQ(ApplyError("segmenter.iepf.noise_alpha = 1\nmotion.max_jump_m = 0\n"),
            "a.cfg:1: segmenter.iepf.noise_alpha: IepfParams.noise_alpha = 1: must be in [0, 1)\n"
            "a.cfg:2: motion.max_jump_m: MotionModelParams.max_jump_m = 0: must be > 0");
}

TEST(ConfigFile, EveryNumberKeyNamesTheFieldItsViolationsCarry) {
  MapperParams defaults;
  ConfigKeys probe;
  probe.Add("", defaults);
  int numbers = 0;
  for (const params::ConfigKey& k : probe.keys()) {
    if (k.type != "number" && k.type != "integer") continue;
    ++numbers;
    MapperParams p;
    ConfigKeys keys;
    keys.Add("", p);
    for (const char* alg : {"sef", "lt", "iepf"}) {
      if (k.key.rfind(std::string("segmenter.") + alg + ".", 0) == 0) {
        keys.Apply(std::string("segmenter.algorithm = ") + alg + "\n", "a.cfg");
      }
    }
    const std::string text = k.key + (k.type == "integer" ? " = -1000000000\n" : " = -1e9\n");
    try {
      keys.Apply(text, "b.cfg");
      keys.ThrowIfInvalid(p.Validate());
      ADD_FAILURE() << k.key << " = -1e9 is valid";
    } catch (const ParseError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("b.cfg:1: " + k.key + ": " + k.field + " = ", 0), 0u)
          << e.what();
    }
  }
  EXPECT_GT(numbers, 70);
}

TEST(ConfigFile, ThePrintedConfigReadsBackToTheSameParameters) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  MapperParams p;
  ConfigKeys keys;
  keys.Add("", p);
  for (const params::ConfigKey& k : keys.keys()) {  // every number off its default
    if (k.type == "number") {
      double v = 0.0;
      ASSERT_EQ(params::ParseNumber(k.get(), v), "");
      ASSERT_EQ(k.set(params::FormatNumber(v == 0.0 ? u(rng) : v * u(rng))), "") << k.key;
    } else if (k.type == "integer") {
      ASSERT_EQ(k.set(std::to_string(std::uniform_int_distribution<int>(1, 1 << 30)(rng))), "");
    } else if (k.type == "true or false") {
      ASSERT_EQ(k.set(k.get() == "true" ? "false" : "true"), "");
    }
  }
  ASSERT_EQ(keys.Set("correlator.matcher", "point-point"), "");
  const std::string printed = keys.Print();
  MapperParams q;
  ConfigKeys read;
  read.Add("", q);
  read.Apply(printed, "printed.cfg");
  EXPECT_EQ(read.Print(), printed);
  EXPECT_EQ(q.correlator.matcher, Matcher::kPointPoint);
  EXPECT_EQ(q.map.merge_angle_rad, p.map.merge_angle_rad);
  EXPECT_EQ(q.segmenter.sef.breakpoint.lambda_rad, p.segmenter.sef.breakpoint.lambda_rad);
  EXPECT_EQ(q.motion.step_jump_factor, p.motion.step_jump_factor);
  EXPECT_EQ(q.retry_below_fraction, p.retry_below_fraction);
  EXPECT_EQ(q.use_prior, p.use_prior);
  EXPECT_NE(q.use_prior, MapperParams{}.use_prior);
}

/// The text between `<!-- generated from <what>: begin -->` and its end marker in
/// docs/parameters.md, or "(markers missing)".
std::string DocSection(const std::string& what) {
  std::ifstream in(std::string(NAVMAP_DOCS_DIR) + "/parameters.md");
  std::stringstream doc;
  doc << in.rdbuf();
  const std::string begin = "<!-- generated from " + what + ": begin -->\n",
                    end = "<!-- generated from " + what + ": end -->";
  const std::size_t b = doc.str().find(begin), e = doc.str().find(end);
  if (b == std::string::npos || e == std::string::npos) return "(markers missing)";
  return doc.str().substr(b + begin.size(), e - b - begin.size());
}

/// The fields of S's table as a Markdown table, nested structs with a name of their own left
/// to their own tables.
template <typename S>
std::string FieldTable() {
  S s;
  ConfigKeys keys;
  params::ForEachField<S>([&](const auto& f) {
    using F = std::decay_t<decltype(f)>;
    if constexpr (params::IsNested<F>::value) {
      if constexpr (params::Table<std::decay_t<decltype(s.*f.member)>>::kName != nullptr) return;
    }
    keys.AddField("", s, f);
  });
  return keys.Markdown("field");
}

/// The config keys of S's fields, `prefix` first, as docs/parameters.md has them between the
/// markers of `section`.
template <typename S>
void ExpectKeysSection(const std::string& section, const std::string& prefix) {
  S p;
  ConfigKeys keys;
  keys.Add(prefix, p);
  const std::string table = keys.Markdown();
  EXPECT_EQ(DocSection(section), table)
      << "docs/parameters.md is out of date; the table between the markers of " << section
      << " should be:\n"
      << table;
}

TEST(ConfigDocs, ParametersMdListsEveryKeyAsTheTablesSay) {
  ExpectKeysSection<MapperParams>("the parameter tables", "");
}

TEST(ConfigDocs, ParametersMdListsTheLoopClosureKeys) {
  ExpectKeysSection<LoopClosureParams>("the loop closure's keys", "loops.");
}

TEST(ConfigDocs, ParametersMdListsTheFieldsOfTheOtherStructs) {
  const std::vector<std::pair<std::string, std::string>> tables = {
      {"ClockSyncParams", FieldTable<live::ClockSyncParams>()},
      {"OdometryBufferParams", FieldTable<live::OdometryBufferParams>()},
      {"LiveTrackerParams", FieldTable<live::LiveTrackerParams>()},
      {"ColaParserParams", FieldTable<live::ColaParserParams>()},
      {"Lms2xxParserParams", FieldTable<live::Lms2xxParserParams>()},
      {"SimSensorParams", FieldTable<sim::SimSensorParams>()},
      {"RelationsParams", FieldTable<eval::RelationsParams>()},
      {"SensorOverrides", FieldTable<io::SensorOverrides>()}};
  for (const auto& [name, table] : tables) {
    EXPECT_EQ(DocSection("Table<" + name + ">"), table)
        << "docs/parameters.md is out of date; between the markers of Table<" << name
        << "> should be:\n"
        << table;
  }
}

}  // namespace
}  // namespace navmap
