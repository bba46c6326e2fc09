// Live tracking: the tracker's pairing of scans with odometry that arrives separately (in any
// interleaving), against the mapper fed the same log, and the scanner's tick counter.
#include "navmap/live/live_tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "navmap/live/odometry.hpp"
#include "navmap/segmentation/lt.hpp"

namespace navmap::live {
namespace {

std::vector<Scan> ShippedLog() {
  std::vector<Scan> scans;
  auto reader = io::OpenLog(NAVMAP_DATA_DIR "/sena_telecom_one_loop.rawlog");
  Scan s;
  while (reader->Next(s)) scans.push_back(s);
  return scans;
}

TEST(TickUnwrapper, ContinuesAcrossTheThirtyTwoBitWrap) {
  TickUnwrapper u;
  EXPECT_DOUBLE_EQ(u.Seconds(0xFFFFFF00u), 4294967040e-6);
  EXPECT_DOUBLE_EQ(u.Seconds(0x100u), (4294967296.0 + 256.0) * 1e-6);
  EXPECT_DOUBLE_EQ(u.Seconds(0x200u), (4294967296.0 + 512.0) * 1e-6);
}

// The mapper fed scans with their log odometry, and the tracker fed the same scans and the same
// odometry as separate streams, must agree exactly.
class LiveTrackerOnLog : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scans_ = new std::vector<Scan>(ShippedLog());
    IncrementalMapper mapper;
    reference_ = new std::vector<Pose2>();
    for (const Scan& s : *scans_) reference_->push_back(mapper.Process(s).T_map_robot);
  }
  static void TearDownTestSuite() {
    delete scans_;
    delete reference_;
  }
  static Scan WithoutOdometry(const Scan& s) {
    Scan c = s;
    c.T_odom_robot.reset();
    return c;
  }
  static void ExpectReference(const std::vector<Pose2>& poses, double tol_m) {
    ASSERT_EQ(poses.size(), reference_->size());
    double worst = 0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      worst = std::max(worst, (poses[k].translation() - (*reference_)[k].translation()).norm());
    }
    EXPECT_LE(worst, tol_m);
  }
  static std::vector<Scan>* scans_;
  static std::vector<Pose2>* reference_;
};
std::vector<Scan>* LiveTrackerOnLog::scans_ = nullptr;
std::vector<Pose2>* LiveTrackerOnLog::reference_ = nullptr;

TEST_F(LiveTrackerOnLog, OdometryBeforeEachScanGivesTheReplayPoses) {
  std::vector<Pose2> poses;
  LiveTracker t({}, [&](const Scan&, const LiveStep& st) { poses.push_back(st.step.T_map_robot); });
  for (const Scan& s : *scans_) {
    t.PushOdometry(s.stamp_s, *s.T_odom_robot);
    t.PushScan(WithoutOdometry(s), s.stamp_s);
    EXPECT_EQ(t.waiting(), 0u);
  }
  ExpectReference(poses, 0.0);
  EXPECT_EQ(t.stats().with_odometry, static_cast<long>(scans_->size()));
  EXPECT_STREQ(t.prediction_source(), "odometry");
}

TEST_F(LiveTrackerOnLog, ScansWaitForOdometryThatArrivesLater) {
  std::vector<Pose2> poses;
  LiveTracker t({}, [&](const Scan&, const LiveStep& st) { poses.push_back(st.step.T_map_robot); });
  t.PushOdometry((*scans_)[0].stamp_s, *(*scans_)[0].T_odom_robot);
  for (std::size_t k = 0; k < scans_->size(); ++k) {
    t.PushScan(WithoutOdometry((*scans_)[k]), (*scans_)[k].stamp_s);
    if (k > 0) {
      EXPECT_EQ(t.waiting(), 1u);  // its odometry is not there yet
    }
    if (k + 1 < scans_->size()) {
      // Odometry at twice the scan rate: a midpoint, then the sample at the next scan.
      const Scan& a = (*scans_)[k];
      const Scan& b = (*scans_)[k + 1];
      const Pose2 u = a.T_odom_robot->Between(*b.T_odom_robot);
      const double mid = 0.5 * (a.stamp_s + b.stamp_s);
      if (k > 0) t.PushOdometry(a.stamp_s, *a.T_odom_robot);
      t.PushOdometry(mid, *a.T_odom_robot * Pose2(0.5 * u.x(), 0.5 * u.y(), 0.5 * u.theta()));
    }
  }
  t.PushOdometry(scans_->back().stamp_s, *scans_->back().T_odom_robot);
  EXPECT_EQ(t.waiting(), 0u);
  ExpectReference(poses, 0.0);
}

TEST_F(LiveTrackerOnLog, WithoutOdometryItSaysConstantVelocity) {
  MapperParams no_odometry;
  no_odometry.use_odometry = false;
  IncrementalMapper mapper(no_odometry);
  LiveTracker t;
  EXPECT_STREQ(t.prediction_source(), "constant velocity (no odometry)");
  for (const Scan& s : *scans_) {
    const Pose2 want = mapper.Process(s).T_map_robot;
    t.PushScan(s, s.stamp_s);  // its log odometry is ignored: only pushed odometry counts
    ASSERT_TRUE(t.last());
    EXPECT_EQ((t.last()->step.T_map_robot.translation() - want.translation()).norm(), 0.0);
    EXPECT_EQ(t.last()->step.prediction == Prediction::kOdometry, false);
  }
  EXPECT_EQ(t.stats().with_odometry, 0);
}

