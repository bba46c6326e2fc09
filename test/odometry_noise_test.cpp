/// @file
/// Tests of the benchmark generators of navmap/eval: corrupted odometry (Thrun's odometry
/// motion model plus scale error and heading drift: the statistics of many seeded samples match
/// the model, no noise reproduces the reference, a seed reproduces its run) and relations made
/// from a reference (zero error against itself, the revisit rules, the file round trip).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/eval/odometry_noise.hpp"
#include "navmap/eval/reference_relations.hpp"
#include "navmap/eval/relations.hpp"
#include "navmap/geometry/angles.hpp"

namespace navmap::eval {
namespace {

/// A trajectory of `steps` + 1 poses, each step the motion `T_step`, 1 s apart.
Trajectory Repeated(const Pose2& T_step, int steps) {
  Trajectory t{{0.0, Pose2(2.0, -1.0, 0.3)}};
  for (int k = 1; k <= steps; ++k) t.push_back({k * 1.0, t.back().T_world_robot * T_step});
  return t;
}

/// A random walk with forward, backward, sideways, in-place and tiny steps, 1 s apart.
Trajectory RandomWalk(std::uint64_t seed, int steps) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Trajectory t{{0.0, Pose2(u(rng), u(rng), kPi * u(rng))}};
  for (int k = 1; k <= steps; ++k) {
    const double scale = (k % 7 == 0) ? 0.0 : (k % 11 == 0 ? 1e-4 : 1.0);
    const Pose2 step(scale * 1.2 * u(rng), scale * 0.5 * u(rng), 0.6 * u(rng));
    t.push_back({k * 1.0, t.back().T_world_robot * step});
  }
  return t;
}

/// Three laps of a circle of radius 5 m in 1 m steps, 1 s apart: places revisited every lap.
Trajectory Laps() {
  const double dtheta = 1.0 / 5.0;
  return Repeated(ComposeStep(0.5 * dtheta, 2.0 * 5.0 * std::sin(0.5 * dtheta), 0.5 * dtheta),
                  static_cast<int>(3.0 * 2.0 * kPi / dtheta));
}

OdometryNoiseParams Exact() {
  OdometryNoiseParams p;
  p.alpha1 = p.alpha2 = p.alpha3 = p.alpha4 = 0.0;
  p.scale_error = 0.0;
  p.heading_drift_rad_per_m = 0.0;
  return p;
}

struct Moments {
  double mean = 0.0, var = 0.0;
};

Moments Of(const std::vector<double>& v) {
  Moments m;
  for (const double x : v) m.mean += x / static_cast<double>(v.size());
  for (const double x : v) m.var += (x - m.mean) * (x - m.mean) / static_cast<double>(v.size());
  return m;
}

/// Checks that `samples` have the given mean and variance: the mean within 5 standard errors,
/// the variance within 5 % (about 5 standard errors for 20,000 Gaussian samples).
void ExpectMoments(const std::vector<double>& samples, double mean, double var, const char* what) {
  const Moments m = Of(samples);
  const double n = static_cast<double>(samples.size());
  EXPECT_NEAR(m.mean, mean, 5.0 * std::sqrt(var / n) + 1e-12) << what;
  EXPECT_NEAR(m.var, var, 0.05 * var + 1e-15) << what;
}

TEST(OdometryNoise, StatisticsOfOneRepeatedStepMatchTheModel) {
  const Pose2 T_step = ComposeStep(12.0 * kDeg, 1.0, -5.0 * kDeg);
  const Trajectory reference = Repeated(T_step, 20000);
  for (const bool biased : {false, true}) {
    OdometryNoiseParams params;
    if (!biased) params.scale_error = params.heading_drift_rad_per_m = 0.0;
    params.seed = 42;
    const Trajectory odometry = CorruptOdometry(reference, params);
    ASSERT_EQ(odometry.size(), reference.size());
    const OdometryStep truth = DecomposeStep(T_step, params);
    std::vector<double> rot1, trans, rot2;
    for (std::size_t k = 1; k < odometry.size(); ++k) {
      const OdometryStep s =
          DecomposeStep(odometry[k - 1].T_world_robot.Between(odometry[k].T_world_robot), params);
      rot1.push_back(s.rot1_rad - truth.rot1_rad);
      trans.push_back(s.trans_m - truth.trans_m);
      rot2.push_back(s.rot2_rad - truth.rot2_rad);
    }
    const double scale = 1.0 + params.scale_error;
    const double half_drift = 0.5 * params.heading_drift_rad_per_m * truth.trans_m;
    SCOPED_TRACE(biased ? "with scale error and drift" : "noise only");
    ExpectMoments(rot1, half_drift, truth.var_rot1, "rot1");
    ExpectMoments(trans, params.scale_error * truth.trans_m, scale * scale * truth.var_trans,
                  "trans");
    ExpectMoments(rot2, half_drift, truth.var_rot2, "rot2");
  }
}

TEST(OdometryNoise, VariancesFollowTheModelWithFoldingAndShortSteps) {
  OdometryNoiseParams p;
  p.alpha1 = 0.1, p.alpha2 = 0.2, p.alpha3 = 0.3, p.alpha4 = 0.4;
  const OdometryStep forward = DecomposeStep(ComposeStep(0.3, 2.0, -0.1), p);
  EXPECT_NEAR(forward.rot1_rad, 0.3, 1e-12);
  EXPECT_NEAR(forward.trans_m, 2.0, 1e-12);
  EXPECT_NEAR(forward.rot2_rad, -0.1, 1e-12);
  EXPECT_NEAR(forward.var_rot1, 0.1 * 0.09 + 0.2 * 4.0, 1e-12);
  EXPECT_NEAR(forward.var_trans, 0.3 * 4.0 + 0.4 * (0.09 + 0.01), 1e-12);
  EXPECT_NEAR(forward.var_rot2, 0.1 * 0.01 + 0.2 * 4.0, 1e-12);
  // Backing up 2 m while turning 0.2 rad: rot1 = pi - 0.3 enters as 0.3, not as ~2.8 rad, and
  // rot2 = 0.5 - pi as 0.5.
  const OdometryStep backward =
      DecomposeStep(Pose2(-2.0 * std::cos(0.3), 2.0 * std::sin(0.3), 0.2), p);
  EXPECT_NEAR(std::fabs(backward.rot1_rad), kPi - 0.3, 1e-12);
  EXPECT_NEAR(backward.var_rot1, 0.1 * 0.09 + 0.2 * 4.0, 1e-12);
  EXPECT_NEAR(backward.var_rot2, 0.1 * 0.25 + 0.2 * 4.0, 1e-12);
  // A 1 mm step has no bearing: the rotation is all in rot2 for the variances.
  const OdometryStep in_place = DecomposeStep(Pose2(0.0, 0.001, 0.5), p);
  EXPECT_NEAR(in_place.var_rot1, 0.2 * 1e-6, 1e-15);
  EXPECT_NEAR(in_place.var_rot2, 0.1 * 0.25 + 0.2 * 1e-6, 1e-15);
  EXPECT_NEAR(in_place.var_trans, 0.3 * 1e-6 + 0.4 * 0.25, 1e-15);
}

TEST(OdometryNoise, NormalisedResidualsOfVariedStepsAreStandardNormal) {
  const Trajectory reference = RandomWalk(7, 30000);
  OdometryNoiseParams params;
  params.scale_error = params.heading_drift_rad_per_m = 0.0;
  // Steps without a bearing are left out: their rot1 is arbitrary.
  const Trajectory odometry = CorruptOdometry(reference, params);
  std::vector<double> z_rot1, z_trans, z_rot2;
  for (std::size_t k = 1; k < reference.size(); ++k) {
    const OdometryStep truth = DecomposeStep(
        reference[k - 1].T_world_robot.Between(reference[k].T_world_robot), params);
    if (truth.trans_m < 0.05) continue;
    // The noisy parts, read off the corrupted increment exactly.
    const Pose2 T_noisy = odometry[k - 1].T_world_robot.Between(odometry[k].T_world_robot);
    const double rot1 = std::atan2(T_noisy.y(), T_noisy.x());
    z_rot1.push_back(WrapAngle(rot1 - truth.rot1_rad) / std::sqrt(truth.var_rot1));
    z_trans.push_back((T_noisy.translation().norm() - truth.trans_m) / std::sqrt(truth.var_trans));
    z_rot2.push_back(WrapAngle(T_noisy.theta() - rot1 - truth.rot2_rad) /
                     std::sqrt(truth.var_rot2));
  }
  ASSERT_GT(z_trans.size(), 15000u);
  ExpectMoments(z_rot1, 0.0, 1.0, "normalised rot1 residuals");
  ExpectMoments(z_trans, 0.0, 1.0, "normalised translation residuals");
  ExpectMoments(z_rot2, 0.0, 1.0, "normalised rot2 residuals");
}

TEST(OdometryNoise, NoNoiseReproducesTheReference) {
  const Trajectory reference = RandomWalk(3, 2000);
  const Trajectory odometry = CorruptOdometry(reference, Exact());
  ASSERT_EQ(odometry.size(), reference.size());
  EXPECT_EQ(odometry[0].T_world_robot.x(), reference[0].T_world_robot.x());
  EXPECT_EQ(odometry[0].T_world_robot.y(), reference[0].T_world_robot.y());
  EXPECT_EQ(odometry[0].T_world_robot.theta(), reference[0].T_world_robot.theta());
  for (std::size_t k = 0; k < reference.size(); ++k) {
    EXPECT_EQ(odometry[k].stamp_s, reference[k].stamp_s);
    const Pose2 E = reference[k].T_world_robot.Between(odometry[k].T_world_robot);
    ASSERT_LT(E.translation().norm(), 1e-9) << "pose " << k;
    ASSERT_LT(std::fabs(E.theta()), 1e-12) << "pose " << k;
  }
}

TEST(OdometryNoise, FirstPoseIsTheReferencesAndASeedRepeatsItsRun) {
  const Trajectory reference = RandomWalk(5, 300);
  OdometryNoiseParams params;
  params.seed = 99;
  const Trajectory a = CorruptOdometry(reference, params);
  const Trajectory b = CorruptOdometry(reference, params);
  params.seed = 100;
  const Trajectory c = CorruptOdometry(reference, params);
  EXPECT_EQ(a[0].T_world_robot.x(), reference[0].T_world_robot.x());
  EXPECT_EQ(a[0].T_world_robot.theta(), reference[0].T_world_robot.theta());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].T_world_robot.x(), b[k].T_world_robot.x()) << "pose " << k;
    ASSERT_EQ(a[k].T_world_robot.theta(), b[k].T_world_robot.theta()) << "pose " << k;
  }
  EXPECT_NE(a.back().T_world_robot.x(), c.back().T_world_robot.x());
  EXPECT_TRUE(CorruptOdometry({}, params).empty());
}

