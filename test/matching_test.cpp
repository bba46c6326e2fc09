// The correlator on simulated scans with exact ground truth: each matcher recovers the true
// pose from perturbed starts (forward and inverse), falls back on the prior in a corridor, and
// reports unusable matches with a status.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "cost_functions.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/matching/correlator.hpp"
#include "navmap/segmentation/iepf.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

struct Scene {
  NavMap map;
  sim::SimulatedScan scan;  // taken from T_true
  std::vector<Segment> segments;
  Pose2 T_true;
};

// A map built from one scan at T_map, and a second scan at T_true.
Scene MakeScene(const sim::World& world, const Pose2& T_map, const Pose2& T_true,
                std::uint64_t seed, const sim::SimSensorParams& sensor = sim::HokuyoUtm30lx()) {
  const sim::Simulator simulator(sensor);
  IepfSegmenter iepf;
  Scene s;
  const sim::SimulatedScan first = simulator.Simulate(world, T_map, seed);
  s.map.Insert(iepf.Run(first.scan).segments, first.scan, T_map);
  s.scan = simulator.Simulate(world, T_true, seed + 1);
  s.segments = iepf.Run(s.scan.scan).segments;
  s.T_true = T_true;
  return s;
}

PosePrior PriorAt(const Pose2& guess, double sigma_xy, double sigma_theta) {
  PosePrior p;
  p.T_map_sensor = guess;
  p.covariance = Eigen::Vector3d(sigma_xy * sigma_xy, sigma_xy * sigma_xy,
                                 sigma_theta * sigma_theta).asDiagonal();
  return p;
}

std::string Describe(const MatchResult& r, const Pose2& truth) {
  char buf[300];
  std::snprintf(buf, sizeof buf,
                "status %s (%s), estimate (%.4f, %.4f, %.3f deg), truth (%.4f, %.4f, %.3f deg), "
                "matches %d, inliers %d, iterations %d, cost %.3g",
                ToString(r.status), r.message.c_str(), r.T_map_sensor.x(), r.T_map_sensor.y(),
                r.T_map_sensor.theta() / kDeg, truth.x(), truth.y(), truth.theta() / kDeg,
                r.matches, r.inliers, r.iterations, r.final_cost);
  return buf;
}

class MatcherTest : public ::testing::TestWithParam<Matcher> {};