TEST_F(LiveTrackerOnLog, StalledOdometryReleasesScansAfterTheWaitAndCountsThem) {
  LiveTrackerParams p;
  p.max_odometry_wait_s = 0.5;
  long steps = 0;
  LiveTracker t(p, [&](const Scan&, const LiveStep&) { ++steps; });
  const std::size_t stall = 50;
  for (std::size_t k = 0; k < scans_->size(); ++k) {
    const Scan& s = (*scans_)[k];
    if (k < stall) t.PushOdometry(s.stamp_s, *s.T_odom_robot);
    t.PushScan(WithoutOdometry(s), s.stamp_s);
    // No scan waits for longer than the wait in scan time.
    if (t.waiting() > 0) {
      EXPECT_LE(s.stamp_s - (*scans_)[k + 1 - t.waiting()].stamp_s, p.max_odometry_wait_s);
    }
  }
  t.Flush();
  EXPECT_EQ(steps, static_cast<long>(scans_->size()));
  EXPECT_EQ(t.stats().with_odometry, static_cast<long>(stall));
  EXPECT_EQ(t.stats().odometry_missed, static_cast<long>(scans_->size() - stall));
  // Scans out of order are dropped and counted.
  t.PushScan((*scans_)[3], 1e9);
  EXPECT_EQ(t.stats().out_of_order_scans, 1);
}

TEST_F(LiveTrackerOnLog, ExpectedOdometryIsWaitedForFromTheFirstScan) {
  // Odometry lags three scans behind, and even the first scan must wait for it; the wait is on
  // the caller's clock (here: one "second" per scan), not the scan stamps.
  LiveTrackerParams p;
  p.expect_odometry = true;
  p.max_odometry_wait_s = 10.0;
  std::vector<Pose2> poses;
  LiveTracker t(p, [&](const Scan&, const LiveStep& st) { poses.push_back(st.step.T_map_robot); });
  const std::size_t lag = 3;
  for (std::size_t k = 0; k < scans_->size() + lag; ++k) {
    if (k < scans_->size()) t.PushScan(WithoutOdometry((*scans_)[k]), static_cast<double>(k));
    if (k >= lag) {
      const Scan& s = (*scans_)[k - lag];
      t.PushOdometry(s.stamp_s, *s.T_odom_robot);
    }
    EXPECT_EQ(poses.size(), k >= lag ? k - lag + 1 : 0u);
  }
  ExpectReference(poses, 0.0);
  // The same lag with a 2 s wait: every scan goes on without its odometry after two polls.
  p.max_odometry_wait_s = 2.0;
  LiveTracker impatient(p);
  impatient.PushScan(WithoutOdometry((*scans_)[0]), 0.0);
  impatient.Poll(1.5);
  EXPECT_EQ(impatient.waiting(), 1u);
  impatient.Poll(2.0);
  EXPECT_EQ(impatient.waiting(), 0u);
  EXPECT_EQ(impatient.stats().odometry_missed, 1);
}

TEST_F(LiveTrackerOnLog, StreamedSegmentsGiveTheMappersOwnResult) {
  // A scan segmented beam by beam as it streams in (LT) and handed to the tracker gives the
  // poses of a mapper that segments with LT itself.
  MapperParams lt;
  lt.segmenter.algorithm = Algorithm::kLt;
  IncrementalMapper mapper(lt);
  LiveTrackerParams p;
  p.mapper = lt;
  std::vector<Pose2> poses;
  LiveTracker t(p, [&](const Scan&, const LiveStep& st) { poses.push_back(st.step.T_map_robot); });
  LtSegmenter streaming(lt.segmenter.lt);
  double worst = 0.0;
  for (const Scan& s : *scans_) {
    streaming.Begin(s.sensor);
    std::vector<Segment> segments;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (auto seg = streaming.Push(s.ranges_m[i], s.angles_rad[i])) segments.push_back(*seg);
    }
    while (auto seg = streaming.End()) segments.push_back(*seg);
    const StepResult want = mapper.Process(s);
    ASSERT_EQ(static_cast<int>(segments.size()), want.segments);
    t.PushOdometry(s.stamp_s, *s.T_odom_robot);
    t.PushScan(WithoutOdometry(s), s.stamp_s, segments);
    ASSERT_TRUE(t.last());
    EXPECT_EQ(t.last()->step.t_segment_ms, 0.0);  // the mapper did not segment
    worst = std::max(
        worst, (t.last()->step.T_map_robot.translation() - want.T_map_robot.translation()).norm());
  }
  EXPECT_EQ(worst, 0.0);
  EXPECT_EQ(poses.size(), scans_->size());
}

}  // namespace
}  // namespace navmap::live
