/// @file
/// The incremental mapper's step, phase by phase, on simulated scans with exact ground truth:
/// the first scan (initialise), an odometry jump (predict), an odometry spike (the match's
/// retry), an unusable match (accept keeps the prediction, nothing is inserted), the parameters'
/// validation, and the checks at the API edge (sanitized scans, scans and segments that throw).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

/// The odometry frame's pose in the world: odometry is exact, but not in world coordinates, so
/// that a map in the first odometry pose's frame is told apart from one in the world's.
const Pose2 kT_odom_world(1.5, -0.5, 0.4);

/// A straight drive through the room-with-boxes world, 0.1 m and 0.01 rad per scan, 0.1 s apart.
Pose2 Truth(int k) { return Pose2(4.0 + 0.1 * k, 1.5, 0.2 + 0.01 * k); }

/// A simulated Hokuyo scan of the room-with-boxes world from `T_world_robot`, with `seed`.
Scan RoomScan(const Pose2& T_world_robot, std::uint64_t seed) {
  static const sim::World world = sim::RoomWithBoxesWorld();
  static const sim::Simulator simulator(sim::HokuyoUtm30lx());
  return simulator.Simulate(world, T_world_robot, seed).scan;
}

/// A keyframe drive through the room with boxes: 1 m per scan, a 0.6 rad turn at scan 4.
Pose2 KeyframeTurnTruth(int k) {
  Pose2 T(2.0, 4.0, 0.0);
  for (int i = 1; i <= k; ++i) T = T * Pose2(1.0, 0.0, i == 4 ? 0.6 : 0.0);
  return T;
}

/// The scan taken at Truth(k) with exact odometry (moved by `odometry_error`, in the robot frame).
Scan ScanAt(int k, const Pose2& odometry_error = Pose2()) {
  Scan scan = RoomScan(Truth(k), 100 + static_cast<std::uint64_t>(k));
  scan.T_odom_robot = kT_odom_world * Truth(k) * odometry_error;
  scan.stamp_s = 0.1 * k;
  return scan;
}

/// How far `estimate` (map frame = odometry frame) is from the truth of scan k [m].
double ErrorM(const Pose2& estimate, int k) {
  return (kT_odom_world * Truth(k)).Between(estimate).translation().norm();
}

bool SamePose(const Pose2& a, const Pose2& b) {
  return a.x() == b.x() && a.y() == b.y() && a.theta() == b.theta();
}

std::string Describe(const StepResult& s) {
  return std::string(ToString(s.prediction)) + ", match " + ToString(s.match.status) + " (" +
         std::to_string(s.match.inliers) + "/" + std::to_string(s.match.scan_points) +
         " inliers) " + s.match.message + ", pose " + std::to_string(s.T_map_robot.x()) + " " +
         std::to_string(s.T_map_robot.y()) + " " + std::to_string(s.T_map_robot.theta());
}

/// What `f` throws as InvalidArgument ("" if nothing).
template <typename F>
std::string InvalidArgumentOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(IncrementalMapperStep, FirstScanIsTheMapInTheFrameOfItsOdometryPose) {
  IncrementalMapper mapper;
  const Scan first = ScanAt(0);
  const StepResult step = mapper.Process(first);
  EXPECT_EQ(step.prediction, Prediction::kFirstScan);
  EXPECT_STREQ(ToString(step.prediction), "first-scan");
  EXPECT_TRUE(SamePose(step.T_map_robot, *first.T_odom_robot)) << Describe(step);
  EXPECT_EQ(step.match.status, MatchStatus::kEmptyMap);
  EXPECT_TRUE(step.inserted);
  EXPECT_FALSE(step.retried);
  EXPECT_GT(step.segments, 3);
  EXPECT_EQ(step.sanitized, 0);
  EXPECT_GE(step.t_segment_ms, 0.0);
  EXPECT_EQ(mapper.scans(), 1);
  EXPECT_FALSE(mapper.map().empty());

  // Without odometry, or told to ignore it, the map's frame is the first scan's.
  Scan without = first;
  without.T_odom_robot.reset();
  IncrementalMapper no_odometry;
  EXPECT_TRUE(SamePose(no_odometry.Process(without).T_map_robot, Pose2()));
  MapperParams ignore;
  ignore.use_odometry = false;
  IncrementalMapper ignoring(ignore);
  EXPECT_TRUE(SamePose(ignoring.Process(first).T_map_robot, Pose2()));

  // The second scan lands where the odometry frame says (exact odometry, a good match).
  const StepResult second = mapper.Process(ScanAt(1));
  EXPECT_EQ(second.prediction, Prediction::kOdometry) << Describe(second);
  EXPECT_TRUE(second.match.usable()) << Describe(second);
  EXPECT_TRUE(second.inserted);
  EXPECT_LT(ErrorM(second.T_map_robot, 1), 0.03) << Describe(second);
}

