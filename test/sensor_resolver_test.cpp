/// @file
/// Tests of the sensor-model resolution of OpenLog (src/io/sensor_resolver.cpp): no-return codes
/// found in the data, stated limits checked against it, the range noise estimated, timestamps
/// classified, the user's overrides winning. Logs are generated from simulated scans of known
/// worlds, written as CARMEN FLASER lines with centimetre readings as real logs are; the real
/// logs of ../shared/data are used where present.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "navmap/scan/range_noise.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::io {
namespace {

namespace fs = std::filesystem;

/// How a generated log writes its readings.
struct LogSpec {
  double sigma_m = 0.01;             ///< range noise of the readings
  double far_range_m = 1e9;          ///< beyond this range the noise is far_sigma_m
  double far_sigma_m = -1.0;         ///< < 0: sigma_m
  double dropout_probability = 0.03; ///< beams written as the code
  std::string code = "81.91";        ///< the no-return code, as written
  double max_echo_m = 1e9;           ///< echoes beyond are written as the code too
  int scans = 60;
  std::string param;                 ///< a PARAM line before the scans, if any
  std::string stamp = "";            ///< a fixed stamp; "" gives 0.2 s steps
  std::uint64_t seed = 1;
};

class SensorResolverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("navmap_resolver_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A FLASER log of 361-beam scans of the L-shaped office (walls 1-15 m away), the robot
  /// moving along free poses.
  std::string Write(const std::string& name, const LogSpec& spec, const sim::World& world) {
    sim::SimSensorParams sensor = sim::SickPls();
    sensor.range_noise_m = sensor.far_range_noise_m = spec.sigma_m;
    if (spec.far_sigma_m >= 0.0) sensor.far_range_noise_m = spec.far_sigma_m;
    sensor.far_range_m = spec.far_range_m;
    sensor.max_range_m = 80.0;
    const sim::Simulator simulator(sensor);
    const auto poses = sim::SampleFreePoses(world, spec.scans, spec.seed);
    std::mt19937_64 rng(spec.seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const std::string path = (dir_ / name).string();
    std::ofstream out(path);
    if (!spec.param.empty()) out << spec.param << "\n";
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const sim::SimulatedScan s = simulator.Simulate(world, poses[k], spec.seed * 1000 + k);
      out << "FLASER " << s.scan.size();
      for (std::size_t i = 0; i < s.scan.size(); ++i) {
        const double r = s.scan.ranges_m[i];
        const bool no_echo = !s.truth[i].echo || r >= spec.max_echo_m ||
                             uniform(rng) < spec.dropout_probability;
        char buf[32];
        std::snprintf(buf, sizeof buf, " %.2f", r);
        out << (no_echo ? " " + spec.code : std::string(buf));
      }
      const Pose2& p = poses[k];
      char tail[200];
      const std::string stamp = spec.stamp.empty() ? std::to_string(100.0 + 0.2 * static_cast<double>(k)) : spec.stamp;
      std::snprintf(tail, sizeof tail, " %.6f %.6f %.6f %.6f %.6f %.6f %s host %s\n", p.x(), p.y(),
                    p.theta(), p.x(), p.y(), p.theta(), stamp.c_str(), stamp.c_str());
      out << tail;
    }
    return path;
  }

  fs::path dir_;
};

struct Read {
  std::vector<Scan> scans;
  SensorReport report;
};

Read ReadAll(const std::string& path, const ReaderOptions& options = {}) {
  const auto reader = OpenLog(path, options);
  Read r;
  Scan scan;
  while (reader->Next(scan)) r.scans.push_back(scan);
  r.report = reader->sensor_report();
  return r;
}

/// Beams that are valid points with exactly `value` as their reading.
long ValidAt(const std::vector<Scan>& scans, double value) {
  long n = 0;
  for (const Scan& s : scans) {
    for (std::size_t i = 0; i < s.size(); ++i) n += s.valid(i) && s.ranges_m[i] == value ? 1 : 0;
  }
  return n;
}

TEST_F(SensorResolverTest, NoReturnCodesAreFoundInTheData) {
  // Codes above every echo: SICK's band, an int16 in mm, round values of other loggers.
  struct Case {
    std::string code;
    double expected_m;
    const char* rule;
  };
  const Case cases[] = {{"81.91", 81.83, "SICK reserved band"},
                        {"81.83", 81.83, "SICK reserved band"},
                        {"32.767", 32.767, "repeated maximum"},
                        {"30.0", 30.0, "repeated maximum"},
                        {"50", 50.0, "repeated maximum"}};
  for (const Case& c : cases) {
    LogSpec spec;
    spec.code = c.code;
    const std::string path = Write("code.log", spec, sim::LShapedOfficeWorld());
    const Read r = ReadAll(path);
    SCOPED_TRACE("code " + c.code);
    ASSERT_TRUE(r.report.no_return_code_m.has_value());
    EXPECT_DOUBLE_EQ(*r.report.no_return_code_m, c.expected_m);
    EXPECT_EQ(r.report.no_return_rule, c.rule);
    EXPECT_EQ(r.report.no_return_code_from_scan, 0);
    EXPECT_EQ(r.report.max_range_source, ValueSource::kInferred);
    EXPECT_EQ(ValidAt(r.scans, std::stod(c.code)), 0);
    EXPECT_GT(r.report.no_return_beams, 0.02 * 60 * 361);
  }
}

TEST_F(SensorResolverTest, ACodeWithinTheRangeOfTheEchoesIsFoundAtTheTop) {
  // A short-range scanner (5.6 m) that writes its maximum for every beam beyond it.
  LogSpec spec;
  spec.code = "5.60";
  spec.max_echo_m = 5.6;
  const Read r = ReadAll(Write("short.log", spec, sim::LShapedOfficeWorld()));
  ASSERT_TRUE(r.report.no_return_code_m.has_value());
  EXPECT_DOUBLE_EQ(*r.report.no_return_code_m, 5.6);
  EXPECT_EQ(ValidAt(r.scans, 5.6), 0);
}

TEST_F(SensorResolverTest, ZeroCodesAreNeverPoints) {
  LogSpec spec;
  spec.code = "0";
  const Read r = ReadAll(Write("zero.log", spec, sim::LShapedOfficeWorld()));
  EXPECT_FALSE(r.report.no_return_code_m.has_value());
  long zero = 0, zero_valid = 0;
  for (const Scan& s : r.scans) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      zero += s.ranges_m[i] == 0.0;
      zero_valid += s.ranges_m[i] == 0.0 && s.valid(i);
    }
  }
  EXPECT_GT(zero, 500);
  EXPECT_EQ(zero_valid, 0);
}