TEST(OdometryNoise, SamplersAreStandardAndFixedBySeed) {
  std::mt19937_64 rng(1);
  std::vector<double> z;
  for (int i = 0; i < 40000; ++i) z.push_back(StandardNormal(rng));
  ExpectMoments(z, 0.0, 1.0, "StandardNormal");
  std::mt19937_64 a(5), b(5);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(StandardNormal(a), StandardNormal(b));
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const std::uint64_t k = UniformIndex(rng, 7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (const int c : counts) EXPECT_NEAR(c, 10000, 500);
  EXPECT_EQ(UniformIndex(rng, 1), 0u);
}

TEST(OdometryNoise, ValidationNamesEveryBrokenRule) {
  OdometryNoiseParams p;
  p.alpha1 = -1.0;
  p.alpha4 = std::nan("");
  p.scale_error = -1.0;
  p.heading_drift_rad_per_m = INFINITY;
  p.min_bearing_step_m = -0.1;
  try {
    (void)CorruptOdometry(RandomWalk(1, 3), p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.violations().size(), 5u) << what;
    for (const char* expected : {"alpha1 = -1: must be finite and >= 0",
                                 "alpha4 = nan: must be finite and >= 0",
                                 "scale_error = -1: must be finite and > -1",
                                 "heading_drift_rad_per_m = inf: must be finite",
                                 "min_bearing_step_m = -0.1: must be finite and >= 0"}) {
      EXPECT_NE(what.find(std::string("OdometryNoiseParams.") + expected), std::string::npos)
          << what;
    }
  }
}

TEST(ReferenceRelations, TheReferenceHasNoErrorAgainstItself) {
  const Trajectory reference = Laps();
  const ReferenceRelations relations = MakeReferenceRelations(reference);
  ASSERT_EQ(relations.local.size(), reference.size() - 1);
  ASSERT_FALSE(relations.revisits.empty());
  for (const auto* set : {&relations.local, &relations.revisits}) {
    const RelationsResult r = EvaluateRelations(reference, *set);
    EXPECT_EQ(r.used, static_cast<long>(set->size()));
    EXPECT_EQ(r.skipped, 0);
    EXPECT_LT(r.translational_m.max, 1e-9);
    EXPECT_LT(r.rotational_deg.max, 1e-9);
  }
  // And corrupted odometry has an error on both.
  const Trajectory odometry = CorruptOdometry(reference);
  EXPECT_GT(EvaluateRelations(odometry, relations.local).translational_m.mean, 0.005);
  EXPECT_GT(EvaluateRelations(odometry, relations.revisits).translational_m.mean, 0.05);
}

TEST(ReferenceRelations, LocalRelationsAreTheConsecutiveSteps) {
  const Trajectory reference = RandomWalk(11, 50);
  const ReferenceRelations relations = MakeReferenceRelations(reference);
  for (std::size_t k = 0; k < relations.local.size(); ++k) {
    const Relation& r = relations.local[k];
    EXPECT_EQ(r.t1_s, reference[k].stamp_s);
    EXPECT_EQ(r.t2_s, reference[k + 1].stamp_s);
    const Pose2 E = (reference[k].T_world_robot * r.T_1_2).Between(reference[k + 1].T_world_robot);
    EXPECT_LT(E.translation().norm() + std::fabs(E.theta()), 1e-12);
  }
}

/// The pairs the revisit rule admits, by brute force over the stamps and positions.
std::set<std::pair<double, double>> Admitted(const Trajectory& t,
                                             const ReferenceRelationsParams& p) {
  std::set<std::pair<double, double>> pairs;
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t j = i + 1; j < t.size(); ++j) {
      const double d = (t[j].T_world_robot.translation() - t[i].T_world_robot.translation()).norm();
      if (t[j].stamp_s - t[i].stamp_s > p.revisit_min_dt_s && d <= p.revisit_max_distance_m) {
        pairs.insert({t[i].stamp_s, t[j].stamp_s});
      }
    }
  }
  return pairs;
}