TEST(IncrementalMapperStep, OdometryJumpIsPredictedByConstantVelocity) {
  IncrementalMapper mapper;
  const Pose2 jump(3.0, 0.0, 0.0);  // from scan 4 on, the odometry is 3 m ahead: a jump
  for (int k = 0; k < 7; ++k) {
    const StepResult step = mapper.Process(ScanAt(k, k >= 4 ? jump : Pose2()));
    const Prediction expected = k == 0 ? Prediction::kFirstScan
                                : k == 4 ? Prediction::kOdometryJump
                                         : Prediction::kOdometry;
    EXPECT_EQ(step.prediction, expected) << "scan " << k << ": " << Describe(step);
    EXPECT_TRUE(step.inserted) << "scan " << k << ": " << Describe(step);
    // The jump moves neither that scan nor the ones after it (their increments are sound).
    EXPECT_LT(ErrorM(step.T_map_robot, k), 0.05) << "scan " << k << ": " << Describe(step);
  }
  EXPECT_STREQ(ToString(Prediction::kOdometryJump), "odometry-jump");
}

TEST(IncrementalMapperStep, ACornerOfAKeyframeLogWithoutStampsIsNoJump) {
  // Stamps all zero, exact odometry: ten straight steps of 0.3 m, then a 0.7 rad (40 degree)
  // turn at a corner. Without a time the step is judged against the log's recent steps; the
  // turn is far beyond every recent one, but a turn alone is no jump: the odometry predicts it.
  // A step 3 m longer than any recent one is a jump.
  const auto truth = [](int k) {
    Pose2 T(2.0, 2.0, 0.0);
    for (int i = 1; i <= k; ++i) T = T * Pose2(0.3, 0.0, i == 11 ? 0.7 : 0.0);
    return T;
  };
  const auto scan_at = [&](int k, const Pose2& odometry) {
    Scan scan = RoomScan(truth(k), 700 + static_cast<std::uint64_t>(k));
    scan.T_odom_robot = odometry;
    scan.stamp_s = 0.0;
    return scan;
  };
  IncrementalMapper mapper;
  for (int k = 0; k < 14; ++k) {
    const StepResult s = mapper.Process(scan_at(k, truth(k)));
    if (k == 0) continue;
    EXPECT_EQ(s.prediction, Prediction::kOdometryStep) << "scan " << k << ": " << Describe(s);
    EXPECT_TRUE(s.match.usable()) << "scan " << k << ": " << Describe(s);
    EXPECT_LT(truth(k).Between(s.T_map_robot).translation().norm(), 0.05)
        << "scan " << k << ": " << Describe(s);
  }
  const StepResult jump = mapper.Process(scan_at(14, truth(13) * Pose2(3.3, 0.0, 0.0)));
  EXPECT_EQ(jump.prediction, Prediction::kOdometryJump) << Describe(jump);
}

