#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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
  EXPECT_NEAR(pa.xy[3].x(), 3.0 * std::cos(0.3), 1e-15);
  // A different beam layout must not reuse the old table.
  const Scan b = Scan::FromUniform(1.0, 0.1, {1.0, 1.0, 1.0, 1.0}, s);
  const ScanPoints& pb = pre.Run(b);
  EXPECT_NEAR(pb.xy[0].x(), std::cos(1.0), 1e-15);
  EXPECT_EQ(pb.invalid.total(), 0);
}

}  // namespace
}  // namespace navmap
