/// @file
/// Loop closure (loop_closure.hpp) on simulated scans with exact truth: two laps of a loop in
/// the room with boxes, given poses that drift in heading as a mapper's do. The closure brings
/// the second lap back onto the first and the map together; a drive that never comes back, and
/// scans it may not keep, leave the poses as they were.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/matching/loop_closure.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

/// A drive with its true poses and simulated scans.
struct Drive {
  std::vector<Pose2> truth;
  std::vector<Scan> scans;
};

/// `sides` sides of the rectangle (4.5, 1.5) - (8.5, 4.5) in the room with boxes (4 per lap of
/// 14 m), counter-clockwise: 0.2 m per scan along the sides, turns of pi/10 per scan on the spot
/// at the corners.
Drive Laps(int sides) {
  static const sim::World world = sim::RoomWithBoxesWorld();
  static const sim::Simulator simulator(sim::HokuyoUtm30lx());
  Drive d;
  Pose2 T(4.5, 1.5, 0.0);
  d.truth.push_back(T);
  for (int side = 0; side < sides; ++side) {
    const int steps = side % 2 == 0 ? 20 : 15;  // 4 m and 3 m
    for (int k = 0; k < steps; ++k) d.truth.push_back(T = T * Pose2(0.2, 0.0, 0.0));
    for (int k = 0; k < 5; ++k) d.truth.push_back(T = T * Pose2(0.0, 0.0, kPi / 10.0));
  }
  for (std::size_t k = 0; k < d.truth.size(); ++k) {
    d.scans.push_back(simulator.Simulate(world, d.truth[k], 900 + k).scan);
    d.scans.back().stamp_s = 0.1 * static_cast<double>(k);
  }
  return d;
}

/// The truth with every step turned `drift_rad` more, as a mapper's heading drifts.
std::vector<Pose2> Drifted(const std::vector<Pose2>& truth, double drift_rad) {
  std::vector<Pose2> out{truth.front()};
  for (std::size_t k = 1; k < truth.size(); ++k) {
    out.push_back(out.back() * truth[k - 1].Between(truth[k]) * Pose2(0.0, 0.0, drift_rad));
  }
  return out;
}

double MaxError(const std::vector<Pose2>& poses, const std::vector<Pose2>& truth) {
  double worst = 0.0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    worst = std::max(worst, (poses[k].translation() - truth[k].translation()).norm());
  }
  return worst;
}

double MaxHeadingError(const std::vector<Pose2>& poses, const std::vector<Pose2>& truth) {
  double worst = 0.0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    worst = std::max(worst, std::abs(WrapAngle(poses[k].theta() - truth[k].theta())));
  }
  return worst;
}

LoopCloser CloserOf(const Drive& d, const std::vector<Pose2>& poses,
                    const LoopClosureParams& params = {}) {
  LoopCloser closer(MapperParams{}, params);
  for (std::size_t k = 0; k < poses.size(); ++k) closer.Add(d.scans[k], poses[k]);
  return closer;
}

TEST(LoopClosure, TwoLapsOfADriftingTrajectoryCloseOntoTheTruth) {
  const Drive d = Laps(8);
  const std::vector<Pose2> drifted = Drifted(d.truth, 0.002);  // 0.57 deg per metre
  ASSERT_GT(MaxError(drifted, d.truth), 0.8);
  const LoopCloser closer = CloserOf(d, drifted);
  ASSERT_EQ(closer.size(), d.truth.size());
  LoopClosureStats stats;
  const std::vector<Pose2> closed = closer.Close(&stats);
  ASSERT_EQ(closed.size(), d.truth.size());
  EXPECT_GT(stats.loops, 5);
  EXPECT_GE(stats.candidates, stats.loops);
  EXPECT_GE(stats.queries, stats.candidates);
  EXPECT_GE(stats.solves, 1);
  EXPECT_EQ(stats.unkept_scans, 0);
  EXPECT_LT(MaxError(closed, d.truth), 0.15);
  // Heading too: 0.38 rad of drift at the end, within 3 degrees everywhere once closed.
  EXPECT_GT(MaxHeadingError(drifted, d.truth), 0.35);
  EXPECT_LT(MaxHeadingError(closed, d.truth), 0.05);
  // The map at the corrected poses has the room's walls once, not twice.
  EXPECT_LT(closer.RebuildMap(closed).segments().size(),
            closer.RebuildMap(drifted).segments().size());
}

// A stretch where the mapper's matches left a direction to the prediction (degenerate, or
// unusable) is where its drift came from: told so, the closure puts the correction there.
TEST(LoopClosure, TheCorrectionGoesToTheStepsTheScansDidNotObserve) {
  const Drive d = Laps(8);
  std::vector<Pose2> drifted{d.truth.front()};
  for (std::size_t k = 1; k < d.truth.size(); ++k) {
    const double drift = k >= 30 && k < 60 ? 0.01 : 0.0;  // 0.3 rad over the second side
    drifted.push_back(drifted.back() * d.truth[k - 1].Between(d.truth[k]) *
                      Pose2(0.0, 0.0, drift));
  }
  LoopCloser told(MapperParams{}), untold(MapperParams{});
  for (std::size_t k = 0; k < d.truth.size(); ++k) {
    told.Add(d.scans[k], drifted[k], !(k >= 30 && k < 60));
    untold.Add(d.scans[k], drifted[k]);
  }
  LoopClosureStats stats;
  const std::vector<Pose2> with = told.Close(&stats);
  EXPECT_GT(stats.loops, 5);
  const std::vector<Pose2> without = untold.Close();
  EXPECT_LT(MaxError(with, d.truth), 0.6 * MaxError(without, d.truth));
  EXPECT_LT(MaxError(with, d.truth), 0.1);
}

