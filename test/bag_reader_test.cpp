// ROS bags read natively: bags written by third-party writers (rosbags, mcap; see
// test/bags/make_bags.py) of the shipped rawlog and of a simulated CARMEN log replay as the
// logs they were made from, in every container and compression; topics and frames are picked
// or refused with the listing; damaged bags keep their good messages.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "support/file_test.hpp"

namespace navmap {
namespace {

using io::LogFormat;
using io::ReaderOptions;

const std::string kBags = NAVMAP_BAG_DIR;
const std::string kRawlog = std::string(NAVMAP_DATA_DIR) + "/sena_telecom_one_loop.rawlog";
const std::vector<std::string> kKinds = {"ros1.bag",        "ros1-bz2.bag",   "ros1-lz4.bag",
                                         "ros2-sqlite3",    "ros2-mcap",      "ros2-mcap-zstd",
                                         "mcap-lz4.mcap"};

std::string Bag(const std::string& name, const std::string& kind) { return kBags + "/" + name + "-" + kind; }

struct Replay {
  std::vector<Scan> scans;
  std::vector<Pose2> poses;
  std::vector<MapSegment> map;
  io::ReadDiagnostics diagnostics;
};

/// The log through OpenLog and the mapper, as navmap_replay does it.
Replay ReplayLog(const std::string& path, ReaderOptions options = {}) {
  auto reader = io::OpenLog(path, options);
  IncrementalMapper mapper;
  Replay r;
  Scan scan;
  while (reader->Next(scan)) {
    r.poses.push_back(mapper.Process(scan).T_map_robot);
    r.scans.push_back(scan);
  }
  r.map = mapper.map().segments();
  r.diagnostics = reader->diagnostics();
  return r;
}

double MaxPoseGap(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double gap = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    gap = std::max({gap, (a[i].translation() - b[i].translation()).norm(),
                    std::abs(WrapAngle(a[i].theta() - b[i].theta()))});
  }
  return gap;
}

void ExpectSameScans(const Replay& log, const Replay& bag, double range_tol_m) {
  ASSERT_EQ(log.scans.size(), bag.scans.size());
  for (std::size_t k = 0; k < log.scans.size(); ++k) {
    const Scan& a = log.scans[k];
    const Scan& b = bag.scans[k];
    ASSERT_EQ(a.size(), b.size()) << "scan " << k;
    EXPECT_NEAR(a.stamp_s, b.stamp_s, 1e-6) << "scan " << k;
    ASSERT_EQ(a.T_odom_robot.has_value(), b.T_odom_robot.has_value()) << "scan " << k;
    if (a.T_odom_robot) {
      EXPECT_LT(MaxPoseGap({*a.T_odom_robot}, {*b.T_odom_robot}), 1e-9) << "scan " << k;
    }
    EXPECT_LT(MaxPoseGap({a.T_robot_sensor}, {b.T_robot_sensor}), 1e-9) << "scan " << k;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a.valid(i), b.valid(i)) << "scan " << k << " beam " << i;
      if (a.valid(i)) {
        ASSERT_NEAR(a.ranges_m[i], b.ranges_m[i], range_tol_m) << "scan " << k << " beam " << i;
      }
      ASSERT_NEAR(a.angles_rad[i], b.angles_rad[i], 1e-6) << "scan " << k << " beam " << i;
    }
  }
}

class BagKindTest : public testing::TestWithParam<std::string> {};

// The rawlog's ranges are float32 already: every container gives the same scans, the same
// trajectory to 1e-9 m and the same map.
TEST_P(BagKindTest, ReplaysLikeTheRawlogItWasMadeFrom) {
  // LaserScan states no range noise: the bag is given the rawlog's (1 cm), as
  // --range-noise-m 0.01 would.
  ReaderOptions options;
  options.sensor.range_noise_m = 0.01;
  const Replay log = ReplayLog(kRawlog);
  const Replay bag = ReplayLog(Bag("sena", GetParam()), options);
  ASSERT_GT(log.scans.size(), 100u);
  ExpectSameScans(log, bag, 0.0);
  ASSERT_EQ(log.poses.size(), bag.poses.size());
  EXPECT_LT(MaxPoseGap(log.poses, bag.poses), 1e-9);
  ASSERT_EQ(log.map.size(), bag.map.size());
  for (std::size_t i = 0; i < log.map.size(); ++i) {
    EXPECT_LT((log.map[i].segment.start - bag.map[i].segment.start).norm(), 1e-9) << i;
    EXPECT_LT((log.map[i].segment.end - bag.map[i].segment.end).norm(), 1e-9) << i;
  }
  EXPECT_EQ(bag.diagnostics.corrupt, 0);
  EXPECT_EQ(bag.diagnostics.scans, static_cast<long>(bag.scans.size()));
}