TEST(ReferenceRelations, RevisitsFollowTheRulesAndTheCap) {
  const Trajectory reference = Laps();
  ReferenceRelationsParams params;
  const auto admitted = Admitted(reference, params);
  ASSERT_GT(admitted.size(), 30u);
  params.max_revisits = 100000;
  const ReferenceRelations all = MakeReferenceRelations(reference, params);
  EXPECT_EQ(all.revisit_candidates, static_cast<long>(admitted.size()));
  std::set<std::pair<double, double>> got;
  for (const Relation& r : all.revisits) got.insert({r.t1_s, r.t2_s});
  EXPECT_EQ(got, admitted) << "under the cap every admitted pair is kept";

  params.max_revisits = 25;
  params.seed = 3;
  const ReferenceRelations capped = MakeReferenceRelations(reference, params);
  const ReferenceRelations again = MakeReferenceRelations(reference, params);
  params.seed = 4;
  const ReferenceRelations other = MakeReferenceRelations(reference, params);
  ASSERT_EQ(capped.revisits.size(), 25u);
  std::vector<std::pair<double, double>> chosen, chosen_again, chosen_other;
  for (const Relation& r : capped.revisits) chosen.emplace_back(r.t1_s, r.t2_s);
  for (const Relation& r : again.revisits) chosen_again.emplace_back(r.t1_s, r.t2_s);
  for (const Relation& r : other.revisits) chosen_other.emplace_back(r.t1_s, r.t2_s);
  EXPECT_TRUE(std::is_sorted(chosen.begin(), chosen.end()));
  EXPECT_EQ(std::set(chosen.begin(), chosen.end()).size(), chosen.size()) << "no pair twice";
  for (const auto& pair : chosen) EXPECT_EQ(admitted.count(pair), 1u);
  EXPECT_EQ(chosen, chosen_again) << "a seed chooses the same revisits";
  EXPECT_NE(chosen, chosen_other);

  params.max_revisits = 0;
  EXPECT_TRUE(MakeReferenceRelations(reference, params).revisits.empty());
}