TEST(LoopClosure, ExactPosesStayWhereTheyAre) {
  const Drive d = Laps(8);
  const LoopCloser closer = CloserOf(d, d.truth);
  LoopClosureStats stats;
  const std::vector<Pose2> closed = closer.Close(&stats);
  EXPECT_GT(stats.loops, 5);
  EXPECT_LT(MaxError(closed, d.truth), 0.03);
}

TEST(LoopClosure, ADriveThatNeverComesBackKeepsItsPoses) {
  const Drive d = Laps(2);  // 7 m: less than min_travel_m
  const std::vector<Pose2> drifted = Drifted(d.truth, 0.002);
  LoopClosureStats stats;
  const std::vector<Pose2> closed = CloserOf(d, drifted).Close(&stats);
  EXPECT_EQ(stats.loops, 0);
  EXPECT_EQ(stats.candidates, 0);
  EXPECT_EQ(stats.solves, 0);
  ASSERT_EQ(closed.size(), drifted.size());
  EXPECT_LT(MaxError(closed, drifted), 1e-9);
}

TEST(LoopClosure, ScansPastTheBeamBoundAreNodesOnly) {
  const Drive d = Laps(8);
  const std::vector<Pose2> drifted = Drifted(d.truth, 0.002);
  LoopClosureParams none;
  none.max_kept_beams = 0;
  LoopClosureStats stats;
  const std::vector<Pose2> closed = CloserOf(d, drifted, none).Close(&stats);
  EXPECT_EQ(stats.unkept_scans, static_cast<long>(d.truth.size()));
  EXPECT_EQ(stats.queries, 0);
  EXPECT_EQ(stats.loops, 0);
  EXPECT_LT(MaxError(closed, drifted), 1e-9);
  // Room for the first lap and a quarter (110 scans): those come back to the start and close
  // loops there; the later scans never look for one, and follow the corrected poses.
  LoopClosureParams part;
  part.max_kept_beams = 110 * d.scans.front().size();
  LoopClosureStats all_stats, part_stats;
  CloserOf(d, drifted).Close(&all_stats);
  const std::vector<Pose2> partly = CloserOf(d, drifted, part).Close(&part_stats);
  EXPECT_EQ(part_stats.unkept_scans, static_cast<long>(d.truth.size()) - 110);
  EXPECT_GT(part_stats.loops, 0);
  EXPECT_LT(part_stats.loops, all_stats.loops);
  EXPECT_LT(part_stats.queries, all_stats.queries);
  EXPECT_LT(MaxError(partly, d.truth), MaxError(drifted, d.truth));
}

TEST(LoopClosure, APoseOrScanBeyondTheLimitsIsANodeOnly) {
  const Drive d = Laps(8);
  LoopCloser closer(MapperParams{});
  for (std::size_t k = 0; k < d.truth.size(); ++k) {
    Scan scan = d.scans[k];
    Pose2 pose = d.truth[k];
    if (k == 100) pose = Pose2(std::nan(""), 0.0, 0.0);
    if (k == 101) pose = Pose2(1e300, 0.0, 0.0);
    if (k == 102) scan.angles_rad.pop_back();  // not Consistent()
    closer.Add(scan, pose);
  }
  LoopClosureStats stats;
  const std::vector<Pose2> closed = closer.Close(&stats);
  EXPECT_EQ(stats.unkept_scans, 3);
  EXPECT_GT(stats.loops, 5);
  for (const Pose2& p : closed) ASSERT_TRUE(Scan::PoseWithinLimits(p));
  // The poses beyond the limits are the one before; the scan that is not Consistent() keeps its.
  EXPECT_LT((closed[101].translation() - d.truth[99].translation()).norm(), 0.05);
  EXPECT_LT((closed[102].translation() - d.truth[102].translation()).norm(), 0.05);
  EXPECT_GT((d.truth[102].translation() - d.truth[99].translation()).norm(), 0.5);
}

TEST(LoopClosure, AStopAskedForEndsTheSearchAndSolvesWhatWasFound) {
  const Drive d = Laps(8);
  const std::vector<Pose2> drifted = Drifted(d.truth, 0.002);
  const LoopCloser closer = CloserOf(d, drifted);
  const std::atomic<bool> stop{true};
  LoopClosureStats stats;
  const std::vector<Pose2> closed = closer.Close(&stats, &stop);
  EXPECT_TRUE(stats.stopped);
  EXPECT_EQ(stats.queries, 0);
  EXPECT_EQ(stats.loops, 0);
  ASSERT_EQ(closed.size(), drifted.size());
  EXPECT_LT(MaxError(closed, drifted), 1e-9);
}

TEST(LoopClosure, ParametersAreChecked) {
  LoopClosureParams p;
  p.min_travel_m = 0.0;
  p.max_window_m = 1.0;  // below max_distance_m
  try {
    const LoopCloser closer(MapperParams{}, p);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("min_travel_m"), std::string::npos) << what;
    EXPECT_NE(what.find("max_window_m"), std::string::npos) << what;
  }
  MapperParams bad;
  bad.retry_below_fraction = 2.0;
  EXPECT_THROW(LoopCloser(bad, LoopClosureParams{}), InvalidArgument);
}

}  // namespace
}  // namespace navmap