TEST(IncrementalMapperStep, WeakOdometryMatchIsRetriedFromConstantVelocity) {
  // Scans 1 s apart; scan 3's odometry is 1.5 m and 0.2 rad off for that scan only: below the
  // jump bounds (0.5 m + 2 m/s * 1 s, 0.3 rad + 2 rad/s * 1 s) it is a prediction, but one that
  // starts the match outside the gates, so that the match is weak.
  const auto run = [](const MapperParams& params) {
    IncrementalMapper mapper(params);
    std::vector<StepResult> steps;
    for (int k = 0; k < 6; ++k) {
      Scan scan = ScanAt(k, k == 3 ? Pose2(0.0, 1.5, 0.2) : Pose2());
      scan.stamp_s = k;
      steps.push_back(mapper.Process(scan));
    }
    return steps;
  };
  // The spike is two bad increments, into it (scan 3) and out of it (scan 4): both are retried,
  // and the alternative from constant velocity, the better match, is the one kept.
  const std::vector<StepResult> steps = run(MapperParams{});
  for (int k = 1; k < 6; ++k) {
    const StepResult& s = steps[static_cast<std::size_t>(k)];
    const bool spike = k == 3 || k == 4;
    EXPECT_EQ(s.retried, spike) << "scan " << k << ": " << Describe(s);
    EXPECT_EQ(s.prediction, spike ? Prediction::kConstantVelocity : Prediction::kOdometry)
        << "scan " << k << ": " << Describe(s);
    EXPECT_TRUE(s.match.usable()) << "scan " << k << ": " << Describe(s);
    EXPECT_GE(s.match.inlier_fraction(), MapperParams{}.retry_below_fraction) << Describe(s);
    EXPECT_TRUE(s.inserted) << "scan " << k << ": " << Describe(s);
    EXPECT_LT(ErrorM(s.T_map_robot, k), 0.05) << "scan " << k << ": " << Describe(s);
  }

  // retry_below_fraction = 0 never retries.
  MapperParams never;
  never.retry_below_fraction = 0.0;
  for (const StepResult& s : run(never)) EXPECT_FALSE(s.retried) << Describe(s);
}

TEST(IncrementalMapperStep, AnUncertainPredictionIsSearchedAndTheSearchSeedsTheMatch) {
  // No odometry, in the room with boxes: the robot drives 1 m per scan, 1 s apart (a keyframe
  // log; the first step, with no velocity known yet, is searched over the largest step the
  // motion model allows in 1 s), and scan 4 turns by 0.6 rad. The constant-velocity prediction of that scan is 0.6 rad off (3 m
  // at 5 m), far outside the correlator's gates but within 3 sigma of the prediction; the
  // correlative search over that window finds the pose.
  const auto truth = KeyframeTurnTruth;
  const auto run = [&truth](const MapperParams& params) {
    IncrementalMapper mapper(params);
    std::vector<StepResult> steps;
    for (int k = 0; k < 7; ++k) {
      Scan scan = RoomScan(truth(k), 300 + static_cast<std::uint64_t>(k));
      scan.stamp_s = k;  // 1 s apart
      steps.push_back(mapper.Process(scan));
    }
    return steps;
  };
  const auto error_m = [&truth](const StepResult& s, int k) {
    return truth(0).Inverse().operator*(truth(k)).Between(s.T_map_robot).translation().norm();
  };
  const std::vector<StepResult> searched = run(MapperParams{});
  for (int k = 1; k < 7; ++k) {
    const StepResult& s = searched[static_cast<std::size_t>(k)];
    EXPECT_EQ(s.prediction, Prediction::kConstantVelocity) << "scan " << k;
    EXPECT_TRUE(s.search.searched) << "scan " << k << ": " << Describe(s);
    EXPECT_TRUE(s.match.usable()) << "scan " << k << ": " << Describe(s);
    EXPECT_LT(error_m(s, k), 0.05) << "scan " << k << ": " << Describe(s);
    EXPECT_GT(s.search.stats.lookups, 0u);
    EXPECT_GE(s.t_search_ms, 0.0);
    EXPECT_LE(s.t_search_ms, s.t_match_ms);
  }
  const StepResult& turn = searched[4];
  EXPECT_TRUE(turn.search.kept) << Describe(turn);
  EXPECT_GT(turn.search.score, MapperParams{}.search.min_score);
  // The window is 3 sigma of constant velocity after 1 m steps (4 x (0.02 + 0.1 x 1) m, 4 x
  // (0.01 + 0.05 x 1) rad).
  EXPECT_NEAR(turn.search.window.linear_m, 1.44, 0.01);
  EXPECT_NEAR(turn.search.window.angular_rad, 0.72, 0.01);
  // Without the search the turn is lost: that scan's match fails or lands far from the truth.
  MapperParams off;
  off.search.enabled = false;
  const std::vector<StepResult> blind = run(off);
  EXPECT_FALSE(blind[4].search.searched);
  EXPECT_TRUE(!blind[4].match.usable() || error_m(blind[4], 4) > 0.1) << Describe(blind[4]);
}