TEST(ReferenceRelations, StampsMustIncreaseOrBeReplaced) {
  Trajectory zero = RandomWalk(2, 5);
  for (StampedPose2& p : zero) p.stamp_s = 0.0;
  EXPECT_FALSE(HasIncreasingStamps(zero));
  EXPECT_THROW((void)MakeReferenceRelations(zero), InvalidArgument);
  const Trajectory even = WithEvenStamps(zero);
  EXPECT_TRUE(HasIncreasingStamps(even));
  for (std::size_t k = 0; k < even.size(); ++k) EXPECT_EQ(even[k].stamp_s, static_cast<double>(k));
  EXPECT_EQ(MakeReferenceRelations(even).local.size(), 5u);
  Trajectory nan = even;
  nan[2].stamp_s = std::nan("");
  EXPECT_FALSE(HasIncreasingStamps(nan));
  EXPECT_TRUE(HasIncreasingStamps({}));
}

TEST(ReferenceRelations, ValidationNamesEveryBrokenRule) {
  ReferenceRelationsParams p;
  p.revisit_min_dt_s = -1.0;
  p.revisit_max_distance_m = 0.0;
  p.max_revisits = -2;
  const auto v = p.Validate();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].field, "ReferenceRelationsParams.revisit_min_dt_s");
  EXPECT_EQ(v[1].field, "ReferenceRelationsParams.revisit_max_distance_m");
  EXPECT_EQ(v[1].rule, "must be finite and > 0");
  EXPECT_EQ(v[2].value, "-2");
  EXPECT_THROW((void)MakeReferenceRelations(Laps(), p), InvalidArgument);
}

