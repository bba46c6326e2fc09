// Unit tests of the three segmenters on hand-built scans, their parameters and error paths.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "navmap/segmentation/segmenter.hpp"
#include "support/scans.hpp"

namespace navmap {
namespace {

using test::BoxScan;
using test::kPi;

SegmenterParams For(Algorithm a) {
  SegmenterParams p;
  p.algorithm = a;
  return p;
}

TEST(Segmenters, LtAndIepfFindTheThreeWallsOfABox) {
  for (Algorithm a : {Algorithm::kLt, Algorithm::kIepf}) {
    SCOPED_TRACE(ToString(a));
    Segmenter seg(For(a));
    const SegmentationResult r = seg.Run(BoxScan());
    ASSERT_EQ(r.segments.size(), 3u);
    // Right wall y = -2, front wall x = 3, left wall y = +2, in beam order. IEPF is exact;
    // LT takes the points of the next wall that lie within its threshold of the current line
    // (an ambiguity of any successive method at a corner), which tilts its fit a little.
    const double tol = a == Algorithm::kIepf ? 1e-9 : 3e-3;
    EXPECT_NEAR(r.segments[0].line.rho(), 2.0, tol);
    EXPECT_NEAR(r.segments[1].line.rho(), 3.0, tol);
    EXPECT_NEAR(r.segments[2].line.rho(), 2.0, tol);
    EXPECT_NEAR(r.segments[1].line.a(), 1.0, tol);  // normal +x, away from the sensor
    EXPECT_LT(r.segments[0].normal().y(), -0.999);
    EXPECT_GT(r.segments[2].normal().y(), 0.999);
    EXPECT_EQ(r.diagnostics.points_in_segments + r.diagnostics.points_dropped +
                  r.diagnostics.points_trimmed,
              361);
  }
}

TEST(Segmenters, IepfKeepsTheCornerPoint) {
  // The corner beams lie on both walls; every beam must end up in exactly one segment.
  IepfSegmenter iepf;
  const SegmentationResult r = iepf.Run(BoxScan());
  ASSERT_EQ(r.segments.size(), 3u);
  EXPECT_EQ(r.segments[0].first_beam, 0);
  EXPECT_EQ(r.segments[0].last_beam + 1, r.segments[1].first_beam);
  EXPECT_EQ(r.segments[1].last_beam + 1, r.segments[2].first_beam);
  EXPECT_EQ(r.segments[2].last_beam, 360);
  EXPECT_EQ(r.diagnostics.points_in_segments, 361);
}

TEST(Segmenters, SefBreaksOnlyAtRangeJumps) {
  // The paper's SEF: no range jump inside a box, so one run; a box in front splits it.
  SefSegmenter sef;
  EXPECT_EQ(sef.Run(BoxScan()).segments.size(), 1u);
  Scan scan = BoxScan();
  for (int i = 170; i <= 190; ++i) scan.ranges_m[static_cast<std::size_t>(i)] = 1.5;
  scan.Classify();
  const SegmentationResult r = sef.Run(scan);
  ASSERT_EQ(r.segments.size(), 3u);
  EXPECT_EQ(r.segments[1].first_beam, 170);
  EXPECT_EQ(r.segments[1].last_beam, 190);
}

TEST(Segmenters, SefThresholdGrowsWithRange) {
  // Successive ranges differing by 30 cm at 1 m break, at 20 m they do not (T = 0.1 + 0.03 r).
  SensorModel sm;
  sm.range_noise_m = 0.01;
  std::vector<double> near(40, 1.0), far(40, 20.0);
  for (int i = 20; i < 40; ++i) {
    near[static_cast<std::size_t>(i)] += 0.3;
    far[static_cast<std::size_t>(i)] += 0.3;
  }
  SefSegmenter sef;
  EXPECT_EQ(sef.Run(Scan::FromUniform(0.0, 0.01, near, sm)).segments.size(), 2u);
  EXPECT_EQ(sef.Run(Scan::FromUniform(0.0, 0.01, far, sm)).segments.size(), 1u);
}

TEST(Segmenters, InvalidBeamsEndSegmentsAndAreCounted) {
  for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
    SCOPED_TRACE(ToString(a));
    Scan scan = BoxScan();
    scan.ranges_m[180] = std::numeric_limits<double>::quiet_NaN();
    scan.ranges_m[181] = 0.0;
    scan.ranges_m[182] = 80.0;  // beyond max range
    scan.ranges_m[183] = std::numeric_limits<double>::infinity();
    scan.Classify();
    Segmenter seg(For(a));
    const SegmentationResult r = seg.Run(scan);
    EXPECT_EQ(r.diagnostics.invalid_beams.not_finite, 2);
    EXPECT_EQ(r.diagnostics.invalid_beams.non_positive, 1);
    EXPECT_EQ(r.diagnostics.invalid_beams.max_range, 1);
    for (const Segment& s : r.segments) {
      EXPECT_FALSE(s.first_beam <= 180 && s.last_beam >= 180) << s.first_beam << ".." << s.last_beam;
      EXPECT_FALSE(s.first_beam <= 183 && s.last_beam >= 183);
    }
    // The front wall is cut in two around the invalid beams.
    int front = 0;
    for (const Segment& s : r.segments) front += std::abs(s.line.rho() - 3.0) < 0.01 ? 1 : 0;
    EXPECT_EQ(front, a == Algorithm::kSef ? 0 : 2);
  }
}

TEST(Segmenters, EmptyAndAllInvalidScansGiveNoSegments) {
  for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
    SCOPED_TRACE(ToString(a));
    Segmenter seg(For(a));
    SensorModel sm;
    const SegmentationResult empty = seg.Run(Scan::FromUniform(0.0, 0.01, {}, sm));
    EXPECT_TRUE(empty.segments.empty());
    EXPECT_EQ(empty.diagnostics.beams, 0);
    const SegmentationResult invalid = seg.Run(
        Scan::FromUniform(0.0, 0.01, std::vector<double>(50, std::nan("")), sm));
    EXPECT_TRUE(invalid.segments.empty());
    EXPECT_EQ(invalid.diagnostics.invalid_beams.not_finite, 50);
  }
}

