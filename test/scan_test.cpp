#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/scan_points.hpp"

namespace navmap {
namespace {

TEST(ClassifyBeam, EveryKindOfInvalidRange) {
  SensorModel s;
  s.min_range_m = 0.1;
  s.max_range_m = 30.0;
  EXPECT_EQ(ClassifyBeam(5.0, s), BeamStatus::kValid);
  EXPECT_EQ(ClassifyBeam(std::numeric_limits<double>::quiet_NaN(), s), BeamStatus::kNotFinite);
  EXPECT_EQ(ClassifyBeam(std::numeric_limits<double>::infinity(), s), BeamStatus::kNotFinite);
  EXPECT_EQ(ClassifyBeam(0.0, s), BeamStatus::kNonPositive);
  EXPECT_EQ(ClassifyBeam(-1.0, s), BeamStatus::kNonPositive);
  EXPECT_EQ(ClassifyBeam(0.05, s), BeamStatus::kBelowMin);
  EXPECT_EQ(ClassifyBeam(30.0, s), BeamStatus::kMaxRange);
  EXPECT_EQ(ClassifyBeam(81.91, s), BeamStatus::kMaxRange);
}

TEST(Scan, FromUniformSetsAnglesAndStatus) {
  SensorModel s;
  s.max_range_m = 10.0;
  const Scan scan = Scan::FromUniform(-1.0, 0.5, {1.0, 2.0, 10.0, std::nan("")}, s);
  ASSERT_EQ(scan.size(), 4u);
  EXPECT_DOUBLE_EQ(scan.angles_rad[3], 0.5);
  EXPECT_DOUBLE_EQ(scan.sensor.angular_resolution_rad, 0.5);
  EXPECT_TRUE(scan.valid(0));
  EXPECT_FALSE(scan.valid(2));
  EXPECT_EQ(scan.status[3], BeamStatus::kNotFinite);
  EXPECT_NEAR(scan.Point(1).x(), 2.0 * std::cos(-0.5), 1e-15);
  EXPECT_NEAR(scan.Point(1).y(), 2.0 * std::sin(-0.5), 1e-15);
}

TEST(ScanPreprocessor, CountsInvalidBeamsAndReusesTable) {
  SensorModel s;
  s.max_range_m = 10.0;
  ScanPreprocessor pre;
  const Scan a = Scan::FromUniform(0.0, 0.1, {1.0, 0.0, 12.0, 3.0}, s);
  const ScanPoints& pa = pre.Run(a);
  EXPECT_EQ(pa.invalid.non_positive, 1);
  EXPECT_EQ(pa.invalid.max_range, 1);
  EXPECT_EQ(pa.invalid.total(), 2);
  // The points are the valid beams, each with its beam index.
  EXPECT_EQ(pa.num_beams, 4);
  ASSERT_EQ(pa.size(), 2);
  EXPECT_EQ(pa.beam, (std::vector<int>{0, 3}));
  EXPECT_EQ(pa.dropouts, (std::vector<int>{1}));  // point 1 comes after invalid beams
  EXPECT_NEAR(pa.xy[1].x(), 3.0 * std::cos(0.3), 1e-15);
  EXPECT_EQ(pa.range_m[1], 3.0);
  // Beam ranges to points and back: the invalid beams inside are not points.
  const PointRange p = pa.PointsOf({0, 3});
  EXPECT_EQ(p.first, 0);
  EXPECT_EQ(p.last, 1);
  EXPECT_EQ(pa.PointsOf({1, 2}).size(), 0);
  EXPECT_EQ(pa.BeamsOf(p).first, 0);
  EXPECT_EQ(pa.BeamsOf(p).last, 3);
  // A different beam layout must not reuse the old table.
  const Scan b = Scan::FromUniform(1.0, 0.1, {1.0, 1.0, 1.0, 1.0}, s);
  const ScanPoints& pb = pre.Run(b);
  EXPECT_NEAR(pb.xy[0].x(), std::cos(1.0), 1e-15);
  EXPECT_EQ(pb.invalid.total(), 0);
  EXPECT_EQ(pb.size(), 4);
  EXPECT_TRUE(pb.dropouts.empty());
}

TEST(ScanPreprocessor, CompactsLongScansWithDropoutsAnywhere) {
  // Invalid beams at the start, at the end, in runs and alone, across the blocks of eight
  // beams the pre-processor copies at once: every valid beam is a point, in order.
  SensorModel s;
  s.max_range_m = 10.0;
  std::vector<double> r(37, 2.0);
  for (int i : {0, 1, 7, 8, 9, 15, 16, 23, 30, 35, 36}) r[static_cast<std::size_t>(i)] = 0.0;
  ScanPreprocessor pre;
  const ScanPoints& p = pre.Run(Scan::FromUniform(0.0, 0.01, r, s));
  std::vector<int> beams, dropouts;
  for (int i = 0; i < 37; ++i) {
    if (r[static_cast<std::size_t>(i)] == 0.0) continue;
    if (!beams.empty() && beams.back() != i - 1) dropouts.push_back(static_cast<int>(beams.size()));
    beams.push_back(i);
  }
  EXPECT_EQ(p.beam, beams);
  EXPECT_EQ(p.dropouts, dropouts);
  EXPECT_EQ(p.invalid.non_positive, 11);
  for (std::size_t k = 0; k < beams.size(); ++k) {
    EXPECT_NEAR(p.xy[k].x(), 2.0 * std::cos(0.01 * beams[k]), 1e-15);
    EXPECT_EQ(p.range_m[k], 2.0);
  }
}

TEST(ScanPreprocessor, EstimatesTheRangeNoiseWhenTheLogDoesNotStateIt) {
  // A straight wall 4 m ahead with 2 cm noise, range_noise_m 0 ("not stated").
  SensorModel s;
  s.range_noise_m = 0.0;
  std::vector<double> r(361);
  std::uint64_t state = 12345;
  const auto gauss = [&] {  // Box-Muller from a small LCG: the test needs no other library
    const auto uniform = [&] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return (static_cast<double>(state >> 11) + 0.5) / 9007199254740992.0;
    };
    const double u = uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * v);
  };
  const double step = 3.14159265358979323846 / 720.0;
  for (int i = 0; i < 361; ++i) {
    const double a = -3.14159265358979323846 / 4.0 + i * step;
    r[static_cast<std::size_t>(i)] = 4.0 / std::cos(a) + 0.02 * gauss();
  }
  ScanPreprocessor pre;
  const Scan wall = Scan::FromUniform(-3.14159265358979323846 / 4.0, step, r, s);
  EXPECT_NEAR(pre.Run(wall).range_noise_m, 0.02, 0.004);
  // Too few beams for an estimate: the 1 cm fallback.
  const Scan tiny = Scan::FromUniform(0.0, 0.01, {1.0, 1.0, 1.0}, s);
  EXPECT_EQ(pre.Run(tiny).range_noise_m, kFallbackRangeNoiseM);
  // A stated value is used as it is.
  Scan stated = wall;
  stated.sensor.range_noise_m = 0.05;
  EXPECT_EQ(pre.Run(stated).range_noise_m, 0.05);
}

