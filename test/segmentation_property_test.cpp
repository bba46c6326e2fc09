// Seeded property tests of the segmenters on simulated scans: rigid motion, disjointness,
// fit residuals, streaming equals batch. Each failure names its seed.

#include <gtest/gtest.h>

#include <string>

#include "navmap/segmentation/segmenter.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

constexpr int kWorlds = 6;
constexpr int kPosesPerWorld = 8;

struct Case {
  sim::SimulatedScan sim;
  std::string trace;
  bool many_dropouts = false;  ///< 15 % dropouts instead of 1 %
};

// Simulated scans of seeded random worlds, with dropouts and mixed pixels, both presets; the
// dropouts at 1 % (mostly isolated) and at 15 % (runs of them too).
std::vector<Case> Cases() {
  std::vector<Case> cases;
  for (int preset = 0; preset < 4; ++preset) {
    sim::SimSensorParams sp = preset % 2 == 0 ? sim::SickPls() : sim::HokuyoUtm30lx();
    sp.dropout_probability = preset < 2 ? 0.01 : 0.15;
    sp.mixed_pixel_probability = 0.5;
    const sim::Simulator simulator(sp);
    for (std::uint64_t w = 1; w <= kWorlds; ++w) {
      const sim::World world = sim::RandomWorld(sim::RandomWorldParams{}, w);
      const auto poses = sim::SampleFreePoses(world, kPosesPerWorld, 100 + w);
      for (std::size_t k = 0; k < poses.size(); ++k) {
        const std::uint64_t seed = 1000 * w + k;
        cases.push_back({simulator.Simulate(world, poses[k], seed),
                         sp.name + " dropouts " + std::to_string(sp.dropout_probability) +
                             " world seed " + std::to_string(w) + " pose " +
                             std::to_string(k) + " noise seed " + std::to_string(seed),
                         preset >= 2});
      }
    }
  }
  return cases;
}

const std::vector<Case>& AllCases() {
  static const std::vector<Case> cases = Cases();
  return cases;
}

sim::World Moved(const sim::World& world, const Pose2& G) {
  sim::World out;
  for (const sim::Wall& w : world.walls()) out.AddWall(G * w.start, G * w.end);
  return out;
}

SegmenterParams For(Algorithm a) {
  SegmenterParams p;
  p.algorithm = a;
  return p;
}

class SegmenterProperty : public ::testing::TestWithParam<Algorithm> {};

TEST_P(SegmenterProperty, EveryPointInAtMostOneSegment) {
  Segmenter seg(For(GetParam()));
  long bridged = 0;
  for (const Case& c : AllCases()) {
    SCOPED_TRACE(c.trace);
    const Scan& scan = c.sim.scan;
    const SegmentationResult r = seg.Run(scan);
    int prev_last = -1;
    long points = 0;
    for (const Segment& s : r.segments) {
      EXPECT_GT(s.first_beam, prev_last);
      EXPECT_LE(s.first_beam, s.last_beam);
      // A segment starts and ends at valid beams; invalid beams inside (bridged dropouts) are
      // not its points.
      EXPECT_TRUE(scan.valid(static_cast<std::size_t>(s.first_beam))) << s.first_beam;
      EXPECT_TRUE(scan.valid(static_cast<std::size_t>(s.last_beam))) << s.last_beam;
      int valid = 0;
      for (int i = s.first_beam; i <= s.last_beam; ++i) {
        valid += scan.valid(static_cast<std::size_t>(i)) ? 1 : 0;
      }
      EXPECT_EQ(s.num_points, valid) << "beams " << s.first_beam << ".." << s.last_beam;
      bridged += s.last_beam - s.first_beam + 1 - valid;
      prev_last = s.last_beam;
      points += s.num_points;
    }
    EXPECT_EQ(points, r.diagnostics.points_in_segments);
    // Nothing is lost silently: every beam is in a segment, invalid, trimmed or dropped.
    EXPECT_EQ(r.diagnostics.points_in_segments + r.diagnostics.points_dropped +
                  r.diagnostics.points_trimmed + r.diagnostics.invalid_beams.total(),
              static_cast<long>(c.sim.scan.size()));
  }
  EXPECT_GT(bridged, 0) << "no dropout bridged: the cases do not test it";
}