TEST(IncrementalMapperStep, AnOdometryThatLostATurnIsFoundByTheWidestHeadingSearch) {
  // Odometry in the room with boxes, 1 m per scan, 1 s apart (a keyframe log); scan 4 turns by
  // 0.6 rad, but the odometry's turn says 0.1 rad (wheel slip), and its later increments are
  // exact again. The prediction of scan 4 is 0.5 rad off: 7 sigma of its motion model (0.01 +
  // 0.1 x 0.1 + 0.05 x 1 rad) and outside the search's 3 sigma window, and constant velocity
  // (no turn) is 0.6 rad off. Every match is unusable or weak; the largest heading window
  // (0.8 rad) finds the turn.
  const auto truth = KeyframeTurnTruth;
  const auto odometry = [&truth](int k) {
    if (k < 4) return truth(k);
    return truth(3) * Pose2(1.0, 0.0, 0.1) * truth(4).Between(truth(k));
  };
  const auto run = [&](const MapperParams& params) {
    IncrementalMapper mapper(params);
    std::vector<StepResult> steps;
    for (int k = 0; k < 7; ++k) {
      Scan scan = RoomScan(truth(k), 500 + static_cast<std::uint64_t>(k));
      scan.T_odom_robot = odometry(k);
      scan.stamp_s = k;
      steps.push_back(mapper.Process(scan));
    }
    return steps;
  };
  const auto error_m = [&truth](const StepResult& s, int k) {
    return truth(k).Between(s.T_map_robot).translation().norm();
  };
  const std::vector<StepResult> steps = run(MapperParams{});
  for (int k = 1; k < 7; ++k) {
    const StepResult& s = steps[static_cast<std::size_t>(k)];
    EXPECT_EQ(s.search.widened, k == 4) << "scan " << k << ": " << Describe(s);
    EXPECT_TRUE(s.match.usable()) << "scan " << k << ": " << Describe(s);
    EXPECT_LT(error_m(s, k), 0.05) << "scan " << k << ": " << Describe(s);
  }
  const StepResult& slip = steps[4];
  EXPECT_TRUE(slip.search.widened_kept) << Describe(slip);
  EXPECT_EQ(slip.prediction, Prediction::kOdometry) << Describe(slip);
  EXPECT_GE(slip.match.inlier_fraction(), MapperParams{}.retry_below_fraction) << Describe(slip);
  EXPECT_GT(slip.search.widened_score, MapperParams{}.search.min_score) << Describe(slip);
  // The first search's window (3 sigma of the odometry's heading) is the one reported.
  EXPECT_LT(slip.search.window.angular_rad, MapperParams{}.search.max_window_rad);

  // Without the widening the turn is lost: scan 4's match fails or lands far from the truth.
  MapperParams narrow;
  narrow.widen_heading = false;
  const std::vector<StepResult> lost = run(narrow);
  EXPECT_FALSE(lost[4].search.widened);
  EXPECT_TRUE(!lost[4].match.usable() || error_m(lost[4], 4) > 0.1) << Describe(lost[4]);
}

