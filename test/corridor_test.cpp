// Issue 9, item 1: a straight corridor that no scan sees the end of (two walls 200 m long, a
// 30 m scanner). The scans constrain the cross-axis position and the heading, never the
// position along the axis: there the mapper must follow the odometry exactly, whatever the
// inliers. With exact odometry nothing drifts along the axis; with odometry 2 % too long and a
// heading drift, the axis follows the odometry while the cross-axis position and the heading
// follow the scans.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "navmap/geometry/angles.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

constexpr double kStepM = 0.5;
constexpr int kSteps = 60;  // 30 m

struct Outcome {
  Pose2 last_truth, last_estimate, last_odometry;
  int degenerate = 0;
};

// Drives down the corridor's middle, 1 cm to the left of it and 1 degree off its axis, with a
// weave; the odometry's steps are the true ones, `scale` times too long and turned by
// `drift_rad_per_m` per metre.
Outcome Drive(double scale, double drift_rad_per_m) {
  sim::World corridor;
  corridor.AddRoom({{-100, -1.2}, {100, -1.2}, {100, 1.2}, {-100, 1.2}});
  const sim::Simulator simulator(sim::HokuyoUtm30lx());
  IncrementalMapper mapper;
  Outcome run;
  Pose2 truth(0.0, 0.01, 1.0 * kDeg), odometry = truth;
  for (int k = 0; k <= kSteps; ++k) {
    if (k > 0) {
      const Pose2 step(kStepM, 0.0, (k % 6 < 3 ? 0.4 : -0.4) * kDeg);
      truth = truth * step;
      odometry = odometry * Pose2(scale * step.x(), 0.0, step.theta() + drift_rad_per_m * kStepM);
    }
    sim::SimulatedScan s = simulator.Simulate(corridor, truth, 100 + static_cast<std::uint64_t>(k));
    s.scan.stamp_s = 0.5 * k;
    s.scan.T_odom_robot = odometry;
    const StepResult r = mapper.Process(s.scan);
    run.degenerate += r.match.status == MatchStatus::kDegenerate;
    run.last_truth = truth;
    run.last_estimate = r.T_map_robot;
    run.last_odometry = odometry;
  }
  return run;
}

std::string Describe(const Outcome& r) {
  char text[240];
  std::snprintf(text, sizeof text,
                "truth (%.4f, %.4f, %.3f deg), estimate (%.4f, %.4f, %.3f deg), odometry (%.4f, "
                "%.4f, %.3f deg), %d degenerate matches",
                r.last_truth.x(), r.last_truth.y(), r.last_truth.theta() / kDeg,
                r.last_estimate.x(), r.last_estimate.y(), r.last_estimate.theta() / kDeg,
                r.last_odometry.x(), r.last_odometry.y(), r.last_odometry.theta() / kDeg,
                r.degenerate);
  return text;
}

TEST(Corridor, ExactOdometryDoesNotDriftAlongTheAxis) {
  const Outcome r = Drive(1.0, 0.0);
  SCOPED_TRACE(Describe(r));
  EXPECT_GE(r.degenerate, kSteps - 1);  // every match says the axis is not observed
  // Along the axis: within 0.1 % of the 30 m driven (the target).
  const double along = r.last_estimate.x() - r.last_truth.x();
  EXPECT_LE(std::abs(along), 0.001 * kSteps * kStepM);
  EXPECT_NEAR(r.last_estimate.y(), r.last_truth.y(), 0.02);
  EXPECT_NEAR(r.last_estimate.theta(), r.last_truth.theta(), 0.2 * kDeg);
}

TEST(Corridor, TheAxisFollowsBiasedOdometryAndTheScansTheRest) {
  // 2 % too long and 0.5 degree per metre of heading drift: after 30 m the odometry is 0.6 m
  // ahead, 15 degrees off and about 4 m to the side.
  const Outcome r = Drive(1.02, 0.5 * kDeg);
  SCOPED_TRACE(Describe(r));
  // Along the axis the estimate has moved as far as the odometry says it has moved
  // (2 % more than the truth), within 0.1 % of the distance.
  const double expected_x = r.last_truth.x() + 0.02 * kSteps * kStepM;
  EXPECT_NEAR(r.last_estimate.x(), expected_x, 0.001 * kSteps * kStepM + 0.02);
  // Across it and in heading, the scans.
  EXPECT_NEAR(r.last_estimate.y(), r.last_truth.y(), 0.02);
  EXPECT_NEAR(r.last_estimate.theta(), r.last_truth.theta(), 0.2 * kDeg);
  EXPECT_GT(std::abs(r.last_odometry.y() - r.last_truth.y()), 1.0);  // the odometry did drift
}

}  // namespace
}  // namespace navmap