TEST_F(SensorResolverTest, WallsThatReachTheTopAreNoCode) {
  // Every beam sees a wall (no dropouts, a closed room): the farthest readings are walls, with
  // noise, spread over many values, and must stay points.
  LogSpec spec;
  spec.dropout_probability = 0.0;
  spec.code = "nan";
  const Read r = ReadAll(Write("walls.log", spec, sim::LShapedOfficeWorld()));
  EXPECT_FALSE(r.report.no_return_code_m.has_value()) << *r.report.no_return_code_m;
  EXPECT_EQ(r.report.max_range_source, ValueSource::kDefault);
  EXPECT_EQ(r.report.no_return_beams, 0);
  // Also with no noise at all: a wall seen head-on at the top still spreads over several values.
  spec.sigma_m = 0.0;
  const Read exact = ReadAll(Write("exact.log", spec, sim::LShapedOfficeWorld()));
  EXPECT_FALSE(exact.report.no_return_code_m.has_value());
}

TEST_F(SensorResolverTest, AStatedLimitThatTheDataContradictsIsNotApplied) {
  LogSpec spec;
  spec.param = "PARAM robot_front_laser_max 5 host 0";
  const Read r = ReadAll(Write("param.log", spec, sim::LShapedOfficeWorld()));
  ASSERT_TRUE(r.report.contradicted_max_range_m.has_value());
  EXPECT_DOUBLE_EQ(*r.report.contradicted_max_range_m, 5.0);
  EXPECT_DOUBLE_EQ(r.report.max_range_m, 81.83);  // the code found instead
  ASSERT_FALSE(r.report.notes.empty());
  bool named = false;
  for (const std::string& n : r.report.notes) named = named || n.find("not applied") != std::string::npos;
  EXPECT_TRUE(named);
  long beyond = 0;
  for (const Scan& s : r.scans) {
    for (std::size_t i = 0; i < s.size(); ++i) beyond += s.valid(i) && s.ranges_m[i] > 5.0;
  }
  EXPECT_GT(beyond, 1000);
}