TEST(IncrementalMapperStep, AWidenedSearchThatKeepsNothingLeavesTheStepAsWithoutIt) {
  // Scan 3's ranges are replaced by a seeded scatter that fits no wall: every match is weak, and
  // the largest heading window is searched too without finding a match worth keeping. The step
  // is then the one the mapper gives without the widening (same match, pose and insertion); its
  // search fields describe the first search, and the widened ones the widened search. (The
  // scatter lies on no surface: the test of that is off here, so that it is matched at all.)
  const auto run = [](MapperParams params) {
    params.min_surface_fraction = 0.0;
    IncrementalMapper mapper(params);
    for (int k = 0; k < 3; ++k) mapper.Process(ScanAt(k));
    Scan scatter = ScanAt(3);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> range_m(0.5, 10.0);
    for (double& r : scatter.ranges_m) r = range_m(rng);
    return mapper.Process(scatter);
  };
  const StepResult s = run(MapperParams{});
  MapperParams off;
  off.widen_heading = false;
  const StepResult without = run(off);
  EXPECT_TRUE(s.search.widened) << Describe(s);
  EXPECT_FALSE(s.search.widened_kept) << Describe(s);
  EXPECT_FALSE(without.search.widened);
  EXPECT_LT(s.match.inlier_fraction(), MapperParams{}.retry_below_fraction) << Describe(s);
  EXPECT_TRUE(SamePose(s.T_map_robot, without.T_map_robot))
      << Describe(s) << " / " << Describe(without);
  EXPECT_EQ(s.match.status, without.match.status);
  EXPECT_EQ(s.match.inliers, without.match.inliers);
  EXPECT_EQ(s.inserted, without.inserted);
  EXPECT_EQ(s.prediction, without.prediction);
  EXPECT_EQ(s.search.searched, without.search.searched);
  EXPECT_EQ(s.search.kept, without.search.kept);
  EXPECT_EQ(s.search.window.angular_rad, without.search.window.angular_rad);
  EXPECT_EQ(s.search.score, without.search.score);
  EXPECT_GE(s.search.widened_score, 0.0);
  EXPECT_LE(s.search.widened_score, 1.0);
  EXPECT_GT(s.t_search_ms, 0.0);
  EXPECT_LE(s.t_search_ms, s.t_match_ms);
}

TEST(IncrementalMapperStep, UnusableMatchKeepsThePredictionAndInsertsNothing) {
  IncrementalMapper mapper;
  const StepResult first = mapper.Process(ScanAt(0));
  const std::size_t map_segments = mapper.map().segments().size();
  // Scan 1 sees nothing: every beam is "no return", so there is nothing to match.
  Scan blind = ScanAt(1);
  for (double& r : blind.ranges_m) r = blind.sensor.max_range_m;
  blind.Classify();
  const StepResult step = mapper.Process(blind);
  EXPECT_EQ(step.prediction, Prediction::kOdometry);
  EXPECT_FALSE(step.match.usable()) << Describe(step);
  EXPECT_FALSE(step.inserted);
  EXPECT_EQ(step.segments, 0);
  EXPECT_EQ(mapper.map().segments().size(), map_segments);
  // The pose is the prediction: the first estimate moved by the odometry increment.
  const Pose2 predicted = first.T_map_robot * ScanAt(0).T_odom_robot->Between(*blind.T_odom_robot);
  EXPECT_TRUE(SamePose(step.T_map_robot, predicted)) << Describe(step);
  EXPECT_EQ(mapper.scans(), 2);
  // The next scan matches again, against the map of scan 0.
  const StepResult next = mapper.Process(ScanAt(2));
  EXPECT_TRUE(next.match.usable()) << Describe(next);
  EXPECT_TRUE(next.inserted);
  EXPECT_LT(ErrorM(next.T_map_robot, 2), 0.05) << Describe(next);
}

