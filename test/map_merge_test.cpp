// Tests of merging scan segments into the map: the match gates, refits, fusion of map
// segments, walls seen from both sides.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

#include "merge.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/sim/world.hpp"
#include "support/map_fixtures.hpp"

namespace navmap {
namespace {

using test::Mapper;
using test::NoiseFree;
using test::Synthetic;

// ---- the match gates ----

TEST(MapMerge, MatchOffsetPassesACloseOverlappingSegmentAndGivesItsOffset) {
  const MapParams p;
  const Segment wall = Synthetic({2.0, 1.0}, {0.0, 1.0});  // normal +y, away from the origin
  const auto offset = map_detail::MatchOffset(wall, Synthetic({3.0, 1.03}, {1.0, 1.03}), 0.0, p);
  ASSERT_TRUE(offset);
  EXPECT_NEAR(*offset, 0.03, 1e-12);
}

TEST(MapMerge, MatchOffsetRejectsAFailedAngleOffsetOrGapGate) {
  const MapParams p;
  const Segment wall = Synthetic({2.0, 1.0}, {0.0, 1.0});
  // The same wall seen from the other side: the normals are opposite.
  Segment back = Synthetic({0.0, 1.0}, {2.0, 1.0});
  back.line = back.line.Flipped();
  EXPECT_FALSE(map_detail::MatchOffset(wall, back, 0.0, p));
  // Beyond merge_offset_m of the line.
  const double y = 1.0 + 1.5 * p.merge_offset_m;
  EXPECT_FALSE(map_detail::MatchOffset(wall, Synthetic({2.0, y}, {0.0, y}), 0.0, p));
  // Along the line, a gap beyond merge_gap_m; one within it passes.
  const double far = -p.merge_gap_m - 0.05, near = -p.merge_gap_m + 0.05;
  EXPECT_FALSE(map_detail::MatchOffset(wall, Synthetic({far, 1.0}, {far - 1.0, 1.0}), 0.0, p));
  EXPECT_TRUE(map_detail::MatchOffset(wall, Synthetic({near, 1.0}, {near - 1.0, 1.0}), 0.0, p));
  // 1 m long, turned by twice merge_angle_rad about a point of the wall (its ends stay within
  // merge_offset_m); an uncertain angle widens the gate.
  const double a = 2.0 * p.merge_angle_rad;
  const Eigen::Vector2d half = 0.5 * Eigen::Vector2d(std::cos(a), std::sin(a));
  const Eigen::Vector2d centre(1.0, 1.0);
  const Segment turned = Synthetic(centre + half, centre - half);
  EXPECT_FALSE(map_detail::MatchOffset(wall, turned, 0.0, p));
  const double sigma = a / p.merge_angle_sigmas * 1.5;
  EXPECT_TRUE(map_detail::MatchOffset(wall, turned, sigma * sigma, p));
}

// ---- merging scans ----

TEST(NavMap, InsertingTheSameScanTwiceDoesNotGrowTheMap) {
  const sim::World world = sim::RoomWithBoxesWorld();
  Mapper m;
  m.Insert(world, Pose2(3.5, 4.5, -0.4), 5);
  const std::vector<MapSegment> before = m.map.segments();
  const std::size_t points = m.map.num_points(), bytes = m.map.MemoryBytes();
  const InsertStats stats = m.map.Insert(m.segments, m.last.scan, Pose2(3.5, 4.5, -0.4));
  EXPECT_EQ(stats.added, 0);
  EXPECT_EQ(stats.removed, 0);
  EXPECT_EQ(stats.points_added, 0);
  EXPECT_FALSE(stats.visibility_stored);
  ASSERT_EQ(m.map.segments().size(), before.size());
  EXPECT_EQ(m.map.num_points(), points);
  EXPECT_EQ(m.map.num_visibility_polygons(), 1u);
  EXPECT_EQ(m.map.MemoryBytes(), bytes);
  for (std::size_t i = 0; i < before.size(); ++i) {
    const Segment& a = before[i].segment;
    const Segment& b = m.map.segments()[i].segment;
    EXPECT_EQ(m.map.segments()[i].observations, 2);
    EXPECT_NEAR((a.start - b.start).norm(), 0.0, 1e-9);
    EXPECT_NEAR((a.end - b.end).norm(), 0.0, 1e-9);
    EXPECT_NEAR(a.line.a() * b.line.a() + a.line.b() * b.line.b(), 1.0, 1e-12);
    EXPECT_EQ(b.num_points, 2 * a.num_points);
  }
}

TEST(NavMap, ScanSegmentBridgingTwoMapSegmentsFusesThem) {
  NavMap map;
  Scan no_beams;
  InsertStats s1 = map.Insert(
      {Synthetic({1.0, 2.0}, {0.0, 2.0}), Synthetic({2.25, 2.0}, {1.25, 2.0})}, no_beams, Pose2());
  EXPECT_EQ(s1.added, 2);
  ASSERT_EQ(map.segments().size(), 2u);
  InsertStats s2 = map.Insert({Synthetic({1.8, 2.0}, {0.5, 2.0})}, no_beams, Pose2());
  EXPECT_EQ(s2.merged, 1);
  EXPECT_EQ(s2.fused, 1);
  ASSERT_EQ(map.segments().size(), 1u);
  const MapSegment& s = map.segments()[0];
  EXPECT_EQ(s.id, 0);
  EXPECT_EQ(s.observations, 3);
  EXPECT_NEAR(s.segment.start.x(), 2.25, 1e-9);  // start -> end runs along -x for normal +y
  EXPECT_NEAR(s.segment.end.x(), 0.0, 1e-9);
  EXPECT_NEAR(s.segment.line.b(), 1.0, 1e-12);
}

TEST(NavMap, WallSeenFromBothSidesGivesTwoOppositelyOrientedSegments) {
  sim::World world;
  world.AddRoom({{0, 0}, {10, 0}, {10, 6}, {0, 6}});
  world.AddPolyline({{5, 1}, {5, 5}});
  Mapper m(NoiseFree(sim::SickPls()));
  m.Insert(world, Pose2(2.5, 3.0, 0.0), 1);
  m.Insert(world, Pose2(7.5, 3.0, kPi), 2);
  int facing_east = 0, facing_west = 0;
  for (const MapSegment& s : m.map.segments()) {
    if (std::abs(s.segment.midpoint().x() - 5.0) > 0.05) continue;
    facing_east += s.segment.line.a() > 0.99 ? 1 : 0;
    facing_west += s.segment.line.a() < -0.99 ? 1 : 0;
  }
  EXPECT_EQ(facing_east, 1);
  EXPECT_EQ(facing_west, 1);
  const auto hit = m.map.RayCast({2.5, 3.0}, {1.0, 0.0}, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->range_m, 2.5, 1e-6);
  EXPECT_TRUE(hit->from_front);
  EXPECT_GT(m.map.segments()[static_cast<std::size_t>(hit->segment_id)].segment.line.a(), 0.99);
}

}  // namespace
}  // namespace navmap