// Consistent() takes a fast path for the common scan; it must say what Inconsistency() says on
// every scan, adversarial ones included.
TEST(Scan, ConsistentSaysWhatInconsistencySays) {
  const std::uint64_t seed = 17;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double bad_values[] = {nan, 0.0, -1.0, 2e3, std::numeric_limits<double>::infinity(), 1e300};
  int consistent = 0, trials = 0;
  for (const std::size_t n : {0u, 1u, 2u, 3u, 4u, 5u, 6u, 17u, 361u}) {
    for (int t = 0; t < 400; ++t, ++trials) {
      std::vector<double> ranges(n);
      for (double& r : ranges) r = 0.1 + 30.0 * u(rng);
      Scan scan = Scan::FromUniform(-1.5, 3.0 / static_cast<double>(std::max<std::size_t>(n, 1)),
                                    ranges, SensorModel{});
      for (std::size_t i = 0; i < n; ++i) {
        if (u(rng) < 0.2) scan.status[i] = BeamStatus::kMaxRange;
      }
      // One to three faults, each at a random beam (valid or not): none on a quarter.
      const int faults = u(rng) < 0.25 ? 0 : 1 + static_cast<int>(3.0 * u(rng));
      for (int f = 0; f < faults && n > 0; ++f) {
        const auto i = static_cast<std::size_t>(u(rng) * static_cast<double>(n)) % n;
        const double v = bad_values[static_cast<std::size_t>(6.0 * u(rng)) % 6];
        switch (static_cast<int>(4.0 * u(rng))) {
          case 0: scan.ranges_m[i] = v; break;
          case 1: scan.angles_rad[i] = v; break;
          case 2: scan.angles_rad[i] = i > 0 ? scan.angles_rad[i - 1] : -100.0; break;
          default: scan.angles_rad[i] = 2.0 * limits::kMaxFieldOfViewRad * (u(rng) < 0.5 ? 1 : -1) *
                                        (u(rng) < 0.5 ? 1.0 : 1.0000001);
        }
      }
      const std::string why = scan.Inconsistency();
      ASSERT_EQ(scan.Consistent(), why.empty())
          << "seed " << seed << ", n " << n << ", trial " << t << ": " << why;
      consistent += why.empty() ? 1 : 0;
    }
  }
  // Both answers occur often enough for the comparison to mean something.
  EXPECT_GT(consistent, trials / 5);
  EXPECT_LT(consistent, trials * 4 / 5);
}

}  // namespace
}  // namespace navmap