// True when b's segments are a's rotated by R, beam for beam.
bool Rotated(const SegmentationResult& a, const SegmentationResult& b, const Pose2& R) {
  if (a.segments.size() != b.segments.size()) return false;
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    if (a.segments[i].first_beam != b.segments[i].first_beam ||
        a.segments[i].last_beam != b.segments[i].last_beam ||
        (R * a.segments[i].start - b.segments[i].start).norm() > 1e-9 ||
        (R * a.segments[i].end - b.segments[i].end).norm() > 1e-9) {
      return false;
    }
  }
  return true;
}

TEST_P(SegmenterProperty, RotatingTheBeamsRotatesTheSegments) {
  // Rotating every beam rotates the segments exactly, except where a decision lies within
  // rounding of its threshold (the rotated points differ in the last bits): such flips must be
  // rare and move one boundary or one segment at most.
  Segmenter seg(For(GetParam()));
  int cases = 0, flipped = 0;
  for (const Case& c : AllCases()) {
    for (double turn : {0.3, -1.2, 3.0}) {
      SCOPED_TRACE(c.trace + ", turn " + std::to_string(turn));
      Scan turned = c.sim.scan;
      for (double& a : turned.angles_rad) a += turn;
      const SegmentationResult r0 = seg.Run(c.sim.scan);
      const SegmentationResult r1 = seg.Run(turned);
      ++cases;
      if (Rotated(r0, r1, Pose2(0.0, 0.0, turn))) continue;
      ++flipped;
      EXPECT_LE(std::abs(static_cast<long>(r0.segments.size()) - static_cast<long>(r1.segments.size())), 1);
    }
  }
  EXPECT_LE(flipped, cases / 30) << flipped << " of " << cases << " rotated scans differ";
}