TEST(ReferenceRelations, WrittenRelationsReadBack) {
  const ReferenceRelations relations = MakeReferenceRelations(Laps());
  const std::string path = (std::filesystem::path(testing::TempDir()) /
                            ("odometry_noise_test_" + std::to_string(getpid()) + ".relations"))
                               .string();
  WriteRelations(path, relations.revisits, {"revisits of Laps()", "second line"});
  const std::vector<Relation> read = ReadRelations(path);
  std::filesystem::remove(path);
  ASSERT_EQ(read.size(), relations.revisits.size());
  for (std::size_t k = 0; k < read.size(); ++k) {
    EXPECT_NEAR(read[k].t1_s, relations.revisits[k].t1_s, 1e-6);
    EXPECT_NEAR(read[k].t2_s, relations.revisits[k].t2_s, 1e-6);
    EXPECT_NEAR(read[k].T_1_2.x(), relations.revisits[k].T_1_2.x(), 1e-9);
    EXPECT_NEAR(read[k].T_1_2.y(), relations.revisits[k].T_1_2.y(), 1e-9);
    EXPECT_NEAR(read[k].T_1_2.theta(), relations.revisits[k].T_1_2.theta(), 1e-11);
  }
  EXPECT_THROW(WriteRelations("/nonexistent-dir/x.relations", relations.local), Error);
}

}  // namespace
}  // namespace navmap::eval
