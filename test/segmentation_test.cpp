// Unit tests of the three segmenters on hand-built scans, their parameters and error paths.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "navmap/segmentation/surface_beams.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"
#include "support/scans.hpp"

namespace navmap {
namespace {

using test::BoxScan;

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

TEST(Segmenters, AKnownNoiseGrowthCapsTheThresholdsGrowth) {
  const RangeThreshold t{0.03, 0.005, 3.0};
  const auto per = [&t](double g) { return ScanThreshold::For(t, 0.01, g).per_range; };
  EXPECT_EQ(per(-1.0), 0.005);  // not known: the paper's growth
  EXPECT_EQ(per(0.0), 0.0);     // the noise does not grow
  EXPECT_DOUBLE_EQ(per(0.001), 0.003);
  EXPECT_EQ(per(0.01), 0.005);  // never more than per_range
  const ScanThreshold s = ScanThreshold::For(t, 0.01, 0.0);
  EXPECT_DOUBLE_EQ(s.At(20.0), 0.03);
  EXPECT_DOUBLE_EQ(ScanThreshold::For(t, 0.01).At(20.0), t.At(20.0, 0.01));
  // The paper's fixed tests (no noise floor) keep their growth.
  const RangeThreshold fixed{0.03, 0.005, 0.0};
  EXPECT_EQ(ScanThreshold::For(fixed, 0.01, 0.0).per_range, 0.005);
}

TEST(RangeNoise, GrowthCountsOnlyBandsBeyondTheirSamplingError) {
  RangeNoiseBandStats bands[kRangeNoiseBands];
  bands[0] = {0.010, 1.0, 4000};
  bands[3] = {0.0102, 12.0, 4000};  // 4 % in variance: within 4.5 sqrt(2 / 4000) = 10 %
  EXPECT_EQ(RangeNoiseGrowth(0.01, bands), 0.0);
  bands[4] = {0.03, 20.0, 300};     // clearly beyond
  EXPECT_NEAR(RangeNoiseGrowth(0.01, bands), std::sqrt(0.03 * 0.03 - 0.01 * 0.01) / 20.0, 1e-12);
  bands[4].triples = 1;             // too few to tell
  EXPECT_EQ(RangeNoiseGrowth(0.01, bands), 0.0);
  EXPECT_EQ(RangeNoiseBand(1.9), 0);
  EXPECT_EQ(RangeNoiseBand(2.0), 1);
  EXPECT_EQ(RangeNoiseBand(40.0), 5);
  EXPECT_EQ(RangeNoiseBand(1e6), kRangeNoiseBands - 1);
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

// The box with dropouts on its front wall (x = 3): isolated beams at 150, 170 and 200, and a
// run of four at 180..183, one of each kind.
Scan BoxWithDropouts() {
  Scan scan = BoxScan();
  scan.ranges_m[150] = std::numeric_limits<double>::quiet_NaN();
  scan.ranges_m[170] = 0.0;
  scan.ranges_m[180] = std::numeric_limits<double>::quiet_NaN();
  scan.ranges_m[181] = 0.0;
  scan.ranges_m[182] = 80.0;  // beyond max range: no return
  scan.ranges_m[183] = std::numeric_limits<double>::infinity();
  scan.ranges_m[200] = -1.0;
  scan.Classify();
  return scan;
}
constexpr int kDropouts[] = {150, 170, 180, 181, 182, 183, 200};

bool Contains(const Segment& s, int beam) { return s.first_beam <= beam && beam <= s.last_beam; }

// Valid beams of `scan` in [s.first_beam, s.last_beam].
int ValidBeams(const Scan& scan, const Segment& s) {
  int n = 0;
  for (int i = s.first_beam; i <= s.last_beam; ++i) n += scan.valid(static_cast<std::size_t>(i)) ? 1 : 0;
  return n;
}

// Every beam is in a segment, trimmed, dropped or invalid; segments count valid beams only.
void ExpectEveryBeamCounted(const Scan& scan, const SegmentationResult& r) {
  const SegmentationDiagnostics& d = r.diagnostics;
  EXPECT_EQ(d.beams, static_cast<long>(scan.size()));
  EXPECT_EQ(d.points_in_segments + d.points_dropped + d.points_trimmed + d.invalid_beams.total(),
            d.beams);
  long points = 0;
  for (const Segment& s : r.segments) {
    EXPECT_TRUE(scan.valid(static_cast<std::size_t>(s.first_beam))) << s.first_beam;
    EXPECT_TRUE(scan.valid(static_cast<std::size_t>(s.last_beam))) << s.last_beam;
    EXPECT_EQ(s.num_points, ValidBeams(scan, s)) << s.first_beam << ".." << s.last_beam;
    points += s.num_points;
  }
  EXPECT_EQ(points, d.points_in_segments);
}

TEST(Segmenters, DropoutsOnAWallAreBridgedAndCounted) {
  const Scan scan = BoxWithDropouts();
  for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
    SCOPED_TRACE(ToString(a));
    Segmenter seg(For(a));
    const SegmentationResult r = seg.Run(scan);
    EXPECT_EQ(r.diagnostics.invalid_beams.not_finite, 3);
    EXPECT_EQ(r.diagnostics.invalid_beams.non_positive, 3);
    EXPECT_EQ(r.diagnostics.invalid_beams.max_range, 1);
    ExpectEveryBeamCounted(scan, r);
    if (a == Algorithm::kSef) {
      // No range jump in the box and the dropouts bridged: one run, as without them.
      ASSERT_EQ(r.segments.size(), 1u);
      for (int beam : kDropouts) EXPECT_TRUE(Contains(r.segments[0], beam)) << beam;
      continue;
    }
    // The three walls as without the dropouts; the front wall is one segment across them all.
    ASSERT_EQ(r.segments.size(), 3u);
    const Segment& front = r.segments[1];
    EXPECT_NEAR(front.line.rho(), 3.0, a == Algorithm::kIepf ? 1e-9 : 3e-3);
    for (int beam : kDropouts) EXPECT_TRUE(Contains(front, beam)) << beam;
    EXPECT_EQ(front.num_points, front.last_beam - front.first_beam + 1 - 7);
    // No invalid beam entered the fit or the residuals (LT's front wall has corner points).
    if (a == Algorithm::kIepf) {
      EXPECT_LT(front.max_residual_m, 1e-9);
    }
  }
}

TEST(Segmenters, WithTheBreakpointRuleOffDropoutsEndSegments) {
  const Scan scan = BoxWithDropouts();
  for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
    SCOPED_TRACE(ToString(a));
    SegmenterParams p = For(a);
    p.sef.breakpoint.enabled = p.lt.breakpoint.enabled = p.iepf.breakpoint.enabled = false;
    Segmenter seg(p);
    const SegmentationResult r = seg.Run(scan);
    ExpectEveryBeamCounted(scan, r);
    for (const Segment& s : r.segments) {
      for (int beam : kDropouts) EXPECT_FALSE(Contains(s, beam)) << s.first_beam << ".." << s.last_beam;
    }
    // The front wall (SEF: the whole box) is cut in pieces around the invalid beams.
    EXPECT_GE(r.segments.size(), a == Algorithm::kSef ? 4u : 6u);
  }
}

TEST(Segmenters, ADepthGapAcrossDropoutsStillBreaks) {
  // Invalid beams 180..182 between the front wall at x = 3 and, from beam 183 on, a wall
  // behind it: 3 m behind (the gap exceeds the breakpoint bound over the 2 deg), or 0.5 m
  // behind (within the bound: then each segmenter's own rule must break it).
  for (double behind_m : {3.0, 0.5}) {
    Scan scan = BoxScan();
    for (int i = 183; i <= 247; ++i) {
      const auto k = static_cast<std::size_t>(i);
      scan.ranges_m[k] = (3.0 + behind_m) / std::cos(scan.angles_rad[k]);
    }
    for (int i = 180; i <= 182; ++i) scan.ranges_m[static_cast<std::size_t>(i)] = std::nan("");
    scan.Classify();
    for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
      SCOPED_TRACE(std::string(ToString(a)) + ", " + std::to_string(behind_m) + " m behind");
      Segmenter seg(For(a));
      const SegmentationResult r = seg.Run(scan);
      ExpectEveryBeamCounted(scan, r);
      for (const Segment& s : r.segments) {
        EXPECT_FALSE(Contains(s, 179) && Contains(s, 183)) << s.first_beam << ".." << s.last_beam;
      }
    }
    SefParams ba;
    ba.rule = JumpRule::kBorgesAldon;
    SefSegmenter sef_ba(ba);
    const SegmentationResult r = sef_ba.Run(scan);
    bool joined = false;
    for (const Segment& s : r.segments) joined |= Contains(s, 179) && Contains(s, 183);
    // SEF with the Borges-Aldon rule has no other test: it bridges what the bound allows.
    EXPECT_EQ(joined, behind_m < 1.0);
  }
}