TEST(Segmenters, ShortRunsAreDroppedAndCounted) {
  Scan scan = BoxScan();
  for (int i = 175; i <= 177; ++i) scan.ranges_m[static_cast<std::size_t>(i)] = 1.0;  // 3 points
  scan.Classify();
  IepfSegmenter iepf;
  const SegmentationResult r = iepf.Run(scan);
  EXPECT_GE(r.diagnostics.dropped_few_points, 1);
  for (const Segment& s : r.segments) EXPECT_GE(s.num_points, 5);
  EXPECT_EQ(r.diagnostics.points_in_segments + r.diagnostics.points_dropped +
                r.diagnostics.points_trimmed,
            361);
}

TEST(Segmenters, MixedPixelAtAnEndIsTrimmed) {
  // A box face at 1.5 m in front of the 3 m wall; the beam just after it reads halfway between.
  Scan scan = BoxScan();
  for (int i = 150; i <= 200; ++i) scan.ranges_m[static_cast<std::size_t>(i)] = 1.5 / std::cos(scan.angles_rad[static_cast<std::size_t>(i)]);
  scan.ranges_m[201] = 0.5 * (scan.ranges_m[200] + scan.ranges_m[202]);
  scan.Classify();
  LtSegmenter lt;
  const SegmentationResult r = lt.Run(scan);
  for (const Segment& s : r.segments) {
    EXPECT_FALSE(s.first_beam <= 201 && s.last_beam >= 201) << "mixed pixel kept in a segment";
  }
  SefSegmenter sef;
  const SegmentationResult rs = sef.Run(scan);
  EXPECT_GE(rs.diagnostics.points_trimmed + rs.diagnostics.points_dropped, 1);
}

