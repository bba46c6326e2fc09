#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/segmentation/segment.hpp"

namespace navmap {
namespace {

void ExpectPoseNear(const Pose2& a, const Pose2& b, double tol = 1e-12) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(WrapAngle(a.theta() - b.theta()), 0.0, tol);
}

TEST(WrapAngle, KeepsAnglesInHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.0), 0.0);
  EXPECT_NEAR(WrapAngle(kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(-kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-kPi + 1e-9), -kPi + 1e-9, 1e-12);
  EXPECT_NEAR(WrapAngle(2 * kPi + 0.25), 0.25, 1e-12);
}

TEST(Pose2, ComposeInverseIsIdentity) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-10, 10), ang(-kPi, kPi);
  for (int i = 0; i < 200; ++i) {
    SCOPED_TRACE("seed 7, sample " + std::to_string(i));
    const Pose2 T(u(rng), u(rng), ang(rng));
    ExpectPoseNear(T * T.Inverse(), Pose2(), 1e-12);
    ExpectPoseNear(T.Inverse() * T, Pose2(), 1e-12);
    const Pose2 S(u(rng), u(rng), ang(rng));
    ExpectPoseNear(T.Between(T * S), S, 1e-11);
    // Composition acts on points like applying one transform after the other.
    const Eigen::Vector2d p(u(rng), u(rng));
    EXPECT_LT(((T * S) * p - T * (S * p)).norm(), 1e-12);
  }
}

TEST(Pose2, NamesBothFrames) {
  // T_world_robot: robot at (1, 2) facing +y. A point 1 m ahead of the robot is at (1, 3).
  const Pose2 T_world_robot(1.0, 2.0, kPi / 2);
  const Eigen::Vector2d p_world = T_world_robot * Eigen::Vector2d(1.0, 0.0);
  EXPECT_NEAR(p_world.x(), 1.0, 1e-15);
  EXPECT_NEAR(p_world.y(), 3.0, 1e-15);
}

TEST(Pose2, SmallPerturbationsAndAnglesNearPi) {
  const Pose2 a(0, 0, kPi - 1e-8), b(0, 0, 2e-8);
  EXPECT_NEAR((a * b).theta(), -kPi + 1e-8, 1e-12);
  const Pose2 c(1e-8, -1e-8, 1e-8);
  ExpectPoseNear(c.Inverse(), Pose2(-1e-8, 1e-8, -1e-8), 1e-15);
}

TEST(Line, ImplicitFormIsNormalised) {
  const Line l = Line::FromImplicit(3.0, 4.0, -10.0);
  EXPECT_NEAR(l.a() * l.a() + l.b() * l.b(), 1.0, 1e-15);
  EXPECT_NEAR(l.c(), -2.0, 1e-15);
  EXPECT_NEAR(l.rho(), 2.0, 1e-15);
}

TEST(Line, SignedDistanceIsNegativeBetweenOriginAndLine) {
  // The paper's eq. 9: d < 0 between the origin and the line, d > 0 beyond it.
  const Line l = Line::Through({2.0, -1.0}, {2.0, 1.0});  // x = 2
  EXPECT_NEAR(l.SignedDistance({0.0, 0.0}), -2.0, 1e-15);
  EXPECT_NEAR(l.SignedDistance({1.0, 5.0}), -1.0, 1e-15);
  EXPECT_NEAR(l.SignedDistance({3.5, -7.0}), 1.5, 1e-15);
  // Independent of the order of the points.
  const Line r = Line::Through({2.0, 1.0}, {2.0, -1.0});
  EXPECT_NEAR(r.SignedDistance({3.5, -7.0}), 1.5, 1e-15);
  // Lines parallel to either axis are fine (no explicit slope form).
  const Line h = Line::Through({-1.0, -3.0}, {4.0, -3.0});
  EXPECT_NEAR(h.SignedDistance({0.0, -4.0}), 1.0, 1e-15);
}

TEST(Line, PolarFormRoundTrip) {
  for (double alpha = -3.0; alpha < 3.1; alpha += 0.5) {
    const Line l = Line::FromPolar(alpha, 1.5);
    EXPECT_NEAR(WrapAngle(l.alpha() - alpha), 0.0, 1e-12);
    EXPECT_NEAR(l.rho(), 1.5, 1e-12);
    const Eigen::Vector2d foot = 1.5 * l.normal();
    EXPECT_NEAR(l.SignedDistance(foot), 0.0, 1e-12);
    EXPECT_NEAR(l.direction().dot(l.normal()), 0.0, 1e-15);
    EXPECT_NEAR(l.Distance(l.Project({3.0, -2.0})), 0.0, 1e-12);
  }
}

TEST(Line, TransformMovesLineWithPoints) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-5, 5), ang(-kPi, kPi);
  for (int i = 0; i < 100; ++i) {
    SCOPED_TRACE("seed 11, sample " + std::to_string(i));
    const Eigen::Vector2d p(u(rng), u(rng)), q(u(rng), u(rng)), x(u(rng), u(rng));
    const Line l_b = Line::Through(p, q);
    const Pose2 T_a_b(u(rng), u(rng), ang(rng));
    const Line l_a = l_b.TransformedBy(T_a_b);
    EXPECT_NEAR(l_a.SignedDistance(T_a_b * x), l_b.SignedDistance(x), 1e-10);
  }
}