TEST_P(SegmenterProperty, MovingTheWorldMovesTheSegmentsTheSameWay) {
  // The same world seen from T_world_sensor and, moved by G, from G * T_world_sensor gives the
  // same scan; the segments placed in the world frame move by G.
  Segmenter seg(For(GetParam()));
  const sim::Simulator simulator(sim::SickPls());
  const Pose2 G(3.7, -12.5, 2.1);
  for (std::uint64_t w = 1; w <= 3; ++w) {
    const sim::World world = sim::RandomWorld(sim::RandomWorldParams{}, w);
    const sim::World moved = Moved(world, G);
    for (const Pose2& T : sim::SampleFreePoses(world, 5, 7 * w)) {
      SCOPED_TRACE("world seed " + std::to_string(w));
      const SegmentationResult a = seg.Run(simulator.Simulate(world, T, w).scan);
      const SegmentationResult b = seg.Run(simulator.Simulate(moved, G * T, w).scan);
      ASSERT_EQ(a.segments.size(), b.segments.size());
      for (std::size_t i = 0; i < a.segments.size(); ++i) {
        EXPECT_LT((G * (T * a.segments[i].start) - (G * T) * b.segments[i].start).norm(), 1e-6);
        EXPECT_LT((G * (T * a.segments[i].end) - (G * T) * b.segments[i].end).norm(), 1e-6);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllAlgorithms, SegmenterProperty,
                         ::testing::Values(Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf),
                         [](const auto& param_info) { return std::string(ToString(param_info.param)); });

// The largest range among the valid beams of `s`: where its threshold is largest.
double MaxRange(const Scan& scan, const Segment& s) {
  double r_max = 0.0;
  for (int i = s.first_beam; i <= s.last_beam; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (scan.valid(k)) r_max = std::max(r_max, scan.ranges_m[k]);
  }
  return r_max;
}

TEST(SegmenterProperty, IepfResidualsWithinThreshold) {
  // Every point is within its threshold of its chord after the split. The boundary between two
  // neighbours may then move by up to three points to where the two lines fit best, which can
  // give an outlier at a corner to the nearer of two lines it fits neither, and the refit moves
  // the line: the bound is the threshold plus a fifth (measured worst here: 1.11 T, a 3.9-sigma
  // outlier next to a corner). With 15 % dropouts bridged, segments are longer, and one end of
  // a 5 cm-sigma wall at 1 m took a run of same-side noise: 1.30 T, so 1.35 T there.
  // The paper's fixed tests (noise_alpha = 0): the statistical ones raise T with n.
  IepfParams fixed;
  fixed.noise_alpha = 0.0;
  IepfSegmenter iepf(fixed);
  const RangeThreshold& t = iepf.params().distance;
  long within = 0, segments = 0;
  for (const Case& c : AllCases()) {
    SCOPED_TRACE(c.trace);
    const double bound = c.many_dropouts ? 1.35 : 1.2;
    for (const Segment& s : iepf.Run(c.sim.scan).segments) {
      // The split threshold of a range of n points is raised to the Bonferroni level z(n).
      const double limit = t.At(MaxRange(c.sim.scan, s), c.sim.scan.sensor.range_noise_m) *
                           iepf.params().NoiseScale(t, s.num_points);
      EXPECT_LE(s.max_residual_m, bound * limit) << "beams " << s.first_beam << ".." << s.last_beam;
      EXPECT_LE(s.mean_residual_m, s.max_residual_m);
      within += s.max_residual_m <= limit ? 1 : 0;
      ++segments;
    }
  }
  EXPECT_GE(within, segments - segments / 100) << within << " of " << segments << " within T";
}

TEST(SegmenterProperty, LtResidualsNearThreshold) {
  // LT tests each point against the line fitted before it, at T(r) with its noise floor raised
  // by TestScale(n) (largest at the seed); the final refit of all points may move the line, so
  // the bound is that threshold plus a third (measured worst here: 1.31 T, at 50 m on a wall
  // with 1 % dropouts; with 15 % dropouts bridged, 1.30 T at the end of a 5 cm-sigma wall at
  // 1 m: 1.35 T there).
  LtSegmenter lt;
  const RangeThreshold& t = lt.params().distance;
  const double floor_scale = lt.params().TestScale(lt.params().seed_points);
  for (const Case& c : AllCases()) {
    SCOPED_TRACE(c.trace);
    const double bound = c.many_dropouts ? 1.35 : 1.33;
    const ScanThreshold scan_t = ScanThreshold::For(t, c.sim.scan.sensor.range_noise_m);
    for (const Segment& s : lt.Run(c.sim.scan).segments) {
      const double r_max = MaxRange(c.sim.scan, s);
      EXPECT_LE(s.max_residual_m, bound * scan_t.At(r_max, floor_scale))
          << "beams " << s.first_beam << ".." << s.last_beam;
    }
  }
}

template <class Segmenter>
void ExpectStreamingEqualsBatch(Segmenter& seg) {
  for (const Case& c : AllCases()) {
    SCOPED_TRACE(c.trace);
    const Scan& scan = c.sim.scan;
    const SegmentationResult batch = seg.Run(scan);
    std::vector<Segment> streamed;
    seg.Begin(scan.sensor);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      if (auto s = seg.Push(scan.ranges_m[i], scan.angles_rad[i])) {
        // Emitted once complete: its last beam is before the beam just pushed.
        EXPECT_LT(s->last_beam, static_cast<int>(i));
        streamed.push_back(*s);
      }
    }
    while (auto s = seg.End()) streamed.push_back(*s);
    ASSERT_EQ(streamed.size(), batch.segments.size());
    for (std::size_t i = 0; i < streamed.size(); ++i) {
      EXPECT_EQ(streamed[i].first_beam, batch.segments[i].first_beam);
      EXPECT_EQ(streamed[i].last_beam, batch.segments[i].last_beam);
      EXPECT_EQ(streamed[i].start, batch.segments[i].start);
      EXPECT_EQ(streamed[i].end, batch.segments[i].end);
      EXPECT_EQ(streamed[i].covariance, batch.segments[i].covariance);
    }
    const SegmentationDiagnostics& d = seg.stream_diagnostics();
    EXPECT_EQ(d.segments, batch.diagnostics.segments);
    EXPECT_EQ(d.points_trimmed, batch.diagnostics.points_trimmed);
    EXPECT_EQ(d.invalid_beams.total(), batch.diagnostics.invalid_beams.total());
  }
}

TEST(SegmenterProperty, SefStreamingEqualsBatch) {
  SefSegmenter sef;
  ExpectStreamingEqualsBatch(sef);
  SefParams ba;
  ba.rule = JumpRule::kBorgesAldon;
  SefSegmenter sef_ba(ba);
  ExpectStreamingEqualsBatch(sef_ba);
}

TEST(SegmenterProperty, LtStreamingEqualsBatch) {
  LtSegmenter lt;
  ExpectStreamingEqualsBatch(lt);
}

}  // namespace
}  // namespace navmap