TEST(IncrementalMapperStep, AScanOfRandomRangesLiesOnNoSurfaceAndIsNeitherMatchedNorInserted) {
  const std::uint64_t seed = 5;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> range(0.5, 20.0);
  Scan garbage = ScanAt(2);
  for (std::size_t i = 0; i < garbage.size(); ++i) {
    if (garbage.valid(i)) garbage.ranges_m[i] = range(rng);
  }
  garbage.Classify();
  MapperParams off;
  off.min_surface_fraction = 0.0;
  for (const MapperParams& params : {MapperParams{}, off}) {
    SCOPED_TRACE("min_surface_fraction " + std::to_string(params.min_surface_fraction) +
                 ", seed " + std::to_string(seed));
    IncrementalMapper mapper(params);
    mapper.Process(ScanAt(0));
    const StepResult before = mapper.Process(ScanAt(1));
    const std::size_t segments = mapper.map().segments().size();
    const StepResult step = mapper.Process(garbage);
    EXPECT_LT(step.surface_fraction, 0.3) << Describe(step);
    if (params.min_surface_fraction == 0.0) {
      // Without the test the random ranges are matched like a scan (and may be inserted).
      EXPECT_NE(step.match.status, MatchStatus::kNoSurface) << Describe(step);
      continue;
    }
    EXPECT_EQ(step.match.status, MatchStatus::kNoSurface) << Describe(step);
    EXPECT_NE(step.match.message.find("no surface"), std::string::npos) << step.match.message;
    EXPECT_FALSE(step.inserted);
    EXPECT_EQ(mapper.map().segments().size(), segments);
    // The pose is the prediction: the last estimate moved by the odometry increment.
    const Pose2 predicted =
        before.T_map_robot * ScanAt(1).T_odom_robot->Between(*garbage.T_odom_robot);
    EXPECT_TRUE(SamePose(step.T_map_robot, predicted)) << Describe(step);
    // The next scan matches again.
    const StepResult next = mapper.Process(ScanAt(3));
    EXPECT_TRUE(next.match.usable()) << Describe(next);
    EXPECT_GT(next.surface_fraction, 0.9);
    EXPECT_LT(ErrorM(next.T_map_robot, 3), 0.05) << Describe(next);
  }
}

TEST(IncrementalMapperStep, AMapTheFirstScanCouldNotStartStartsWithTheNextThatCan) {
  // A scanner's first frame may see nothing (every beam "no return") or be garbage (random
  // ranges): the map then starts with the next scan that has a segment, at its odometry pose.
  Scan blind = ScanAt(0);
  for (double& r : blind.ranges_m) r = blind.sensor.max_range_m;
  blind.Classify();
  Scan garbage = ScanAt(0);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> range(0.5, 20.0);
  for (std::size_t i = 0; i < garbage.size(); ++i) {
    if (garbage.valid(i)) garbage.ranges_m[i] = range(rng);
  }
  garbage.Classify();
  for (const Scan& first : {blind, garbage}) {
    SCOPED_TRACE(&first == &blind ? "blind" : "garbage, seed 9");
    IncrementalMapper mapper;
    const StepResult s0 = mapper.Process(first);
    EXPECT_EQ(s0.prediction, Prediction::kFirstScan);
    EXPECT_TRUE(mapper.map().empty());
    EXPECT_TRUE(SamePose(s0.T_map_robot, *first.T_odom_robot)) << Describe(s0);
    if (&first == &garbage) {
      EXPECT_EQ(s0.match.status, MatchStatus::kNoSurface) << Describe(s0);
      EXPECT_FALSE(s0.inserted);
      EXPECT_EQ(mapper.map().num_points(), 0u);
    }
    const StepResult s1 = mapper.Process(ScanAt(1));
    EXPECT_EQ(s1.match.status, MatchStatus::kEmptyMap) << Describe(s1);
    EXPECT_TRUE(s1.inserted);
    EXPECT_FALSE(mapper.map().empty());
    // The prediction: the first scan's odometry pose moved by the odometry increment.
    const Pose2 d = ScanAt(1).T_odom_robot->Between(s1.T_map_robot);
    EXPECT_LT(d.translation().norm() + std::abs(d.theta()), 1e-12) << Describe(s1);
    const StepResult s2 = mapper.Process(ScanAt(2));
    EXPECT_TRUE(s2.match.usable()) << Describe(s2);
    EXPECT_TRUE(s2.inserted);
    EXPECT_LT(ErrorM(s2.T_map_robot, 2), 0.05) << Describe(s2);
  }
}

