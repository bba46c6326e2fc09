// Tests of the line-extraction metric (true positives, precision and recall against the walls
// a scan sees) and of the fitted lines' expected precision.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/sim/fit_precision.hpp"
#include "navmap/sim/line_metrics.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::sim {
namespace {

bool HasField(const std::vector<Violation>& violations, const std::string& field) {
  for (const auto& v : violations) {
    if (v.field == field) return true;
  }
  return false;
}

std::vector<Segment> SegmentsFrom(const std::vector<VisibleWall>& portions) {
  std::vector<Segment> out;
  for (const auto& v : portions) {
    Segment s;
    s.start = v.start;
    s.end = v.end;
    s.line = v.line;
    s.num_points = v.num_valid_beams;
    s.first_beam = v.first_beam;
    s.last_beam = v.last_beam;
    out.push_back(s);
  }
  return out;
}

VisibleWall Portion(const Eigen::Vector2d& p, const Eigen::Vector2d& q, int points = 50) {
  VisibleWall v;
  v.wall_id = 0;
  v.start = p;
  v.end = q;
  v.line = Line::Through(p, q);
  v.num_beams = v.num_valid_beams = points;
  return v;
}

Segment Detection(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  return SegmentsFrom({Portion(p, q)})[0];
}

TEST(LineMetrics, PerfectDetectionsGivePrecisionAndRecallOne) {
  const Simulator sim(SickPls());
  const World world = RoomWithBoxesWorld();
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimulatedScan s = sim.Simulate(world, SampleFreePoses(world, 1, seed)[0], seed);
    const LineMatchResult r = MatchLines(SegmentsFrom(s.visible_walls), s.visible_walls);
    long expected = 0;
    for (const auto& v : s.visible_walls) expected += LineMatchParams{}.Expected(v);
    EXPECT_GE(expected, 2);
    EXPECT_EQ(r.true_positives, expected);
    EXPECT_EQ(r.ignored, long(s.visible_walls.size()) - expected);
    EXPECT_EQ(r.false_positives, 0);
    EXPECT_EQ(r.false_negatives, 0);
    EXPECT_EQ(r.precision(), 1.0);
    EXPECT_EQ(r.recall(), 1.0);
    EXPECT_NEAR(r.mean_angle_error_rad(), 0.0, 1e-12);
    EXPECT_NEAR(r.mean_rho_error_m(), 0.0, 1e-12);
  }
}

TEST(LineMetrics, ShiftedDetectionIsAFalsePositiveAndAMiss) {
  const VisibleWall truth = Portion({4, -2}, {4, 2});  // alpha 0, rho 4
  const Eigen::Vector2d shift(0.2, 0.0);
  const LineMatchResult r =
      MatchLines({Detection(truth.start + shift, truth.end + shift)}, {truth});
  EXPECT_EQ(r.true_positives, 0);
  EXPECT_EQ(r.false_positives, 1);
  EXPECT_EQ(r.false_negatives, 1);
  EXPECT_EQ(r.precision(), 0.0);
  EXPECT_EQ(r.recall(), 0.0);
  const Eigen::Vector2d small(0.03, 0.0);  // within the 5 cm rho threshold
  const LineMatchResult ok =
      MatchLines({Detection(truth.start + small, truth.end + small)}, {truth});
  EXPECT_EQ(ok.true_positives, 1);
  EXPECT_NEAR(ok.mean_rho_error_m(), 0.03, 1e-12);
}

TEST(LineMetrics, AngleBeyondTheThresholdDoesNotMatch) {
  const VisibleWall truth = Portion({4, -1}, {4, 1});
  for (const double deg : {1.0, 3.0}) {
    const Eigen::Vector2d half = 1.0 * Eigen::Vector2d(-std::sin(deg * kDeg), std::cos(deg * kDeg));
    const Eigen::Vector2d mid = truth.line.Project({0, 0});
    const LineMatchResult r = MatchLines({Detection(mid - half, mid + half)}, {truth});
    EXPECT_EQ(r.true_positives, deg < 2.0 ? 1 : 0) << deg << " deg";
  }
}

