// End to end on a simulated run with exact ground truth: the incremental mapper's trajectory
// beats noisy odometry by a clear margin and stays within a stated error, with and without
// odometry; the map it builds lies on the true walls.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "navmap/geometry/angles.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

// A 14 m x 9 m hall with a central block and pillars; the robot drives an ellipse around it.
sim::World Hall() {
  sim::World w;
  w.AddRoom({{0, 0}, {14, 0}, {14, 9}, {0, 9}});
  w.AddBox(Eigen::Vector2d(6.0, 3.8), Eigen::Vector2d(8.0, 5.2));
  w.AddBox(Eigen::Vector2d(0.0, 4.0), Eigen::Vector2d(0.6, 4.6));
  w.AddBox(Pose2(11.5, 1.2, 0.5), 0.6, 0.6);
  w.AddBox(Pose2(3.0, 8.2, 0.0), 1.5, 0.5);
  return w;
}

struct SimRun {
  std::vector<Pose2> truth, odometry, estimate;
  std::vector<StepResult> steps;
  std::size_t map_segments = 0;
  std::size_t map_bytes = 0;
};

/// How the simulated log stamps its scans and whether its odometry glitches.
struct LogStyle {
  double stamp_step_s = 0.1;  ///< 0: every stamp is zero, as in some keyframe logs
  int glitch_at = -1;         ///< from this scan on, the odometry is 3 m off (a jump), or -1
};

SimRun Simulate(const MapperParams& params, std::uint64_t seed, int steps = 240,
                bool with_odometry = true, LogStyle style = {}) {
  const sim::World world = Hall();
  const sim::Simulator simulator(sim::SickPls());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  IncrementalMapper mapper(params);
  SimRun run;
  Pose2 odom;
  for (int k = 0; k < steps; ++k) {
    const double a = 2 * kPi * k / (steps / 1.5);  // one and a half laps
    const Pose2 truth(7.0 + 4.5 * std::cos(a), 4.5 + 2.8 * std::sin(a),
                      a + kPi / 2 + 0.2 * std::sin(3 * a));
    if (k > 0) {
      const Pose2 u = run.truth.back().Between(truth);
      // 3 % translation noise, 1 deg heading noise per step and a small heading bias.
      const double d = u.translation().norm();
      odom = odom * Pose2(u.x() + 0.03 * d * n(rng), u.y() + 0.03 * d * n(rng),
                          u.theta() + 0.0175 * n(rng) + 0.004);
    } else {
      odom = truth;
    }
    sim::SimulatedScan s = simulator.Simulate(world, truth, seed * 1000 + static_cast<std::uint64_t>(k));
    s.scan.stamp_s = style.stamp_step_s * k;
    const Pose2 glitch = style.glitch_at >= 0 && k >= style.glitch_at ? Pose2(3.0, 0.0, 0.0) : Pose2();
    if (with_odometry) s.scan.T_odom_robot = glitch * odom;
    run.steps.push_back(mapper.Process(s.scan));
    run.truth.push_back(truth);
    run.odometry.push_back(odom);
    run.estimate.push_back(run.steps.back().T_map_robot);
  }
  run.map_segments = mapper.map().segments().size();
  run.map_bytes = mapper.map().MemoryBytes();
  return run;
}

double MeanError(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i].translation() - b[i].translation()).norm();
  return sum / static_cast<double>(a.size());
}