TEST_F(SensorResolverTest, AStatedLimitTheDataAgreesWithIsApplied) {
  LogSpec spec;
  spec.param = "PARAM robot_front_laser_max 50 host 0";
  const Read r = ReadAll(Write("param.log", spec, sim::LShapedOfficeWorld()));
  EXPECT_FALSE(r.report.contradicted_max_range_m.has_value());
  EXPECT_DOUBLE_EQ(r.report.max_range_m, 50.0);
  EXPECT_EQ(r.report.max_range_source, ValueSource::kLog);
}

// IEPF's and LT's thresholds grow by min(per_range, 3 g) per metre (ScanThreshold); the paper's
// per_range is 0.005. Noise that does not grow must lower that growth well below it; noise of
// 1 cm to 5 m and 3 cm beyond must keep it.
constexpr double kPaperGrowth = 0.005;

TEST_F(SensorResolverTest, TheRangeNoiseIsEstimatedWhenTheLogDoesNotStateIt) {
  for (const double sigma : {0.01, 0.03}) {
    LogSpec spec;
    spec.sigma_m = sigma;
    const Read r = ReadAll(Write("noise.log", spec, sim::LShapedOfficeWorld()));
    SCOPED_TRACE("sigma " + std::to_string(sigma));
    EXPECT_EQ(r.report.range_noise_source, ValueSource::kInferred);
    // Centimetre readings add sqrt(1/12) cm of quantisation noise.
    const double expected = std::sqrt(sigma * sigma + 0.01 * 0.01 / 12.0);
    EXPECT_NEAR(r.report.range_noise_m, expected, 0.25 * expected);
    EXPECT_DOUBLE_EQ(r.scans.front().sensor.range_noise_m, r.scans.back().sensor.range_noise_m);
    EXPECT_GT(r.report.range_noise_scans, 50);
    // The noise does not grow with range.
    EXPECT_EQ(r.report.range_noise_per_m_source, ValueSource::kInferred);
    EXPECT_GE(r.report.range_noise_per_m, 0.0);
    EXPECT_LT(3.0 * r.report.range_noise_per_m, 0.5 * kPaperGrowth);
    EXPECT_DOUBLE_EQ(r.scans.back().sensor.range_noise_per_m, r.report.range_noise_per_m);
  }
}

TEST_F(SensorResolverTest, TheRangeNoiseGrowthIsEstimatedFromTheData) {
  LogSpec step;
  step.sigma_m = 0.01;
  step.far_range_m = 5.0;
  step.far_sigma_m = 0.03;
  step.scans = 120;
  const Read r = ReadAll(Write("step.log", step, sim::LShapedOfficeWorld()));
  EXPECT_EQ(r.report.range_noise_per_m_source, ValueSource::kInferred);
  EXPECT_GE(3.0 * r.report.range_noise_per_m, kPaperGrowth);
  // g r alone reaches the far noise by 15 m.
  EXPECT_GE(r.report.range_noise_per_m * 15.0, 0.03);
}

TEST_F(SensorResolverTest, TheUsersValuesWin) {
  LogSpec spec;
  ReaderOptions options;
  options.sensor.max_range_m = 10.0;
  options.sensor.min_range_m = 0.5;
  options.sensor.range_noise_m = 0.02;
  options.sensor.range_noise_per_m = 0.002;
  options.sensor.fov_rad = 3.14159265358979323846;  // the CARMEN default, given explicitly
  options.sensor.T_robot_sensor = Pose2(0.3, 0.0, 0.0);
  const Read r = ReadAll(Write("flags.log", spec, sim::LShapedOfficeWorld()), options);
  EXPECT_EQ(r.report.max_range_source, ValueSource::kFlag);
  EXPECT_EQ(r.report.min_range_source, ValueSource::kFlag);
  EXPECT_EQ(r.report.range_noise_source, ValueSource::kFlag);
  EXPECT_EQ(r.report.range_noise_per_m_source, ValueSource::kFlag);
  EXPECT_EQ(r.report.fov_source, ValueSource::kFlag);
  EXPECT_EQ(r.report.sensor_pose_source, ValueSource::kFlag);
  for (const Scan& s : r.scans) {
    EXPECT_DOUBLE_EQ(s.sensor.max_range_m, 10.0);
    EXPECT_DOUBLE_EQ(s.sensor.range_noise_m, 0.02);
    EXPECT_DOUBLE_EQ(s.sensor.range_noise_per_m, 0.002);
    EXPECT_DOUBLE_EQ(s.T_robot_sensor.x(), 0.3);
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.valid(i)) {
        EXPECT_TRUE(s.ranges_m[i] >= 0.5 && s.ranges_m[i] < 10.0);
      }
    }
  }
}

