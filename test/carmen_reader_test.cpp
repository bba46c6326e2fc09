/// @file
/// Tests of the CARMEN reader: the real CARMEN logs of ../shared/data (skipped when that folder
/// is absent) and generated logs with every kind of corruption.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/io/log_reader.hpp"
#include "support/log_files.hpp"

namespace navmap::io {
namespace {

using namespace navmap_test;  // NOLINT(google-build-using-namespace): the shared helpers

// ---------------------------------------------------------------------------------------------
// Real CARMEN logs

TEST(CarmenLogTest, MitCsailReadsAllScansWithNoReturnAsMaxRange) {
  const std::string path = SharedLog("mit-csail/mit-csail.clf");
  if (path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  EXPECT_EQ(DetectFormat(path), LogFormat::kCarmen);
  const auto reader = OpenLog(path);
  EXPECT_EQ(reader->format(), LogFormat::kCarmen);
  Scan scan;
  long scans = 0;
  long max_range_beams = 0;
  double first_stamp = 0.0;
  double last_stamp = 0.0;
  bool stamps_increase = true;
  while (reader->Next(scan)) {
    ASSERT_EQ(scan.size(), 361u) << "scan " << scans;
    if (scans == 0) {
      first_stamp = scan.stamp_s;
      EXPECT_EQ(scan.source, "FLASER");
      EXPECT_NEAR(scan.angles_rad.front(), -kPi / 2, 1e-12);
      EXPECT_NEAR(scan.angles_rad.back(), kPi / 2, 1e-12);
      EXPECT_TRUE(AnglesIncrease(scan));
      EXPECT_NEAR(scan.sensor.angular_resolution_rad, kPi / 360, 1e-12);
      // FLASER states neither: 81.91 is the top of SICK's reserved band, and the noise is
      // estimated from the scans (a SICK LMS: about a centimetre).
      EXPECT_DOUBLE_EQ(scan.sensor.max_range_m, 81.83);
      EXPECT_GT(scan.sensor.range_noise_m, 0.004);
      EXPECT_LT(scan.sensor.range_noise_m, 0.02);
      EXPECT_DOUBLE_EQ(scan.ranges_m[0], 1.40);
      ASSERT_TRUE(scan.T_odom_robot.has_value());
      EXPECT_DOUBLE_EQ(scan.T_odom_robot->x(), 576.536523);
      EXPECT_DOUBLE_EQ(scan.T_odom_robot->y(), 0.106594);
      EXPECT_DOUBLE_EQ(scan.T_odom_robot->theta(), -2.255213);
      EXPECT_DOUBLE_EQ(scan.T_robot_sensor.x(), 0.0);
    } else {
      stamps_increase = stamps_increase && scan.stamp_s > last_stamp;
    }
    last_stamp = scan.stamp_s;
    max_range_beams += CountStatus(scan, BeamStatus::kMaxRange);
    ++scans;
  }
  const ReadDiagnostics& d = reader->diagnostics();
  SCOPED_TRACE(Describe(d));
  EXPECT_EQ(scans, 1988);
  EXPECT_EQ(d.scans, 1988);
  EXPECT_EQ(d.records, 1991);
  EXPECT_EQ(d.ignored.at("#"), 3);
  EXPECT_EQ(d.corrupt, 0);
  EXPECT_FALSE(d.truncated);
  EXPECT_NEAR(first_stamp, 1134864629.895, 1e-3);
  EXPECT_NEAR(last_stamp, 1134865053.892, 1e-3);
  EXPECT_TRUE(stamps_increase);
  // Every 81.91 in the log (23,711 of them) and nothing else.
  EXPECT_EQ(max_range_beams, 23711);
  const SensorReport& sensor = reader->sensor_report();
  ASSERT_TRUE(sensor.no_return_code_m.has_value());
  EXPECT_DOUBLE_EQ(*sensor.no_return_code_m, 81.83);
  EXPECT_EQ(sensor.no_return_rule, "SICK reserved band");
  EXPECT_EQ(sensor.max_range_source, ValueSource::kInferred);
  EXPECT_EQ(sensor.range_noise_source, ValueSource::kInferred);
  EXPECT_EQ(sensor.no_return_beams, 23711);
  EXPECT_EQ(sensor.timestamps, TimestampStatus::kIncreasing);
}

TEST(CarmenLogTest, LaserazosNaNReadingsAreNotFiniteBeams) {
  const std::string path = SharedLog("laserazos/laserazosSM3.log");
  if (path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  EXPECT_EQ(DetectFormat(path), LogFormat::kCarmen);
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  ASSERT_EQ(log.scans.size(), 778u);
  EXPECT_EQ(d.corrupt, 0);
  long not_finite = 0;
  for (const Scan& scan : log.scans) {
    ASSERT_EQ(scan.size(), 361u);
    EXPECT_TRUE(scan.T_odom_robot.has_value());
    // This log writes 0 as ipc_timestamp (and its name as logger_timestamp).
    EXPECT_EQ(scan.stamp_s, 0.0);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      if (scan.status[i] != BeamStatus::kNotFinite) continue;
      ++not_finite;
      EXPECT_TRUE(std::isnan(scan.ranges_m[i]));
    }
  }
  EXPECT_EQ(not_finite, 19234);
}

TEST(CarmenLogTest, CorrectedGzipLogCountsInterleavedMessages) {
  const std::string path = SharedLog("corrected/csail-corrected.log.gz");
  if (path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  EXPECT_EQ(DetectFormat(path), LogFormat::kCarmen);
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  ASSERT_EQ(log.scans.size(), 406u);
  EXPECT_EQ(d.records, 3327);
  EXPECT_EQ(d.odometry, 2394);
  EXPECT_EQ(d.ignored.at("#"), 2);
  EXPECT_EQ(d.ignored.at("PARAM"), 119);
  EXPECT_EQ(d.ignored.at("NEFF"), 406);
  EXPECT_EQ(d.ignored.size(), 3u);
  EXPECT_EQ(d.corrupt, 0);
  EXPECT_FALSE(d.truncated);
  for (const Scan& scan : log.scans) {
    ASSERT_EQ(scan.size(), 361u);
    // PARAM robot_front_laser_max 50 precedes every scan.
    EXPECT_DOUBLE_EQ(scan.sensor.max_range_m, 50.0);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      if (scan.ranges_m[i] == 81.91) {
        EXPECT_EQ(scan.status[i], BeamStatus::kMaxRange);
      }
    }
  }
}

TEST(CarmenLogTest, CompleteLastLineWithoutNewlineIsNotTruncated) {
  const std::string path = SharedLog("corrected/freiburg-101-corrected.log.gz");
  if (path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  ASSERT_EQ(log.scans.size(), 292u);
  EXPECT_EQ(log.scans.front().size(), 360u);
  EXPECT_DOUBLE_EQ(log.scans.front().sensor.max_range_m, 80.99);
  EXPECT_EQ(d.records, 5324);
  EXPECT_EQ(d.odometry, 4569);
  EXPECT_EQ(d.ignored.at("#"), 3);  // including "#PARAM ..."
  EXPECT_EQ(d.ignored.at("PARAM"), 168);
  EXPECT_EQ(d.ignored.at("NEFF"), 292);
  EXPECT_EQ(d.corrupt, 0);
  EXPECT_FALSE(d.truncated);
}

TEST_F(IoFileTest, TruncatedGzipLogIsFlaggedTruncated) {
  const std::string source = SharedLog("corrected/csail-corrected.log.gz");
  if (source.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  const std::string path = WritePrefix("half.log.gz", source, 0.5);
  EXPECT_EQ(DetectFormat(path), LogFormat::kCarmen);
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  EXPECT_GT(log.scans.size(), 100u);
  EXPECT_LT(log.scans.size(), 406u);
  EXPECT_TRUE(d.truncated);
  EXPECT_EQ(d.corrupt, 1);
  ASSERT_EQ(d.messages.size(), 1u);
  // Either the cut last line is corrupt, or (cut after a parsable line) the stream error is
  // reported on the line after the last one.
  const std::string& message = d.messages[0];
  ASSERT_EQ(message.rfind(path + ":", 0), 0u) << message;
  const long line = std::strtol(message.c_str() + path.size() + 1, nullptr, 10);
  EXPECT_TRUE(line == d.records || line == d.records + 1) << message;
}

// ---------------------------------------------------------------------------------------------
// Generated CARMEN logs

/// Six corrupt lines (3, 5, 7, 8, 13 and the unterminated 14) among good and ignored ones.
std::string CorruptLog() {
  const std::vector<std::string> five = {"1", "2", "3", "4", "5"};
  return "# generated\n" +                                  // 1
         Flaser(five, "10") +                               // 2
         Flaser({"1", "2", "1.2x", "4", "5"}, "10.5") +     // 3 bad number
         Flaser(five, "11") +                               // 4
         "FLASER 5 1 2 3 4 1 2 0.5 1 2 0.5 11.5 host 0\n" + // 5 wrong count
         "\n" +                                             // 6
         "FLASER 5 1 2\n" +                                 // 7 missing fields
         "ODOM 1 2\n" +                                     // 8 missing fields
         Flaser(five, "12") +                               // 9
         "SYNC a b\n" +                                     // 10
         "NEFF 30\n" +                                      // 11
         "PARAM robot_use_laser on nohost 0\n" +            // 12
         "3.5 4.5\n" +                                      // 13 not a message
         "FLASER 5 1 2 3";                                  // 14 cut
}

TEST_F(IoFileTest, EachKindOfCorruptionIsCountedAndTheGoodLinesStillRead) {
  const std::string path = Write("corrupt.log", CorruptLog());
  EXPECT_EQ(DetectFormat(path), LogFormat::kCarmen);
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  ASSERT_EQ(log.scans.size(), 3u);
  EXPECT_DOUBLE_EQ(log.scans[0].stamp_s, 10.0);
  EXPECT_DOUBLE_EQ(log.scans[1].stamp_s, 11.0);
  EXPECT_DOUBLE_EQ(log.scans[2].stamp_s, 12.0);
  EXPECT_EQ(log.scans[2].ranges_m, (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_EQ(d.records, 14);
  EXPECT_EQ(d.corrupt, 6);
  EXPECT_TRUE(d.truncated);
  EXPECT_EQ(d.odometry, 0);
  const std::map<std::string, long> ignored = {{"#", 1}, {"NEFF", 1}, {"PARAM", 1}, {"SYNC", 1}};
  EXPECT_EQ(d.ignored, ignored);
  ASSERT_EQ(d.messages.size(), 6u);
  const std::vector<std::pair<int, std::string>> expected = {
      {3, "FLASER: reading 2 is not a number: '1.2x'"},
      {5, "FLASER: 5 readings need 16 fields, found 15"},
      {7, "FLASER: 5 readings need 16 fields, found 4"},
      {8, "ODOM: expected 10 fields, found 3"},
      {13, "not a CARMEN message: '3.5'"},
      {14, "truncated last line: FLASER: 5 readings need 16 fields, found 5"}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto& [line, what] = expected[i];
    EXPECT_EQ(d.messages[i], path + ":" + std::to_string(line) + ": " + what);
  }
}

TEST_F(IoFileTest, StrictCarmenReaderThrowsAtTheFirstCorruptLine) {
  const std::string path = Write("corrupt.log", CorruptLog());
  ReaderOptions strict;
  strict.strict = true;
  const auto reader = OpenCarmenLog(path, strict);
  Scan scan;
  ASSERT_TRUE(reader->Next(scan));
  EXPECT_DOUBLE_EQ(scan.stamp_s, 10.0);
  try {
    reader->Next(scan);
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(std::string(e.what()), path + ":3: FLASER: reading 2 is not a number: '1.2x'");
  }
  // A caller may go on after the error: the next good line, then the next error.
  ASSERT_TRUE(reader->Next(scan));
  EXPECT_DOUBLE_EQ(scan.stamp_s, 11.0);
  try {
    reader->Next(scan);
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 5);
  }
}

TEST_F(IoFileTest, StrictCarmenReaderThrowsAtATruncatedLastLine) {
  const std::string path = Write("cut.log", Flaser({"1", "2", "3"}, "1") + "FLASER 3 1 2");
  ReaderOptions strict;
  strict.strict = true;
  const auto reader = OpenLog(path, strict);
  Scan scan;
  ASSERT_TRUE(reader->Next(scan));
  try {
    reader->Next(scan);
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("truncated last line"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(reader->diagnostics().truncated);
}

TEST_F(IoFileTest, KeptMessagesAreCappedButAllCounted) {
  const std::string path = Write("corrupt.log", CorruptLog());
  ReaderOptions options;
  options.max_kept_messages = 2;
  const Contents log = ReadAll(path, options);
  EXPECT_EQ(log.diagnostics.corrupt, 6);
  ASSERT_EQ(log.diagnostics.messages.size(), 2u);
  EXPECT_EQ(log.diagnostics.messages[1].rfind(path + ":5: ", 0), 0u);
}

TEST_F(IoFileTest, NegativeMaxKeptMessagesIsRejected) {
  const std::string path = Write("good.log", Flaser({"1", "2"}, "1"));
  ReaderOptions options;
  options.max_kept_messages = -1;
  for (const auto open : {&OpenCarmenLog, &OpenMrptRawlog}) {
    try {
      open(path, options);
      FAIL() << "no InvalidArgument";
    } catch (const InvalidArgument& e) {
      ASSERT_EQ(e.violations().size(), 1u);
      EXPECT_EQ(e.violations()[0].field, "ReaderOptions.max_kept_messages");
      EXPECT_EQ(e.violations()[0].value, "-1");
      EXPECT_EQ(e.violations()[0].rule, "must be >= 0");
    }
  }
}

TEST_F(IoFileTest, SpecialReadingsAreClassifiedNotCorrupt) {
  const std::string path = Write("special.log", Flaser({"NaN", "nan", "-nan", "inf", "0", "-1",
                                                        "81.91", "5", "+2.5", "1e999"},
                                                       "1"));
  const Contents log = ReadAll(path);
  SCOPED_TRACE(Describe(log.diagnostics));
  EXPECT_EQ(log.diagnostics.corrupt, 0);
  ASSERT_EQ(log.scans.size(), 1u);
  const Scan& scan = log.scans[0];
  using S = BeamStatus;
  EXPECT_EQ(scan.status, (std::vector<S>{S::kNotFinite, S::kNotFinite, S::kNotFinite,
                                          S::kNotFinite, S::kNonPositive, S::kNonPositive,
                                          S::kMaxRange, S::kValid, S::kValid, S::kNotFinite}));
  EXPECT_TRUE(std::isnan(scan.ranges_m[0]));
  EXPECT_DOUBLE_EQ(scan.ranges_m[8], 2.5);
  EXPECT_NEAR(scan.angles_rad[1] - scan.angles_rad[0], kPi / 9, 1e-12);
}

TEST_F(IoFileTest, FlaserOf180Or360ReadingsKeepsCarmensSpacing) {
  // CARMEN (carmen_laser_get_angle_increment) and GMapping read 180 / 360 readings as a 181 /
  // 361-beam SICK scan without its last beam: 1 / 0.5 deg from -90 deg; other counts cover 180.
  struct Case {
    std::size_t n;
    double increment_rad;
  };
  for (const Case c : {Case{180, kPi / 180}, Case{360, kPi / 360}, Case{181, kPi / 180},
                       Case{361, kPi / 360}, Case{100, kPi / 99}}) {
    const std::vector<std::string> readings(c.n, "2.5");
    const Contents log = ReadAll(Write("n.log", Flaser(readings, "1")));
    ASSERT_EQ(log.scans.size(), 1u) << c.n;
    const Scan& scan = log.scans[0];
    EXPECT_NEAR(scan.angles_rad.front(), -kPi / 2, 1e-12) << c.n;
    EXPECT_NEAR(scan.angles_rad[1] - scan.angles_rad[0], c.increment_rad, 1e-12) << c.n;
    EXPECT_NEAR(scan.sensor.angular_resolution_rad, c.increment_rad, 1e-12) << c.n;
    EXPECT_NEAR(scan.angles_rad.back(), -kPi / 2 + static_cast<double>(c.n - 1) * c.increment_rad,
                1e-12) << c.n;
  }
}

TEST_F(IoFileTest, LaserMaxRangeParamsApplyToLaterScans) {
  const std::string text = Flaser({"12", "85"}, "1") +
                           "PARAM robot_front_laser_max 10 host 0\n" +
                           "PARAM robot_rear_laser_max 20 host 0\n" +
                           Flaser({"9.99", "10", "12"}, "2") +
                           "RLASER 3 19 20 25 1 2 0.5 1 2 0.5 3 host 3\n";
  const std::string path = Write("param.log", text);
  const Contents log = ReadAll(path);
  SCOPED_TRACE(Describe(log.diagnostics));
  ASSERT_EQ(log.scans.size(), 3u);
  using S = BeamStatus;
  // Before any PARAM the log states no limit, and 85 is no code (it does not repeat).
  EXPECT_EQ(log.scans[0].sensor.max_range_m, std::numeric_limits<double>::infinity());
  EXPECT_EQ(log.scans[0].status, (std::vector<S>{S::kValid, S::kValid}));
  EXPECT_DOUBLE_EQ(log.scans[1].sensor.max_range_m, 10.0);
  EXPECT_EQ(log.scans[1].status, (std::vector<S>{S::kValid, S::kMaxRange, S::kMaxRange}));
  EXPECT_EQ(log.scans[2].source, "RLASER");
  EXPECT_DOUBLE_EQ(log.scans[2].sensor.max_range_m, 20.0);
  EXPECT_EQ(log.scans[2].status, (std::vector<S>{S::kValid, S::kMaxRange, S::kMaxRange}));
  EXPECT_EQ(log.diagnostics.ignored.at("PARAM"), 2);
}

TEST_F(IoFileTest, ScanWithoutOdometryTakesTheLatestOdomPose) {
  const std::string path =
      Write("odom.log", Flaser({"1", "2"}, "1", "nan nan nan") + "ODOM 3 4 1.0 0 0 0 5 host 5\n" +
                            Flaser({"1", "2"}, "6", "nan nan nan") + Flaser({"1", "2"}, "7"));
  const Contents log = ReadAll(path);
  SCOPED_TRACE(Describe(log.diagnostics));
  ASSERT_EQ(log.scans.size(), 3u);
  EXPECT_EQ(log.diagnostics.odometry, 1);
  EXPECT_FALSE(log.scans[0].T_odom_robot.has_value());
  ASSERT_TRUE(log.scans[1].T_odom_robot.has_value());
  EXPECT_DOUBLE_EQ(log.scans[1].T_odom_robot->x(), 3.0);
  EXPECT_DOUBLE_EQ(log.scans[1].T_odom_robot->y(), 4.0);
  EXPECT_DOUBLE_EQ(log.scans[1].T_odom_robot->theta(), 1.0);
  ASSERT_TRUE(log.scans[2].T_odom_robot.has_value());
  EXPECT_DOUBLE_EQ(log.scans[2].T_odom_robot->x(), 1.0);  // its own odometry fields
}

TEST_F(IoFileTest, RobotLaser1CarriesItsOwnGeometryAndMounting) {
  // 5 readings from -1 rad every 0.5 rad, max 30 m, 2 remissions; laser at (1, 2, 0.5) and
  // robot at (0.8, 2, 0.3) in the odometry frame.
  const std::string good =
      "ROBOTLASER1 0 -1.0 2.0 0.5 30 0.02 0 5 1 2 30 4 5 2 0.1 0.2 "
      "1.0 2.0 0.5 0.8 2.0 0.3 0.1 0.05 1 0.5 0.2 123.25 host 124\n";
  const std::string bad_remissions =
      "ROBOTLASER1 0 -1.0 2.0 0.5 30 0.02 0 5 1 2 30 4 5 3 0.1 0.2 "
      "1.0 2.0 0.5 0.8 2.0 0.3 0.1 0.05 1 0.5 0.2 124.25 host 125\n";
  const std::string path = Write("robotlaser.log", good + bad_remissions);
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  ASSERT_EQ(log.scans.size(), 1u);
  const Scan& scan = log.scans[0];
  EXPECT_EQ(scan.source, "ROBOTLASER1");
  ASSERT_EQ(scan.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(scan.angles_rad[i], -1.0 + 0.5 * static_cast<double>(i), 1e-12);
  }
  EXPECT_DOUBLE_EQ(scan.sensor.max_range_m, 30.0);
  EXPECT_DOUBLE_EQ(scan.sensor.range_noise_m, 0.02);
  EXPECT_DOUBLE_EQ(scan.sensor.angular_resolution_rad, 0.5);
  EXPECT_EQ(scan.status[2], BeamStatus::kMaxRange);
  EXPECT_EQ(CountStatus(scan, BeamStatus::kValid), 4);
  EXPECT_DOUBLE_EQ(scan.stamp_s, 123.25);
  ASSERT_TRUE(scan.T_odom_robot.has_value());
  EXPECT_DOUBLE_EQ(scan.T_odom_robot->x(), 0.8);
  EXPECT_DOUBLE_EQ(scan.T_odom_robot->theta(), 0.3);
  // T_robot_sensor = robot^-1 * laser: composing it back gives the laser pose.
  const Pose2 T_odom_laser = *scan.T_odom_robot * scan.T_robot_sensor;
  EXPECT_NEAR(T_odom_laser.x(), 1.0, 1e-12);
  EXPECT_NEAR(T_odom_laser.y(), 2.0, 1e-12);
  EXPECT_NEAR(T_odom_laser.theta(), 0.5, 1e-12);
  EXPECT_NEAR(scan.T_robot_sensor.theta(), 0.2, 1e-12);
  EXPECT_NEAR(scan.T_robot_sensor.translation().norm(), 0.2, 1e-12);
  EXPECT_EQ(d.corrupt, 1);
  ASSERT_EQ(d.messages.size(), 1u);
  EXPECT_EQ(d.messages[0],
            path + ":2: ROBOTLASER1: 5 readings and 3 remissions need 32 fields, found 31");
}

TEST_F(IoFileTest, LinesLongerThanTheReadBufferAreWhole) {
  std::vector<std::string> readings(30000, "12.345");
  readings.back() = "7.5";
  const std::string path = Write("long.log", Flaser(readings, "1") + Flaser({"1", "2"}, "2"));
  const Contents log = ReadAll(path);
  SCOPED_TRACE(Describe(log.diagnostics));
  ASSERT_EQ(log.scans.size(), 2u);
  ASSERT_EQ(log.scans[0].size(), 30000u);
  EXPECT_DOUBLE_EQ(log.scans[0].ranges_m.back(), 7.5);
  EXPECT_NEAR(log.scans[0].angles_rad.back(), kPi / 2, 1e-12);
  EXPECT_EQ(log.scans[1].size(), 2u);
}

TEST_F(IoFileTest, CrlfLineEndingsAreAccepted) {
  std::string text = Flaser({"1", "2", "3"}, "1") + Flaser({"1", "2", "3"}, "2");
  for (std::size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at + 2)) {
    text.insert(at, "\r");
  }
  const Contents log = ReadAll(Write("crlf.log", text));
  SCOPED_TRACE(Describe(log.diagnostics));
  EXPECT_EQ(log.scans.size(), 2u);
  EXPECT_EQ(log.diagnostics.corrupt, 0);
}

TEST_F(IoFileTest, StrayControlCharacterAfterTheFirstLineIsStillCarmen) {
  const std::string path =
      Write("stray.log", Flaser({"1", "2"}, "1") + "FLASER 2 1 \x01 1 2 0.5 1 2 0.5 2 host 2\n" +
                             Flaser({"1", "2"}, "3"));
  EXPECT_EQ(DetectFormat(path), LogFormat::kCarmen);
  const Contents log = ReadAll(path);
  SCOPED_TRACE(Describe(log.diagnostics));
  EXPECT_EQ(log.scans.size(), 2u);
  ASSERT_EQ(log.diagnostics.messages.size(), 1u);
  EXPECT_EQ(log.diagnostics.messages[0], path + ":2: FLASER: reading 1 is not a number: '?'");
}

}  // namespace
}  // namespace navmap::io