TEST_P(MatcherTest, RecoversTheTruePoseFromPerturbedStarts) {
  CorrelatorParams params;
  params.matcher = GetParam();
  const Correlator correlator(params);
  const sim::World world = sim::RoomWithBoxesWorld();
  const auto poses = sim::SampleFreePoses(world, 10, 21, 0.8);
  ASSERT_FALSE(poses.empty());
  const Pose2 kPerturbations[] = {{0.15, -0.10, 4 * kDeg}, {-0.15, 0.10, -4 * kDeg},
                                  {0.05, 0.20, 2 * kDeg}, {-0.20, -0.05, -2 * kDeg}};
  int k = 0;
  for (const Pose2& T_map : poses) {
    const Pose2 T_true = T_map * Pose2(0.3, 0.1, 5 * kDeg);  // the robot moved a little
    if (!world.IsFree(T_true.translation(), 0.3)) continue;
    // In the room, not the corridor: along a corridor ICP has no constraint (tested below).
    if (T_map.x() > 9.5 || T_true.x() > 9.5) continue;
    const Scene s = MakeScene(world, T_map, T_true, 100 + static_cast<std::uint64_t>(k++));
    for (const Pose2& d : kPerturbations) {
      const MatchResult r = correlator.Match(s.map, s.scan.scan, s.segments,
                                             PriorAt(T_true * d, 0.3, 10 * kDeg));
      SCOPED_TRACE(std::string(ToString(GetParam())) + ": " + Describe(r, T_true));
      EXPECT_TRUE(r.usable());
      // Point-point (the ICP baseline) is limited by the map's 5 cm point grid.
      const bool icp = GetParam() == Matcher::kPointPoint;
      const Pose2 err = T_true.Between(r.T_map_sensor);
      EXPECT_LT(err.translation().norm(), icp ? 0.05 : 0.02);
      EXPECT_LT(std::abs(err.theta()), (icp ? 1.0 : 0.3) * kDeg);
      EXPECT_GT(r.inliers, 50);
      EXPECT_GT(r.iterations, 0);
      // The covariance from the normal equations is symmetric positive definite and small.
      EXPECT_LT((r.covariance - r.covariance.transpose()).norm(), 1e-9);
      EXPECT_GT(r.covariance.determinant(), 0.0);
      EXPECT_LT(r.covariance(0, 0), 0.01);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllMatchers, MatcherTest,
                         ::testing::Values(Matcher::kSegmentSegment, Matcher::kSegmentPoint,
                                           Matcher::kPointPoint),
                         [](const auto& param_info) {
                           std::string n = ToString(param_info.param);
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

TEST(Correlator, CorridorFallsBackOnThePriorAlongTheAxis) {
  // Two parallel 200 m walls: nothing fixes the position along x. The prior is 0.3 m off
  // along x (sigma 0.5 m) and 0.2 m off across; the match must correct the cross-axis offset
  // and the heading, and keep the prior's x instead of sliding.
  sim::World corridor;
  corridor.AddRoom({{-100, -1.2}, {100, -1.2}, {100, 1.2}, {-100, 1.2}});
  const Pose2 T_map(0.0, 0.0, 0.0), T_true(1.0, 0.1, 2 * kDeg);
  const Scene s = MakeScene(corridor, T_map, T_true, 7);
  CorrelatorParams params;
  const Correlator correlator(params);
  const Pose2 guess(T_true.x() + 0.3, T_true.y() - 0.2, T_true.theta() + 1.5 * kDeg);
  PosePrior prior = PriorAt(guess, 0.5, 5 * kDeg);
  const MatchResult r = correlator.Match(s.map, s.scan.scan, s.segments, prior);
  SCOPED_TRACE(Describe(r, T_true));
  EXPECT_EQ(r.status, MatchStatus::kDegenerate);
  EXPECT_TRUE(r.usable());
  EXPECT_NEAR(r.T_map_sensor.y(), T_true.y(), 0.02);
  EXPECT_NEAR(r.T_map_sensor.theta(), T_true.theta(), 0.3 * kDeg);
  EXPECT_NEAR(r.T_map_sensor.x(), guess.x(), 0.05);  // held by the prior
  // Along the axis the covariance is the prior's; across it the scan's, much smaller.
  EXPECT_GT(r.covariance(0, 0), 0.5 * 0.25);
  EXPECT_LT(r.covariance(1, 1), 0.01 * r.covariance(0, 0));
}

TEST(Correlator, PolesBesideACorridorFixItsAxis) {
  // The corridor above, with three poles 8 cm thick standing in it, 0.6-0.7 m from the walls
  // (beyond the first gate of the walls' lines): too short for a segment, their points are on no
  // line, and the map holds each densely. The lines leave the axis unobserved; the poles'
  // points, solved with them, observe it.
  sim::World corridor;
  corridor.AddRoom({{-100, -1.2}, {100, -1.2}, {100, 1.2}, {-100, 1.2}});
  for (const Eigen::Vector2d c : {Eigen::Vector2d(3.5, 0.6), Eigen::Vector2d(4.5, -0.5),
                                  Eigen::Vector2d(6.0, 0.5)}) {
    std::vector<Eigen::Vector2d> pole;
    for (int k = 0; k < 8; ++k) {
      pole.push_back(c + 0.04 * Eigen::Vector2d(std::cos(k * kPi / 4), std::sin(k * kPi / 4)));
    }
    corridor.AddObstacle(pole);
  }
  const Pose2 T_map(0.0, 0.0, 0.0), T_true(1.0, 0.1, 2 * kDeg);
  const Scene s = MakeScene(corridor, T_map, T_true, 7);
  const Pose2 guess(T_true.x() + 0.3, T_true.y() - 0.2, T_true.theta() + 1.5 * kDeg);
  const PosePrior prior = PriorAt(guess, 0.5, 5 * kDeg);
  const MatchResult r = Correlator().Match(s.map, s.scan.scan, s.segments, prior);
  SCOPED_TRACE(Describe(r, T_true));
  EXPECT_EQ(r.status, MatchStatus::kConverged);
  EXPECT_EQ(r.observed_directions, 3);
  EXPECT_NEAR(r.T_map_sensor.x(), T_true.x(), 0.02);
  EXPECT_NEAR(r.T_map_sensor.y(), T_true.y(), 0.02);
  EXPECT_NEAR(r.T_map_sensor.theta(), T_true.theta(), 0.3 * kDeg);
  // Without the point terms the axis keeps the prediction, as in the corridor without poles.
  CorrelatorParams lines_only;
  lines_only.point_terms = false;
  const MatchResult l = Correlator(lines_only).Match(s.map, s.scan.scan, s.segments, prior);
  EXPECT_EQ(l.status, MatchStatus::kDegenerate) << Describe(l, T_true);
  EXPECT_NEAR(l.T_map_sensor.x(), guess.x(), 0.05);
}

TEST(Correlator, UnusableMatchesSayWhy) {
  const sim::World world = sim::RoomWithBoxesWorld();
  const Pose2 T(3.0, 2.0, 0.3);
  const Scene s = MakeScene(world, T, T, 3);
  const Correlator correlator;
  // Empty map.
  const MatchResult empty = correlator.Match(NavMap(), s.scan.scan, s.segments, PriorAt(T, 0.1, 0.05));
  EXPECT_EQ(empty.status, MatchStatus::kEmptyMap);
  EXPECT_FALSE(empty.usable());
  // A scan without valid beams.
  Scan blind = s.scan.scan;
  for (auto& st : blind.status) st = BeamStatus::kMaxRange;
  const MatchResult few = correlator.Match(s.map, blind, {}, PriorAt(T, 0.1, 0.05));
  EXPECT_EQ(few.status, MatchStatus::kTooFewMatches);
  EXPECT_NE(few.message.find("inliers"), std::string::npos) << few.message;
  EXPECT_EQ(few.T_map_sensor.x(), T.x());  // the guess is kept
  // A confident prior 0.5 m away from where the scan fits: with a strong scan match the scan
  // wins (an odometry slip) and says so ...
  const Pose2 off = T * Pose2(0.5, 0.0, 0.0);
  const MatchResult slip = correlator.Match(s.map, s.scan.scan, s.segments, PriorAt(off, 0.02, 0.005));
  EXPECT_TRUE(slip.usable()) << Describe(slip, T);
  EXPECT_NE(slip.message.find("odometry disagrees by"), std::string::npos) << slip.message;
  EXPECT_LT(T.Between(slip.T_map_sensor).translation().norm(), 0.02) << Describe(slip, T);
  EXPECT_GT(slip.prior_mahalanobis, 6.0);
  // ... and when the scan alone is not that strong, the match is rejected against the prior.
  CorrelatorParams strict;
  strict.strong_match_fraction = 1.0;
  const MatchResult rejected =
      Correlator(strict).Match(s.map, s.scan.scan, s.segments, PriorAt(off, 0.02, 0.005));
  EXPECT_EQ(rejected.status, MatchStatus::kRejectedByPrior) << Describe(rejected, T);
  EXPECT_FALSE(rejected.usable());
  EXPECT_NE(rejected.message.find("sigmas from the prior"), std::string::npos) << rejected.message;
  // Without the prior factor the same start converges to the truth.
  const MatchResult free = correlator.Match(s.map, s.scan.scan, s.segments, PriorAt(off, 0.02, 0.005),
                                            /*use_prior=*/false);
  EXPECT_TRUE(free.usable()) << Describe(free, T);
  EXPECT_LT(T.Between(free.T_map_sensor).translation().norm(), 0.02) << Describe(free, T);
}

// Compares a cost function's analytic Jacobian with central differences at `pose`.
void ExpectJacobianMatchesNumeric(const ceres::CostFunction& f, const double* pose) {
  const int m = f.num_residuals();
  std::vector<double> r(static_cast<std::size_t>(m)), J(static_cast<std::size_t>(3 * m));
  const double* params[1] = {pose};
  double* jac[1] = {J.data()};
  ASSERT_TRUE(f.Evaluate(params, r.data(), jac));
  for (int k = 0; k < 3; ++k) {
    double plus[3] = {pose[0], pose[1], pose[2]}, minus[3] = {pose[0], pose[1], pose[2]};
    const double h = 1e-6;
    plus[k] += h;
    minus[k] -= h;
    std::vector<double> rp(static_cast<std::size_t>(m)), rm(static_cast<std::size_t>(m));
    const double* pp[1] = {plus};
    const double* pm[1] = {minus};
    f.Evaluate(pp, rp.data(), nullptr);
    f.Evaluate(pm, rm.data(), nullptr);
    for (int i = 0; i < m; ++i) {
      const double numeric = (rp[static_cast<std::size_t>(i)] - rm[static_cast<std::size_t>(i)]) / (2 * h);
      EXPECT_NEAR(J[static_cast<std::size_t>(i * 3 + k)], numeric, 1e-6 * (1.0 + std::abs(numeric)))
          << "residual " << i << ", parameter " << k;
    }
  }
}

detail::ScanTerm MakeTerm(detail::ScanTerm::Kind kind, const Line& l) {
  detail::ScanTerm t;
  t.kind = kind;
  t.px = 2.0, t.py = 0.5, t.p2x = 1.0, t.p2y = 3.0;
  t.a = l.a(), t.b = l.b(), t.c = l.c();
  t.qx = 1.0, t.qy = -0.3;
  t.w = 20.0;
  return t;
}

TEST(CostFunctions, AnalyticJacobiansMatchNumericOnes) {
  // Each kind of term, alone and all together, inside and beyond the Huber threshold.
  const Line l = Line::FromPolar(0.7, 3.0);
  const std::vector<detail::ScanTerm> all = {MakeTerm(detail::ScanTerm::kPointLine, l),
                                             MakeTerm(detail::ScanTerm::kSegmentLine, l),
                                             MakeTerm(detail::ScanTerm::kPointPoint, l)};
  for (const double theta : {0.0, 1e-8, 1.3, -2.9, 3.14159}) {
    for (const double delta : {1e6, 2.0}) {
      SCOPED_TRACE("theta " + std::to_string(theta) + ", huber " + std::to_string(delta));
      const double pose[3] = {0.4, -1.2, theta};
      for (const detail::ScanTerm& t : all) ExpectJacobianMatchesNumeric(detail::ScanTermsCost({t}, delta), pose);
      ExpectJacobianMatchesNumeric(detail::ScanTermsCost(all, delta), pose);
    }
  }
}

TEST(CostFunctions, SegmentTermIsTheIntegratedSquaredDistance) {
  // Residuals squared sum to (1/sigma^2) * integral over the segment of d(s)^2 ds.
  detail::ScanTerm t;
  t.kind = detail::ScanTerm::kSegmentLine;
  t.px = 0.0, t.py = 1.2, t.p2x = 3.0, t.p2y = 0.5;  // identity pose: d goes 0.2 .. -0.5
  t.a = 0.0, t.b = 1.0, t.c = -1.0;                   // y = 1
  const double L = std::hypot(3.0, 0.7);
  t.w = std::sqrt(L);
  const double pose[3] = {0.0, 0.0, 0.0};
  double r[2];
  detail::EvaluateTerm(t, pose, 1.0, 0.0, r, nullptr);
  const double d1 = 0.2, d2 = -0.5;
  EXPECT_NEAR(r[0] * r[0] + r[1] * r[1], L / 3.0 * (d1 * d1 + d1 * d2 + d2 * d2), 1e-12);
}

TEST(CostFunctions, HuberResidualsSumToTheHuberCost) {
  // Beyond the threshold r'^2 = 2 delta |r| - delta^2, as rho_Huber(r^2).
  detail::ScanTerm t = MakeTerm(detail::ScanTerm::kPointLine, Line::FromImplicit(1.0, 0.0, -1.0));
  t.px = 1.5, t.py = 0.0, t.w = 10.0;  // r = 10 * 0.5 = 5
  const double pose[3] = {0.0, 0.0, 0.0};
  const double* params[1] = {pose};
  double r = 0.0;
  detail::ScanTermsCost(std::vector<detail::ScanTerm>{t}, 2.0).Evaluate(params, &r, nullptr);
  EXPECT_NEAR(r * r, 2.0 * 2.0 * 5.0 - 4.0, 1e-12);
}

TEST(Correlator, ValidateNamesEveryBrokenField) {
  CorrelatorParams p;
  p.initial_gate_m = 0.1;
  p.final_gate_m = 0.2;
  p.rounds = 0;
  p.point_stride = 0;
  const auto v = p.Validate();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].field, "CorrelatorParams.final_gate_m");
  EXPECT_EQ(v[0].rule, "must be in (0, initial_gate_m]");
  EXPECT_EQ(v[1].field, "CorrelatorParams.rounds");
  EXPECT_EQ(v[2].field, "CorrelatorParams.point_stride");
  EXPECT_THROW(Correlator{p}, InvalidArgument);
  EXPECT_EQ(ParseMatcher("segment-point"), Matcher::kSegmentPoint);
  EXPECT_FALSE(ParseMatcher("icp").has_value());
}

}  // namespace
}  // namespace navmap