TEST(MapperParamsValidate, NamesEveryBrokenFieldWithItsValue) {
  EXPECT_TRUE(MapperParams{}.Validate().empty());
  MapperParams p;
  p.retry_below_fraction = 1.5;
  p.min_surface_fraction = -0.5;
  p.motion.max_speed_mps = 0.0;
  p.correlator.initial_gate_m = -1.0;
  const std::vector<Violation> v = p.Validate();
  const auto has = [&v](const std::string& field, const std::string& value) {
    for (const Violation& x : v) {
      if (x.field.find(field) != std::string::npos && x.value == value && !x.rule.empty()) {
        return true;
      }
    }
    return false;
  };
  std::string all;
  for (const Violation& x : v) all += x.field + " = " + x.value + ": " + x.rule + "\n";
  EXPECT_TRUE(has("retry_below_fraction", "1.5")) << all;
  EXPECT_TRUE(has("min_surface_fraction", "-0.5")) << all;
  EXPECT_TRUE(has("max_speed_mps", "0")) << all;
  EXPECT_TRUE(has("initial_gate_m", "-1")) << all;

  const std::string what = InvalidArgumentOf([&p] { IncrementalMapper mapper(p); });
  EXPECT_NE(what.find("retry_below_fraction"), std::string::npos) << what;
  EXPECT_NE(what.find("max_speed_mps"), std::string::npos) << what;
  EXPECT_NE(what.find("initial_gate_m"), std::string::npos) << what;

  MapperParams negative;
  negative.retry_below_fraction = -0.1;
  EXPECT_NE(InvalidArgumentOf([&negative] { IncrementalMapper mapper(negative); })
                .find("retry_below_fraction"),
            std::string::npos);
  MapperParams bounds;
  bounds.retry_below_fraction = 1.0;  // the range's ends are valid
  EXPECT_TRUE(bounds.Validate().empty());
  bounds.retry_below_fraction = 0.0;
  EXPECT_TRUE(bounds.Validate().empty());
}

TEST(ScanAtTheApiEdge, InconsistencyNamesTheBrokenRule) {
  Scan scan = ScanAt(0);
  EXPECT_EQ(scan.Inconsistency(), "");
  EXPECT_TRUE(scan.Consistent());

  Scan sizes = scan;
  sizes.angles_rad.pop_back();
  EXPECT_NE(sizes.Inconsistency().find("angles and"), std::string::npos) << sizes.Inconsistency();

  Scan far = scan;
  far.T_odom_robot = Pose2(1e300, 0.0, 0.0);
  EXPECT_NE(far.Inconsistency().find("T_odom_robot"), std::string::npos) << far.Inconsistency();

  Scan decreasing = scan;
  std::size_t a = 0;
  while (!decreasing.valid(a)) ++a;
  std::size_t b = a + 1;
  while (!decreasing.valid(b)) ++b;
  decreasing.angles_rad[b] = decreasing.angles_rad[a] - 0.01;
  EXPECT_FALSE(decreasing.Consistent());
  const std::string why = decreasing.Inconsistency();
  EXPECT_NE(why.find("valid beam " + std::to_string(b)), std::string::npos) << why;
  EXPECT_NE(why.find("valid beam " + std::to_string(a)), std::string::npos) << why;
  EXPECT_NE(why.find("increase"), std::string::npos) << why;

  // Equal angles do not increase either; an invalid beam's angle is not looked at.
  Scan equal = scan;
  equal.angles_rad[b] = equal.angles_rad[a];
  EXPECT_FALSE(equal.Consistent());
  Scan invalid_beam = scan;
  invalid_beam.status[b] = BeamStatus::kNotFinite;
  invalid_beam.angles_rad[b] = invalid_beam.angles_rad[a] - 0.01;
  EXPECT_TRUE(invalid_beam.Consistent()) << invalid_beam.Inconsistency();
}