TEST(Segmenters, ADropoutAsWideAsLambdaBreaks) {
  // Collinear points across the gap: 17 invalid beams (9 deg between the valid neighbours) are
  // bridged, 25 (13 deg, beyond lambda = 10 deg) end the segment whatever the points.
  for (int dropped : {17, 25}) {
    Scan scan = BoxScan();
    for (int i = 150; i < 150 + dropped; ++i) scan.ranges_m[static_cast<std::size_t>(i)] = 0.0;
    scan.Classify();
    for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
      SCOPED_TRACE(std::string(ToString(a)) + ", " + std::to_string(dropped) + " invalid beams");
      Segmenter seg(For(a));
      const SegmentationResult r = seg.Run(scan);
      ExpectEveryBeamCounted(scan, r);
      bool joined = false;
      for (const Segment& s : r.segments) joined |= Contains(s, 149) && Contains(s, 150 + dropped);
      EXPECT_EQ(joined, dropped == 17);
    }
  }
}

template <class Seg>
std::vector<std::pair<int, Segment>> Stream(Seg& seg, const Scan& scan) {
  std::vector<std::pair<int, Segment>> out;  // (beam pushed when it came, segment)
  seg.Begin(scan.sensor);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (auto s = seg.Push(scan.ranges_m[i], scan.angles_rad[i])) out.emplace_back(static_cast<int>(i), *s);
  }
  while (auto s = seg.End()) out.emplace_back(static_cast<int>(scan.size()), *s);
  return out;
}