TEST_F(SensorResolverTest, AFieldOfViewFlagSpreadsTheBeams) {
  LogSpec spec;
  ReaderOptions options;
  options.sensor.fov_rad = 100.0 * 3.14159265358979323846 / 180.0;
  const Read r = ReadAll(Write("fov.log", spec, sim::LShapedOfficeWorld()), options);
  const Scan& s = r.scans.front();
  EXPECT_NEAR(s.angles_rad.front(), -50.0 * 3.14159265358979323846 / 180.0, 1e-12);
  EXPECT_NEAR(s.angles_rad.back(), 50.0 * 3.14159265358979323846 / 180.0, 1e-12);
  EXPECT_NEAR(r.report.fov_rad, options.sensor.fov_rad.value(), 1e-12);
}

TEST_F(SensorResolverTest, BadOverridesAreRefusedWithTheirField) {
  ReaderOptions options;
  options.sensor.max_range_m = -1.0;
  options.sensor.range_noise_m = 0.0;
  options.infer_scans = 0;
  const std::string path = Write("bad.log", LogSpec{}, sim::LShapedOfficeWorld());
  try {
    OpenLog(path, options);
    FAIL() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    ASSERT_EQ(e.violations().size(), 3u) << e.what();
    EXPECT_EQ(e.violations()[0].field, "SensorOverrides.max_range_m");
    EXPECT_EQ(e.violations()[1].field, "SensorOverrides.range_noise_m");
    EXPECT_EQ(e.violations()[2].field, "ReaderOptions.infer_scans");
  }
}

TEST_F(SensorResolverTest, TimestampsAreClassified) {
  struct Case {
    std::string stamp;
    TimestampStatus status;
  };
  for (const Case& c : {Case{"0", TimestampStatus::kZero},
                        Case{"1134860000.000000", TimestampStatus::kConstant},
                        Case{"", TimestampStatus::kIncreasing}}) {
    LogSpec spec;
    spec.stamp = c.stamp;
    spec.scans = 10;
    const Read r = ReadAll(Write("stamps.log", spec, sim::LShapedOfficeWorld()));
    EXPECT_EQ(r.report.timestamps, c.status) << c.stamp;
  }
}

/// The path of a log in ../shared/data, or "" when it is absent.
std::string SharedLog(const std::string& relative) {
  const std::string path = std::string(NAVMAP_SHARED_DATA_DIR) + "/" + relative;
  return fs::is_regular_file(path) ? path : std::string();
}

TEST(SensorResolverRealLogs, CodesOfRealLogs) {
  struct Case {
    const char* log;
    double code_m;
    const char* rule;
    TimestampStatus stamps;
  };
  const Case cases[] = {
      {"corrected/aces-corrected.log.gz", 50.0, "repeated maximum", TimestampStatus::kIncreasing},
      {"corrected/csail-corrected.log.gz", 81.83, "SICK reserved band", TimestampStatus::kRepeated},
      {"mit-csail/mit-csail.clf", 81.83, "SICK reserved band", TimestampStatus::kIncreasing}};
  for (const Case& c : cases) {
    const std::string path = SharedLog(c.log);
    if (path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
    const Read r = ReadAll(path);
    SCOPED_TRACE(c.log);
    ASSERT_TRUE(r.report.no_return_code_m.has_value());
    EXPECT_DOUBLE_EQ(*r.report.no_return_code_m, c.code_m);
    EXPECT_EQ(r.report.no_return_rule, c.rule);
    EXPECT_EQ(r.report.timestamps, c.stamps);
    EXPECT_EQ(r.report.range_noise_source, ValueSource::kInferred);
    EXPECT_EQ(ValidAt(r.scans, c.code_m), 0);
    // No phantom arc: no valid reading within 1 cm below the code.
    long near_code = 0;
    for (const Scan& s : r.scans) {
      for (std::size_t i = 0; i < s.size(); ++i) {
        near_code += s.valid(i) && s.ranges_m[i] > c.code_m - 0.01;
      }
    }
    EXPECT_EQ(near_code, 0);
  }
}

}  // namespace
}  // namespace navmap::io