TEST(LineMetrics, CollinearDetectionMustOverlap) {
  const VisibleWall truth = Portion({4, 0}, {4, 2});
  const LineMatchResult apart = MatchLines({Detection({4, 3}, {4, 5})}, {truth});
  EXPECT_EQ(apart.true_positives, 0);
  EXPECT_EQ(apart.false_positives, 1);
  EXPECT_EQ(apart.false_negatives, 1);
  // 0.8 m of a 1 m detection on the true portion: 80% of the shorter, a match.
  EXPECT_EQ(MatchLines({Detection({4, 1.2}, {4, 2.2})}, {truth}).true_positives, 1);
  // 0.3 m of a 1 m detection: 30%, no match.
  EXPECT_EQ(MatchLines({Detection({4, 1.7}, {4, 2.7})}, {truth}).true_positives, 0);
  // Reversed endpoints and a flipped normal change nothing.
  Segment flipped = Detection({4, 2}, {4, 0});
  flipped.line = flipped.line.Flipped();
  EXPECT_EQ(MatchLines({flipped}, {truth}).true_positives, 1);
}

TEST(LineMetrics, AssignmentIsOneToOneBestFirst) {
  const VisibleWall truth = Portion({4, -2}, {4, 2});
  const Segment rough = Detection({4.02, -2}, {4.02, 2});
  const Segment exact = Detection({4, -2}, {4, 2});
  const LineMatchResult r = MatchLines({rough, exact}, {truth});
  EXPECT_EQ(r.true_positives, 1);
  EXPECT_EQ(r.false_positives, 1);
  EXPECT_EQ(r.false_negatives, 0);
  ASSERT_EQ(r.matches.size(), 1u);
  EXPECT_EQ(r.matches[0].detection, 1);  // the exact one wins
  // Two walls, two detections: each detection takes its own wall.
  const VisibleWall other = Portion({-2, 3}, {2, 3});
  const LineMatchResult two = MatchLines({Detection({-2, 3}, {2, 3}), exact}, {truth, other});
  EXPECT_EQ(two.true_positives, 2);
  EXPECT_EQ(two.precision(), 1.0);
}

TEST(LineMetrics, PortionsBelowTheLimitsAreIgnored) {
  const VisibleWall few_points = Portion({4, -1}, {4, 1}, 5);
  const VisibleWall short_wall = Portion({-0.1, 3}, {0.1, 3});
  const LineMatchResult r = MatchLines(
      {Detection({4, -1}, {4, 1}), Detection({-0.1, 3}, {0.1, 3})}, {few_points, short_wall});
  EXPECT_EQ(r.true_positives, 0);
  EXPECT_EQ(r.false_positives, 0);
  EXPECT_EQ(r.false_negatives, 0);
  EXPECT_EQ(r.ignored, 2);
  EXPECT_EQ(MatchLines({}, {few_points, short_wall}).false_negatives, 0);
}