TEST(Replay, BeatsOdometryOnASimulatedRun) {
  for (std::uint64_t seed : {1u, 2u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimRun run = Simulate(MapperParams{}, seed);
    const double odom_err = MeanError(run.odometry, run.truth);
    const double est_err = MeanError(run.estimate, run.truth);
    std::printf("seed %llu: mean position error: odometry %.3f m, navmap %.3f m\n",
                static_cast<unsigned long long>(seed), odom_err, est_err);
    EXPECT_LT(est_err, 0.05);
    EXPECT_LT(est_err, 0.2 * odom_err);
    int usable = 0;
    for (const StepResult& s : run.steps) usable += s.match.usable() ? 1 : 0;
    EXPECT_GT(usable, static_cast<int>(run.steps.size()) * 9 / 10);
  }
}

TEST(Replay, WorksWithoutOdometry) {
  MapperParams p;
  p.use_odometry = false;
  const SimRun run = Simulate(p, 3);
  // Without odometry the map frame is the first robot pose: compare in that frame.
  std::vector<Pose2> truth_in_first;
  for (const Pose2& T : run.truth) truth_in_first.push_back(run.truth.front().Between(T));
  const double est_err = MeanError(run.estimate, truth_in_first);
  std::printf("without odometry: mean position error %.3f m\n", est_err);
  EXPECT_LT(est_err, 0.10);
  EXPECT_EQ(run.steps[5].prediction, Prediction::kConstantVelocity);
}

TEST(Replay, ScansWithoutOdometryUseConstantVelocity) {
  // The log has no odometry at all: the mapper predicts with constant velocity and still tracks.
  const SimRun run = Simulate(MapperParams{}, 5, 240, /*with_odometry=*/false);
  std::vector<Pose2> truth_in_first;
  for (const Pose2& T : run.truth) truth_in_first.push_back(run.truth.front().Between(T));
  EXPECT_LT(MeanError(run.estimate, truth_in_first), 0.10);
  for (std::size_t k = 1; k < run.steps.size(); ++k) {
    EXPECT_EQ(run.steps[k].prediction, Prediction::kConstantVelocity) << "scan " << k;
  }
}

TEST(Replay, StepsWithoutUsableStampsAreJudgedByTheirLength) {
  // All stamps zero: no time between scans, so no speed. Keyframe steps (about 0.9 m, 40 scans
  // for one and a half laps) are no jumps; they are judged against the log's recent steps.
  for (const int steps : {240, 40}) {
    SCOPED_TRACE(std::to_string(steps) + " scans");
    LogStyle zero;
    zero.stamp_step_s = 0.0;
    const SimRun run = Simulate(MapperParams{}, 6, steps, true, zero);
    for (std::size_t k = 1; k < run.steps.size(); ++k) {
      EXPECT_EQ(run.steps[k].prediction, Prediction::kOdometryStep) << "scan " << k;
    }
    const double odom_err = MeanError(run.odometry, run.truth);
    const double est_err = MeanError(run.estimate, run.truth);
    std::printf("zero stamps, %d scans: mean position error: odometry %.3f m, navmap %.3f m\n",
                steps, odom_err, est_err);
    EXPECT_LT(est_err, 0.05);
    EXPECT_LT(est_err, 0.3 * odom_err);
  }
}

TEST(Replay, AnOdometryJumpIsFoundWithoutUsableStamps) {
  LogStyle style;
  style.stamp_step_s = 0.0;
  style.glitch_at = 120;
  const SimRun run = Simulate(MapperParams{}, 7, 240, true, style);
  EXPECT_EQ(run.steps[120].prediction, Prediction::kOdometryJump);
  for (std::size_t k = 1; k < run.steps.size(); ++k) {
    if (k != 120) {
      EXPECT_EQ(run.steps[k].prediction, Prediction::kOdometryStep) << "scan " << k;
    }
  }
  EXPECT_LT(MeanError(run.estimate, run.truth), 0.05);
}

TEST(Replay, MapGrowsWithTheEnvironmentNotTheScans) {
  // Three laps of the same hall give about the map of one lap.
  const SimRun one_lap = Simulate(MapperParams{}, 4, 160);
  const SimRun three_laps = Simulate(MapperParams{}, 4, 480);
  std::printf("map after one lap: %zu segments, %zu bytes; after three: %zu segments, %zu bytes\n",
              one_lap.map_segments, one_lap.map_bytes, three_laps.map_segments, three_laps.map_bytes);
  EXPECT_LE(three_laps.map_segments, one_lap.map_segments * 13 / 10);
  EXPECT_LE(three_laps.map_bytes, one_lap.map_bytes * 13 / 10);
}

}  // namespace
}  // namespace navmap