TEST(LineMoments, FitRecoversLineFarFromOrigin) {
  // Points on a line 1 km away: Welford moments keep the fit exact.
  const Line truth = Line::FromPolar(0.3, 1000.0);
  LineMoments m;
  for (int i = 0; i < 50; ++i) m.Add(truth.Project({0.0, 0.0}) + (i * 0.01) * truth.direction());
  const Line fit = m.Fit();
  EXPECT_NEAR(WrapAngle(fit.alpha() - 0.3), 0.0, 1e-9);
  EXPECT_NEAR(fit.rho(), 1000.0, 1e-6);
  EXPECT_NEAR(m.SquaredResidualSum(fit), 0.0, 1e-9);
}

TEST(LineMoments, MergeEqualsSequentialAdds) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  LineMoments all, a, b;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector2d p(2.0 + n(rng), 0.5 * i + 0.1 * n(rng));
    all.Add(p);
    (i < 13 ? a : b).Add(p);
  }
  a.Merge(b);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_NEAR(WrapAngle(a.Fit().alpha() - all.Fit().alpha()), 0.0, 1e-12);
  EXPECT_NEAR(a.Fit().rho(), all.Fit().rho(), 1e-12);
}

TEST(LineMoments, RemoveUndoesAdd) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 30; ++i) pts.emplace_back(100.0 + n(rng), -50.0 + 0.2 * i + 0.05 * n(rng));
  LineMoments all = LineMoments::Of(pts.data(), 30);
  all.Remove(pts.front());
  all.Remove(pts.back());
  const LineMoments inner = LineMoments::Of(pts.data() + 1, 28);
  EXPECT_EQ(all.count(), 28);
  EXPECT_LT((all.centroid() - inner.centroid()).norm(), 1e-10);
  EXPECT_NEAR(WrapAngle(all.Fit().alpha() - inner.Fit().alpha()), 0.0, 1e-9);
  EXPECT_NEAR(all.Fit().rho(), inner.Fit().rho(), 1e-8);
  LineMoments one;
  one.Add(pts[0]);
  one.Remove(pts[0]);
  EXPECT_EQ(one.count(), 0);
}

TEST(LineMoments, SquaredDistanceToFitMatchesFittedLine) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 0.05);
  for (double alpha : {0.0, 0.7, kPi / 2, -2.0, kPi}) {
    const Line truth = Line::FromPolar(alpha, 3.0);
    LineMoments m;
    for (int i = 0; i < 30; ++i) {
      m.Add(truth.Project({0, 0}) + (0.1 * i - 1.5) * truth.direction() + n(rng) * truth.normal());
    }
    const Eigen::Vector2d probe(1.0, -2.0);
    EXPECT_NEAR(std::sqrt(m.SquaredDistanceToFit(probe)), m.Fit().Distance(probe), 1e-9)
        << "alpha " << alpha;
  }
}

TEST(LineMoments, CovarianceMatchesMonteCarlo) {
  // 1-sigma 2 cm noise on 40 points along a 2 m wall at 3 m: compare the first-order covariance
  // of (alpha, rho) with the empirical one over many noisy fits.
  const Line truth = Line::FromPolar(0.4, 3.0);
  const double sigma = 0.02;
  std::mt19937_64 rng(13);
  std::normal_distribution<double> n(0.0, sigma);
  std::vector<Eigen::Vector2d> samples;
  LineCovariance predicted = LineCovariance::Zero();
  for (int trial = 0; trial < 4000; ++trial) {
    LineMoments m;
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector2d on = truth.Project({0, 0}) + (0.05 * i + 0.5) * truth.direction();
      m.Add(on + Eigen::Vector2d(n(rng), n(rng)));
    }
    const Line fit = m.Fit();
    samples.emplace_back(WrapAngle(fit.alpha() - 0.4), fit.rho() - 3.0);
    if (trial == 0) predicted = m.Covariance(fit, sigma * sigma);
  }
  Eigen::Matrix2d emp = Eigen::Matrix2d::Zero();
  for (const auto& s : samples) emp += s * s.transpose();
  emp /= static_cast<double>(samples.size());
  EXPECT_NEAR(emp(0, 0) / predicted(0, 0), 1.0, 0.1);
  EXPECT_NEAR(emp(1, 1) / predicted(1, 1), 1.0, 0.1);
  EXPECT_NEAR(emp(0, 1) / predicted(0, 1), 1.0, 0.15);
}

TEST(CompactSegment, FitsInPaperBudgetAndRoundTrips) {
  EXPECT_LE(sizeof(CompactSegment), 48u);
  Segment s;
  s.line = Line::Through({1.0, 2.0}, {4.0, 6.0});
  s.start = {1.0, 2.0};
  s.end = {4.0, 6.0};
  s.num_points = 42;
  const CompactSegment c = CompactSegment::From(s);
  EXPECT_FLOAT_EQ(c.length_m, 5.0f);
  EXPECT_EQ(c.num_points, 42u);
  EXPECT_NEAR(c.line().SignedDistance({10.0, -3.0}), s.line.SignedDistance({10.0, -3.0}), 1e-5);
  EXPECT_NEAR(c.direction[0] * c.normal[0] + c.direction[1] * c.normal[1], 0.0, 1e-6);
}

TEST(Segment, DistanceToSegmentClampsToEndpoints) {
  Segment s;
  s.start = {0.0, 0.0};
  s.end = {2.0, 0.0};
  EXPECT_NEAR(s.DistanceTo({1.0, 0.5}), 0.5, 1e-15);
  EXPECT_NEAR(s.DistanceTo({3.0, 0.0}), 1.0, 1e-15);
  EXPECT_NEAR(s.DistanceTo({-3.0, 4.0}), 5.0, 1e-15);
}

}  // namespace
}  // namespace navmap