TEST(LineMetrics, AccumulatesOverScans) {
  const VisibleWall truth = Portion({4, -2}, {4, 2});
  const LineMatchResult hit = MatchLines({Detection({4.01, -2}, {4.01, 2})}, {truth});
  const LineMatchResult miss = MatchLines({Detection({5, -2}, {5, 2})}, {truth});
  const LineMatchResult total = AccumulateLineMatches({hit, hit, miss});
  EXPECT_EQ(total.true_positives, 2);
  EXPECT_EQ(total.false_positives, 1);
  EXPECT_EQ(total.false_negatives, 1);
  EXPECT_NEAR(total.precision(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(total.recall(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(total.mean_rho_error_m(), 0.01, 1e-12);
  ASSERT_EQ(total.matches.size(), 2u);
  EXPECT_EQ(total.matches[1].scan_index, 1);
}

TEST(LineMetrics, ValidateNamesEachBrokenField) {
  LineMatchParams p;
  p.max_angle_error_rad = 0.0;
  p.max_rho_error_m = -1.0;
  p.min_overlap_fraction = 1.5;
  p.min_points = -1;
  p.min_length_m = -0.1;
  const auto v = p.Validate();
  EXPECT_EQ(v.size(), 5u);
  for (const char* f :
       {"max_angle_error_rad", "max_rho_error_m", "min_overlap_fraction", "min_points",
        "min_length_m"}) {
    EXPECT_TRUE(HasField(v, std::string("LineMatchParams.") + f)) << f;
  }
  try {
    (void)MatchLines({}, {}, p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("LineMatchParams.min_overlap_fraction = 1.5"),
              std::string::npos)
        << e.what();
  }
}

TEST(LineMetrics, NoiseAwareExpectationNeedsTheExpectedFlags) {
  LineMatchParams p;
  p.expectation = Expectation::kNoiseAware;
  const VisibleWall truth = Portion({4, -2}, {4, 2});
  try {
    (void)MatchLines({}, {truth}, p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("kNoiseAware needs the expected flags"),
              std::string::npos)
        << e.what();
  }
  try {
    (void)MatchLines({}, {truth}, std::vector<bool>{}, p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("0 expected flags for 1 portions"), std::string::npos)
        << e.what();
  }
}

// The predicted errors of a portion's least-squares line against the root mean square of the
// fits of its own valid beams over 300 noise draws (5 cm range noise), for the portions with at
// least 20 beams in one scan of each of the three worlds whose predicted angle error is within
// the metric's 2 deg gate (where the expectation is decided; beyond it the small-error
// expansion fails: measured 1.15-1.25 at a predicted 2.3 deg). Measured: 0.92 to 1.14.
TEST(FitPrecision, AgreesWithTheSpreadOfRepeatedFits) {
  const SimSensorParams sensor = SickPls();
  const Simulator sim(sensor);
  for (const World& world : {RoomWithBoxesWorld(), LShapedOfficeWorld(), LongCorridorWorld()}) {
    const Pose2 pose = SampleFreePoses(world, 1, 3)[0];
    const SimulatedScan first = sim.Simulate(world, pose, 1);
    for (std::size_t k = 0; k < first.visible_walls.size(); ++k) {
      const VisibleWall& v = first.visible_walls[k];
      if (v.num_valid_beams < 20) continue;
      const FitPrecision predicted = PredictFitPrecision(first, v, sensor);
      if (predicted.sigma_alpha_rad > LineMatchParams{}.max_angle_error_rad) continue;
      double sum_a2 = 0.0, sum_r2 = 0.0;
      constexpr int kDraws = 300;
      for (int draw = 0; draw < kDraws; ++draw) {
        const SimulatedScan s = sim.Simulate(world, pose, 100 + static_cast<std::uint64_t>(draw));
        std::vector<Eigen::Vector2d> pts;
        for (int i = v.first_beam; i <= v.last_beam; ++i) {
          const auto b = static_cast<std::size_t>(i);
          if (s.scan.valid(b) && s.truth[b].echo) pts.push_back(s.scan.Point(b));
        }
        Line line = LineMoments::Of(pts.data(), static_cast<long>(pts.size())).Fit();
        if (line.normal().dot(v.line.normal()) < 0.0) line = line.Flipped();
        const double da = WrapAngle(line.alpha() - v.line.alpha());
        const double dr = line.rho() - v.line.rho();
        sum_a2 += da * da;
        sum_r2 += dr * dr;
      }
      SCOPED_TRACE("portion of " + std::to_string(v.num_valid_beams) + " beams");
      EXPECT_NEAR(std::sqrt(sum_a2 / kDraws) / predicted.sigma_alpha_rad, 1.0, 0.2);
      EXPECT_NEAR(std::sqrt(sum_r2 / kDraws) / predicted.sigma_rho_m, 1.0, 0.2);
    }
  }
}


}  // namespace
}  // namespace navmap::sim