// A CARMEN log's ranges (mm) rounded to LaserScan's float32: the trajectory within 1 mm.
TEST_P(BagKindTest, ReplaysLikeTheCarmenLogWithinAMillimetre) {
  const Replay log = ReplayLog(kBags + "/hall.log");
  const Replay bag = ReplayLog(Bag("hall", GetParam()));
  ExpectSameScans(log, bag, 1e-6);
  EXPECT_LT(MaxPoseGap(log.poses, bag.poses), 1e-3);
}

// Odometry from /tf (odom -> base_footprint, then base_footprint -> base_link on /tf_static),
// with a second LaserScan topic: the scan topic must be named, and then it replays the same.
TEST_P(BagKindTest, OdometryFromTfAndAChosenScanTopic) {
  try {
    ReplayLog(Bag("hall-tf", GetParam()));
    ADD_FAILURE() << "two LaserScan topics and no --scan-topic must be refused";
  } catch (const ParseError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("2 sensor_msgs/LaserScan topics: choose one with --scan-topic"), std::string::npos) << what;
    EXPECT_NE(what.find("/scan_rear"), std::string::npos) << what;
  }
  ReaderOptions options;
  options.bag.scan_topic = "/scan";
  const Replay log = ReplayLog(kBags + "/hall.log");
  const Replay bag = ReplayLog(Bag("hall-tf", GetParam()), options);
  ExpectSameScans(log, bag, 1e-6);
  EXPECT_LT(MaxPoseGap(log.poses, bag.poses), 1e-3);
}

// Odometry stamped 30 ms before each scan: each scan's pose is interpolated between the sample
// before it and the one after it (which the bag holds after the scan), 0.3 of the way; the
// last scan has none after it and keeps the one before.
TEST_P(BagKindTest, OdometryIsInterpolatedAtTheScanStamp) {
  ReaderOptions options;
  auto log = io::OpenRawCarmenLog(kBags + "/hall.log", options);
  auto bag = io::OpenLog(Bag("hall-lead", GetParam()), options);
  std::vector<Pose2> odometry;
  Scan scan;
  while (log->Next(scan)) odometry.push_back(*scan.T_odom_robot);
  std::size_t k = 0;
  for (; bag->Next(scan); ++k) {
    ASSERT_LT(k, odometry.size());
    ASSERT_TRUE(scan.T_odom_robot.has_value()) << k;
    const Pose2& a = odometry[k];
    const Pose2& b = k + 1 < odometry.size() ? odometry[k + 1] : odometry[k];
    const Pose2 expected(a.x() + 0.3 * (b.x() - a.x()), a.y() + 0.3 * (b.y() - a.y()),
                         a.theta() + 0.3 * WrapAngle(b.theta() - a.theta()));
    EXPECT_LT(MaxPoseGap({expected}, {*scan.T_odom_robot}), 1e-6) << k;
  }
  EXPECT_EQ(k, odometry.size());
}