TEST(Segmenters, SegmentCarriesItsFitAndCovariance) {
  IepfSegmenter iepf;
  const SegmentationResult r = iepf.Run(BoxScan(3.0, 2.0, 0.02));
  ASSERT_EQ(r.segments.size(), 3u);
  const Segment& s = r.segments[1];
  EXPECT_NEAR(s.length(), 4.0, 0.1);
  EXPECT_NEAR(s.distance_to_origin(), 3.0, 1e-9);
  EXPECT_NEAR(s.direction().dot(s.normal()), 0.0, 1e-12);
  EXPECT_EQ(s.num_points, s.last_beam - s.first_beam + 1);
  // Noise-free points: residuals 0, covariance from the sensor noise: var(rho) >= sigma^2 / n.
  EXPECT_LT(s.max_residual_m, 1e-9);
  EXPECT_GT(s.covariance(1, 1), 0.02 * 0.02 / s.num_points * 0.999);
  EXPECT_GT(s.covariance(0, 0), 0.0);
  EXPECT_NEAR(s.covariance(0, 1), s.covariance(1, 0), 1e-18);
}

TEST(Params, ValidateNamesEveryBrokenField) {
  SefParams sef;
  sef.jump.base_m = 0.0;
  sef.post.min_points = 1;
  const auto v = sef.Validate();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].field, "SefParams.jump.base_m");
  EXPECT_EQ(v[0].rule, "must be > 0");
  EXPECT_EQ(v[1].field, "SefParams.post.min_points");

  LtParams lt;
  lt.seed_points = 0;
  lt.distance.per_range = -1.0;
  lt.breakpoint.lambda_rad = 2.0;
  lt.post.trim_sigmas = std::nan("");
  try {
    LtSegmenter bad(lt);
    FAIL() << "LtSegmenter accepted bad parameters";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.violations().size(), 4u);
    const std::string what = e.what();
    EXPECT_NE(what.find("LtParams.distance.per_range = -1: must be >= 0"), std::string::npos) << what;
    EXPECT_NE(what.find("LtParams.seed_points = 0: must be >= 2"), std::string::npos) << what;
    EXPECT_NE(what.find("LtParams.breakpoint.lambda_rad = 2: must be in (0, pi/2]"), std::string::npos);
    EXPECT_NE(what.find("LtParams.post.trim_sigmas = nan"), std::string::npos) << what;
  }

  IepfParams iepf;
  iepf.merge_distance.base_m = -0.1;
  iepf.post.min_length_m = -1.0;
  EXPECT_THROW(IepfSegmenter{iepf}, InvalidArgument);
  EXPECT_EQ(iepf.Validate().size(), 2u);
  EXPECT_TRUE(IepfParams{}.Validate().empty());
  EXPECT_TRUE(SefParams{}.Validate().empty());
  EXPECT_TRUE(LtParams{}.Validate().empty());
}

TEST(Segmenter, ParsesAlgorithmNames) {
  EXPECT_EQ(ParseAlgorithm("sef"), Algorithm::kSef);
  EXPECT_EQ(ParseAlgorithm("lt"), Algorithm::kLt);
  EXPECT_EQ(ParseAlgorithm("iepf"), Algorithm::kIepf);
  EXPECT_FALSE(ParseAlgorithm("IEPF").has_value());
  SegmenterParams p;
  p.algorithm = Algorithm::kIepf;
  p.set_main_threshold_m(0.2);
  EXPECT_DOUBLE_EQ(p.iepf.distance.base_m, 0.2);
  EXPECT_DOUBLE_EQ(p.iepf.merge_distance.base_m, 0.2);
  EXPECT_DOUBLE_EQ(p.main_threshold_m(), 0.2);
}

TEST(Segmenter, PhasesEqualTheOneCallRun) {
  Segmenter seg(For(Algorithm::kIepf));
  const Scan scan = BoxScan(4.0, 1.5, 0.03);
  const SegmentationResult once = seg.Run(scan);
  std::vector<BeamRange> ranges;
  SegmentationResult phased;
  const ScanPoints& pts = seg.Preprocess(scan);
  seg.FindRanges(pts, ranges);
  seg.Refit(pts, ranges, phased);
  ASSERT_EQ(once.segments.size(), phased.segments.size());
  for (std::size_t i = 0; i < once.segments.size(); ++i) {
    EXPECT_EQ(once.segments[i].first_beam, phased.segments[i].first_beam);
    EXPECT_EQ(once.segments[i].start, phased.segments[i].start);
  }
}

}  // namespace
}  // namespace navmap