template <class Seg>
void ExpectStreamEqualsBatch(Seg& seg, const Scan& scan) {
  const SegmentationResult batch = seg.Run(scan);
  const auto streamed = Stream(seg, scan);
  ASSERT_EQ(streamed.size(), batch.segments.size());
  for (std::size_t k = 0; k < streamed.size(); ++k) {
    const Segment& s = streamed[k].second;
    EXPECT_EQ(s.first_beam, batch.segments[k].first_beam);
    EXPECT_EQ(s.last_beam, batch.segments[k].last_beam);
    EXPECT_EQ(s.num_points, batch.segments[k].num_points);
    EXPECT_EQ(s.start, batch.segments[k].start);
    EXPECT_EQ(s.end, batch.segments[k].end);
    EXPECT_EQ(s.covariance, batch.segments[k].covariance);
  }
  const SegmentationDiagnostics& d = seg.stream_diagnostics();
  EXPECT_EQ(d.beams, batch.diagnostics.beams);
  EXPECT_EQ(d.points_in_segments, batch.diagnostics.points_in_segments);
  EXPECT_EQ(d.points_dropped, batch.diagnostics.points_dropped);
  EXPECT_EQ(d.points_trimmed, batch.diagnostics.points_trimmed);
  EXPECT_EQ(d.invalid_beams.total(), batch.diagnostics.invalid_beams.total());
}

