/// @file
/// Tests of the MRPT rawlog reader: the rawlog shipped in data/, truncated and strict reading,
/// an unknown class.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/io/log_reader.hpp"
#include "support/log_files.hpp"

namespace navmap::io {
namespace {

using namespace navmap_test;  // NOLINT(google-build-using-namespace): the shared helpers

TEST(RawlogTest, EmbeddedLogReadsEveryScanWithMovingOdometry) {
  const std::string path = RawlogPath();
  EXPECT_EQ(DetectFormat(path), LogFormat::kMrptRawlog);
  const auto reader = OpenLog(path);
  EXPECT_EQ(reader->format(), LogFormat::kMrptRawlog);
  EXPECT_EQ(reader->path(), path);
  const Contents log = ReadAll(*reader);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));

  // 225 sensory frames, 224 odometry actions between them (449 entries). MRPT's
  // getActionObservationPairOrObservation yields 224 pairs because it drops the first frame,
  // which no action precedes; this reader keeps it.
  ASSERT_EQ(log.scans.size(), 225u);
  EXPECT_EQ(d.scans, 225);
  EXPECT_EQ(d.records, 449);
  EXPECT_EQ(d.odometry, 224);
  EXPECT_EQ(d.corrupt, 0);
  EXPECT_FALSE(d.truncated);
  EXPECT_TRUE(d.ignored.empty());
  EXPECT_TRUE(d.messages.empty());

  long max_range_beams = 0;
  double path_length_m = 0.0;
  double farthest_m = 0.0;
  for (std::size_t k = 0; k < log.scans.size(); ++k) {
    const Scan& scan = log.scans[k];
    SCOPED_TRACE("scan " + std::to_string(k));
    ASSERT_EQ(scan.size(), 361u);
    ASSERT_EQ(scan.angles_rad.size(), 361u);
    ASSERT_EQ(scan.status.size(), 361u);
    EXPECT_TRUE(AnglesIncrease(scan));
    EXPECT_NEAR(scan.angles_rad.front(), -kPi / 2, 1e-6);
    EXPECT_NEAR(scan.angles_rad.back(), kPi / 2, 1e-6);
    EXPECT_NEAR(scan.sensor.angular_resolution_rad, kPi / 360, 1e-8);
    EXPECT_DOUBLE_EQ(scan.sensor.max_range_m, 80.0);
    EXPECT_NEAR(scan.sensor.range_noise_m, 0.01, 1e-7);
    EXPECT_NEAR(scan.T_robot_sensor.x(), 0.78, 1e-6);
    EXPECT_EQ(scan.source, "CObservation2DRangeScan");
    ASSERT_TRUE(scan.T_odom_robot.has_value());
    if (k > 0) {
      EXPECT_GT(scan.stamp_s, log.scans[k - 1].stamp_s);
      path_length_m += (scan.T_odom_robot->translation() -
                        log.scans[k - 1].T_odom_robot->translation()).norm();
    }
    farthest_m = std::max(farthest_m, scan.T_odom_robot->translation().norm());
    max_range_beams += CountStatus(scan, BeamStatus::kMaxRange);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      if (scan.valid(i)) {
        EXPECT_LT(scan.ranges_m[i], 80.0);
      }
    }
  }
  // The first frame is the odometry origin; the robot then drives one loop in 59 s.
  EXPECT_DOUBLE_EQ(log.scans.front().T_odom_robot->x(), 0.0);
  EXPECT_DOUBLE_EQ(log.scans.front().T_odom_robot->theta(), 0.0);
  EXPECT_NEAR(log.scans.back().stamp_s - log.scans.front().stamp_s, 59.0, 1.5);
  EXPECT_GT(path_length_m, 10.0);
  EXPECT_GT(farthest_m, 3.0);
  // MRPT flags no-return beams invalid and stores 81.87..81.91 m for them, beyond maxRange.
  EXPECT_GT(max_range_beams, 1000);
}

TEST_F(IoFileTest, TruncatedRawlogReadsTheWholeEntriesThenReportsTheCut) {
  const std::string path = WritePrefix("half.rawlog", RawlogPath(), 0.5);
  EXPECT_EQ(DetectFormat(path), LogFormat::kMrptRawlog);
  const auto reader = OpenLog(path);
  testing::internal::CaptureStderr();
  const Contents log = ReadAll(*reader);
  const std::string printed = testing::internal::GetCapturedStderr();
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));

  EXPECT_EQ(printed, "") << "the library must not print";
  EXPECT_GT(log.scans.size(), 50u);
  EXPECT_LT(log.scans.size(), 225u);
  for (const Scan& scan : log.scans) EXPECT_EQ(scan.size(), 361u);
  EXPECT_TRUE(d.truncated);
  EXPECT_EQ(d.corrupt, 1);
  ASSERT_EQ(d.messages.size(), 1u);
  // The cut entry is the last one counted; entries are numbered from 0.
  const std::string prefix = path + ": corrupt record at offset ";
  EXPECT_EQ(d.messages[0].rfind(prefix, 0), 0u) << d.messages[0];
  EXPECT_NE(d.messages[0].find(" (entry " + std::to_string(d.records - 1) + "): "),
            std::string::npos)
      << d.messages[0];
  EXPECT_NE(d.messages[0].find("the file ends inside this object"), std::string::npos)
      << d.messages[0];
  // The end stays the end.
  Scan scan;
  EXPECT_FALSE(reader->Next(scan));
  EXPECT_EQ(reader->diagnostics().corrupt, 1);
}

TEST_F(IoFileTest, StrictRawlogReaderThrowsAtTheTruncatedEntry) {
  const std::string path = WritePrefix("half.rawlog", RawlogPath(), 0.5);
  const Contents lenient = ReadAll(path);
  const long cut_entry = lenient.diagnostics.records - 1;

  ReaderOptions strict;
  strict.strict = true;
  const auto reader = OpenLog(path, strict);
  Scan scan;
  std::size_t scans = 0;
  try {
    while (reader->Next(scan)) ++scans;
    FAIL() << "no ParseError; " << Describe(reader->diagnostics());
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), cut_entry);
    EXPECT_EQ(std::string(e.what()).rfind(path + ":" + std::to_string(cut_entry) +
                                              ": corrupt record at offset ", 0),
              0u)
        << e.what();
  }
  EXPECT_EQ(scans, lenient.scans.size());
}

TEST_F(IoFileTest, UnknownClassInRawlogIsACorruptFirstEntry) {
  // An MRPT object header (0x80 | name length, name, version) of a class nobody registered.
  const std::string header("\x8c" "CNoSuchClass\x01\x00\x00", 16);
  const std::string path = Write("unknown.rawlog", header);
  EXPECT_EQ(DetectFormat(path), LogFormat::kMrptRawlog);
  const Contents log = ReadAll(path);
  const ReadDiagnostics& d = log.diagnostics;
  SCOPED_TRACE(Describe(d));
  EXPECT_TRUE(log.scans.empty());
  EXPECT_EQ(d.corrupt, 1);
  EXPECT_TRUE(d.truncated);
  ASSERT_EQ(d.messages.size(), 1u);
  EXPECT_EQ(d.messages[0].rfind(path + ": corrupt record at offset 0 (entry 0): ", 0), 0u)
      << d.messages[0];
  EXPECT_NE(d.messages[0].find("unknown class 'CNoSuchClass'"), std::string::npos)
      << d.messages[0];
}

}  // namespace
}  // namespace navmap::io