INSTANTIATE_TEST_SUITE_P(EveryContainer, BagKindTest, testing::ValuesIn(kKinds),
                         [](const testing::TestParamInfo<std::string>& param) {
                           std::string name = param.param;
                           for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

TEST(BagFormatTest, DetectedFromTheContent) {
  EXPECT_EQ(io::DetectFormat(Bag("sena", "ros1.bag")), LogFormat::kRos1Bag);
  EXPECT_EQ(io::DetectFormat(Bag("sena", "ros1-lz4.bag")), LogFormat::kRos1Bag);
  EXPECT_EQ(io::DetectFormat(Bag("sena", "ros2-sqlite3")), LogFormat::kRos2Bag);
  EXPECT_EQ(io::DetectFormat(Bag("sena", "ros2-mcap")), LogFormat::kRos2Bag);
  EXPECT_EQ(io::DetectFormat(Bag("sena", "mcap-lz4.mcap")), LogFormat::kRos2Bag);
  EXPECT_STREQ(io::ToString(LogFormat::kRos1Bag), "ros1-bag");
  EXPECT_STREQ(io::ToString(LogFormat::kRos2Bag), "ros2-bag");
}

TEST(BagTopicsTest, AWrongTopicNameIsRefusedWithTheListing) {
  ReaderOptions options;
  options.bag.scan_topic = "/laser";
  try {
    io::OpenLog(Bag("sena", "ros1.bag"), options);
    ADD_FAILURE() << "expected a ParseError";
  } catch (const ParseError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--scan-topic /laser: no sensor_msgs/LaserScan topic of that name"), std::string::npos) << what;
    EXPECT_NE(what.find("/scan (sensor_msgs/LaserScan"), std::string::npos) << what;
    EXPECT_NE(what.find("/odom (nav_msgs/Odometry"), std::string::npos) << what;
  }
}

class DamagedBagTest : public navmap_test::FileTest {
 protected:
  DamagedBagTest() : FileTest("navmap_bag_test_") {}
  static std::string Bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static long Scans(const std::string& path, io::ReadDiagnostics* diagnostics = nullptr,
                    bool strict = false) {
    ReaderOptions options;
    options.strict = strict;
    auto reader = io::OpenLog(path, options);
    Scan scan;
    long n = 0;
    while (reader->Next(scan)) {
      EXPECT_TRUE(scan.Consistent());
      ++n;
    }
    if (diagnostics) *diagnostics = reader->diagnostics();
    return n;
  }
};

// Cut anywhere, a ROS 1 bag (no index then) gives the scans of its complete chunks, and says
// it was cut; strict stops with the file named.
TEST_F(DamagedBagTest, ATruncatedRos1BagKeepsItsCompleteChunks) {
  for (const std::string kind : {"ros1.bag", "ros1-bz2.bag", "ros1-lz4.bag"}) {
    const std::string all = Bytes(Bag("sena", kind));
    const long whole = Scans(Bag("sena", kind));
    long before = -1;
    for (const double f : {0.1, 0.35, 0.6, 0.9}) {
      const std::string path = Write("cut.bag", all.substr(0, static_cast<std::size_t>(f * static_cast<double>(all.size()))));
      io::ReadDiagnostics d;
      const long n = Scans(path, &d);
      EXPECT_LE(n, whole) << kind << " " << f;
      EXPECT_GE(n, before) << kind << " " << f;
      EXPECT_TRUE(d.truncated) << kind << " " << f;
      before = n;
      EXPECT_THROW(Scans(path, nullptr, true), ParseError) << kind << " " << f;
    }
    EXPECT_GT(before, whole / 2) << kind;
  }
}

// The header of the second chunk overwritten: that chunk is reported and skipped, the others
// are read at the positions the index gives.
TEST_F(DamagedBagTest, ADamagedChunkIsSkippedAndTheRestRead) {
  for (const std::string kind : {"ros1.bag", "ros1-bz2.bag", "ros1-lz4.bag"}) {
    std::string all = Bytes(Bag("sena", kind));
    const long whole = Scans(Bag("sena", kind));
    const std::size_t first = all.find("compression=");
    const std::size_t second = all.find("compression=", first + 1);
    ASSERT_NE(second, std::string::npos) << kind;
    for (std::size_t k = second - 4; k < second + 12; ++k) all[k] = static_cast<char>(0xFF);
    const std::string path = Write("damaged.bag", all);
    io::ReadDiagnostics d;
    const long n = Scans(path, &d);
    EXPECT_EQ(d.corrupt, 1) << kind;
    EXPECT_LT(n, whole) << kind;
    EXPECT_GT(n, whole * 3 / 4) << kind;
    ASSERT_FALSE(d.messages.empty()) << kind;
    EXPECT_NE(d.messages.front().find(path + ": offset "), std::string::npos) << d.messages.front();
    EXPECT_THROW(Scans(path, nullptr, true), ParseError) << kind;
  }
}

// Bytes overwritten anywhere (a message, a chunk's compressed stream, the index): never more
// scans than the bag holds, each of them consistent, and no crash.
TEST_F(DamagedBagTest, OverwrittenBytesAnywhereAreSurvived) {
  for (const std::string kind : {"ros1.bag", "ros1-bz2.bag", "ros1-lz4.bag"}) {
    const std::string all = Bytes(Bag("sena", kind));
    const long whole = Scans(Bag("sena", kind));
    for (const double f : {0.02, 0.3, 0.5, 0.97, 0.995}) {
      std::string bytes = all;
      const auto at = static_cast<std::size_t>(f * static_cast<double>(all.size()));
      for (std::size_t k = at; k < std::min(all.size(), at + 48); ++k) bytes[k] = static_cast<char>(0xA5);
      EXPECT_LE(Scans(Write("damaged.bag", bytes)), whole) << kind << " " << f;
    }
  }
}

TEST_F(DamagedBagTest, NotABagIsNamed) {
  const std::string path = Write("x.bag", "#ROSBAG V1.2\nnot this one");
  try {
    io::OpenRosBag(path);
    ADD_FAILURE() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace navmap