TEST(Segmenters, StreamingBridgesDropoutsAsTheBatchDoes) {
  Scan wide = BoxScan();  // a dropout too wide to bridge: 25 beams from 150
  for (int i = 150; i < 175; ++i) wide.ranges_m[static_cast<std::size_t>(i)] = 0.0;
  wide.Classify();
  for (const Scan& scan : {BoxWithDropouts(), wide}) {
    LtSegmenter lt;
    ExpectStreamEqualsBatch(lt, scan);
    SefSegmenter sef;
    ExpectStreamEqualsBatch(sef, scan);
    SefParams ba;
    ba.rule = JumpRule::kBorgesAldon;
    SefSegmenter sef_ba(ba);
    ExpectStreamEqualsBatch(sef_ba, scan);
  }
  // An isolated dropout does not close the front wall; the wide one closes it as soon as no
  // later beam could bridge it (19 beams after the last point, at 0.5 deg: lambda = 10 deg),
  // before the next valid beam arrives.
  LtSegmenter lt;
  for (const auto& [pushed, s] : Stream(lt, BoxWithDropouts())) {
    EXPECT_GT(pushed, s.last_beam);
    EXPECT_FALSE(s.last_beam >= 149 && s.last_beam < 200) << s.first_beam << ".." << s.last_beam;
  }
  bool closed_early = false;
  for (const auto& [pushed, s] : Stream(lt, wide)) {
    if (s.last_beam == 149) {
      EXPECT_EQ(pushed, 149 + 19);
      closed_early = true;
    }
  }
  EXPECT_TRUE(closed_early);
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

// The far end of a corridor seen head-on, 69 m away, noise-free, with a log that states no growth
// of its noise (the paper's 0.5 cm per metre then applies, 0.375 m at 69 m): the beams at +-2 deg
// pass the corners and hit the side walls 0.345 m before the end wall. They are points of other
// walls, 0.27 m off the end wall's line where a range error moves a point by itself along the
// beam; kept, they pulled the wall's fit 8 cm towards the robot.
TEST(Segmenters, AFarWallSeenHeadOnKeepsOffThePointsOfTheWallsBesideIt) {
  const double distance_m = 69.0;
  const double width_m = 2.0 * distance_m * std::tan(1.99 * kDeg);
  sim::World corridor;
  corridor.AddRoom({{0.0, 0.0}, {100.0, 0.0}, {100.0, width_m}, {0.0, width_m}});
  sim::SimSensorParams sick = sim::SickPls();  // 361 beams over 180 deg
  sick.max_range_m = 80.0;
  sick.range_noise_m = sick.far_range_noise_m = 0.0;
  const Pose2 pose(100.0 - distance_m, 0.5 * width_m, 0.0);
  const Scan scan = sim::Simulator(sick).Simulate(corridor, pose, 1).scan;
  ASSERT_LT(scan.sensor.range_noise_per_m, 0.0);  // the growth is not stated
  for (Algorithm a : {Algorithm::kLt, Algorithm::kIepf}) {
    SCOPED_TRACE(ToString(a));
    const SegmentationResult r = Segmenter(For(a)).Run(scan);
    const Segment* end_wall = nullptr;
    for (const Segment& s : r.segments) {
      if (s.first_beam <= 180 && s.last_beam >= 180) end_wall = &s;
    }
    ASSERT_NE(end_wall, nullptr);
    // Beams 177..183 (-1.5 .. 1.5 deg) hit the end wall; 176 and 184 the side walls.
    EXPECT_GE(end_wall->first_beam, 177);
    EXPECT_LE(end_wall->last_beam, 183);
    EXPECT_NEAR(end_wall->distance_to_origin(), distance_m, 0.005);
  }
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
  iepf.noise_alpha = 1.0;
  EXPECT_THROW(IepfSegmenter{iepf}, InvalidArgument);
  EXPECT_EQ(iepf.Validate().size(), 3u);
  try {
    IepfSegmenter{iepf};
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("IepfParams.noise_alpha = 1: must be in [0, 1)"), std::string::npos)
        << what;
  }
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

// A wall continues beam to beam; ranges at random do not (surface_beams.hpp).
TEST(SurfaceBeams, WallsContinueBeamToBeamRandomRangesDoNot) {
  const BreakpointParams bound;
  const SurfaceBeams box = CountSurfaceBeams(BoxScan(), bound);
  EXPECT_EQ(box.tested, 361);
  EXPECT_EQ(box.continuing, 361);  // the corners too: the other side's beam continues
  for (const double step_deg : {1.0, 0.25}) {
    const std::uint64_t seed = 11;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> range(0.5, 20.0);
    const int n = static_cast<int>(180.0 / step_deg) + 1;
    std::vector<double> r(static_cast<std::size_t>(n));
    for (double& x : r) x = range(rng);
    SensorModel sm;
    sm.range_noise_m = 0.01;
    const SurfaceBeams random =
        CountSurfaceBeams(Scan::FromUniform(-kPi / 2, step_deg * kDeg, r, sm), bound);
    EXPECT_EQ(random.tested, n);
    // About 1 pair in 9 links at 1 degree (1 in 40 at 0.25): a beam with two neighbours
    // continues one about 1 time in 5.
    EXPECT_LT(random.fraction(), 0.3) << "seed " << seed << ", " << step_deg << " deg: "
                                      << random.continuing << " of " << random.tested;
  }
}

TEST(SurfaceBeams, BeamsWithoutAValidNeighbourCloserThanLambdaAreNotTested) {
  const BreakpointParams bound;  // lambda 10 degrees
  Scan isolated = BoxScan();
  for (std::size_t i = 0; i < isolated.size(); i += 2) isolated.status[i] = BeamStatus::kMaxRange;
  const SurfaceBeams alone = CountSurfaceBeams(isolated, bound);
  EXPECT_EQ(alone.tested, 0);
  EXPECT_EQ(alone.fraction(), 1.0);
  // Beams 12 degrees apart: lambda or more, so no pair is tested.
  const SurfaceBeams sparse =
      CountSurfaceBeams(Scan::FromUniform(0.0, 12.0 * kDeg, {2.0, 9.0, 3.0, 7.0}, SensorModel{}),
                        bound);
  EXPECT_EQ(sparse.tested, 0);
  EXPECT_EQ(CountSurfaceBeams(Scan{}, bound).fraction(), 1.0);
}

// A scan that states no range noise is tested with the noise it is segmented with (its estimate,
// RangeNoiseOf), not with none: the bound's 3 sigma is the segmenters'.
TEST(SurfaceBeams, AScanThatStatesNoNoiseIsTestedWithTheNoiseItIsSegmentedWith) {
  const std::uint64_t seed = 4;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  Scan unstated = BoxScan(1.0, 0.8, 0.05);
  for (double& r : unstated.ranges_m) r += noise(rng);
  unstated.sensor.range_noise_m = 0.0;
  std::vector<double> scratch;
  Scan stated = unstated;
  stated.sensor.range_noise_m = RangeNoiseOf(unstated, scratch);
  ASSERT_GT(stated.sensor.range_noise_m, 0.02) << "seed " << seed;
  const BreakpointParams bound;
  const SurfaceBeams a = CountSurfaceBeams(unstated, bound), b = CountSurfaceBeams(stated, bound);
  EXPECT_EQ(a.tested, b.tested);
  EXPECT_EQ(a.continuing, b.continuing) << "seed " << seed;
  EXPECT_GT(a.fraction(), 0.9) << "seed " << seed;
}

}  // namespace
}  // namespace navmap