TEST(ScanAtTheApiEdge, WhatSanitizeRepairsIsCountedNotThrown) {
  IncrementalMapper mapper;
  mapper.Process(ScanAt(0));
  Scan scan = ScanAt(1);
  scan.angles_rad.resize(scan.angles_rad.size() - 3);  // three ranges without an angle
  scan.status.resize(10);                              // statuses missing
  const StepResult step = mapper.Process(scan);
  EXPECT_EQ(step.sanitized, 3);  // the three ranges cut; the missing statuses are classified
  EXPECT_TRUE(step.match.usable()) << Describe(step);

  Segmenter segmenter;
  EXPECT_FALSE(segmenter.Run(scan).segments.empty());
}

TEST(ScanAtTheApiEdge, AnglesThatDoNotIncreaseThrowInvalidArgument) {
  IncrementalMapper mapper;
  const Scan first = ScanAt(0);
  mapper.Process(first);
  Scan reversed = ScanAt(1);  // beams in the wrong order: Sanitize cannot repair that
  std::reverse(reversed.angles_rad.begin(), reversed.angles_rad.end());

  const std::string what = InvalidArgumentOf([&] { mapper.Process(reversed); });
  EXPECT_NE(what.find("must increase with the index"), std::string::npos) << what;
  EXPECT_EQ(mapper.scans(), 1);  // the mapper is unchanged
  EXPECT_NE(InvalidArgumentOf([&] { mapper.Process(reversed, {}); }).find("increase"),
            std::string::npos);

  Segmenter segmenter;
  EXPECT_NE(InvalidArgumentOf([&] { (void)segmenter.Run(reversed); }).find("increase"),
            std::string::npos);

  const Correlator correlator;
  PosePrior prior;
  prior.T_map_sensor = *ScanAt(1).T_odom_robot;
  EXPECT_NE(InvalidArgumentOf([&] {
              (void)correlator.Match(mapper.map(), reversed, segmenter.Run(first).segments, prior);
            }).find("increase"),
            std::string::npos);
  // The mapper goes on with the next good scan.
  EXPECT_TRUE(mapper.Process(ScanAt(1)).match.usable());
}

TEST(ScanAtTheApiEdge, SegmentBeamsOutsideTheScanThrowInvalidArgument) {
  IncrementalMapper mapper;
  mapper.Process(ScanAt(0));
  const Scan scan = ScanAt(1);
  Segmenter segmenter;
  const std::vector<Segment> segments = segmenter.Run(scan).segments;
  ASSERT_GE(segments.size(), 2u);
  const int n = static_cast<int>(scan.size());
  for (const auto& [first, last] : std::vector<std::pair<int, int>>{{-1, 5}, {5, n}, {9, 8}}) {
    std::vector<Segment> bad = segments;
    bad[1].first_beam = first;
    bad[1].last_beam = last;
    const std::string what = InvalidArgumentOf([&] { mapper.Process(scan, bad); });
    EXPECT_NE(what.find("segment 1 has beams " + std::to_string(first) + ".." +
                        std::to_string(last)),
              std::string::npos)
        << what;
    EXPECT_EQ(mapper.scans(), 1);
  }
  // The segments the mapper's own segmenter gives are taken, with the same step as Process(scan).
  IncrementalMapper same;
  same.Process(ScanAt(0));
  const StepResult given = mapper.Process(scan, segments);
  const StepResult own = same.Process(scan);
  EXPECT_TRUE(SamePose(given.T_map_robot, own.T_map_robot))
      << Describe(given) << " / " << Describe(own);
  EXPECT_EQ(given.segments, own.segments);
}

}  // namespace
}  // namespace navmap
