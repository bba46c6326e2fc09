// Tests of the map's polygons: corners between segments, labelled and linked, closed rooms.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

#include "corners.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/sim/world.hpp"
#include "support/map_fixtures.hpp"

namespace navmap {
namespace {

using test::Mapper;
using test::NoiseFree;
using test::Room;
using test::RoomMap;
using test::Synthetic;

// ---- the corner of two segments ----

TEST(MapCorners, CornerIsTheIntersectionOfTheTwoLines) {
  const MapParams p;
  // A room's corner at (-1, 2) seen from the origin: the wall y = 2 ends near it, the wall
  // x = -1 starts near it.
  const Segment a = Synthetic({1.0, 2.0}, {-0.95, 2.0});
  const Segment b = Synthetic({-1.0, 1.96}, {-1.0, 0.0});
  const auto x = map_detail::CornerBetween(a, b, p);
  ASSERT_TRUE(x);
  EXPECT_NEAR(x->x(), -1.0, 1e-12);
  EXPECT_NEAR(x->y(), 2.0, 1e-12);
  EXPECT_FALSE(map_detail::CornerBetween(b, a, p));  // b's end is not near a's start
}

TEST(MapCorners, NoCornerForNearlyParallelLinesOrFarEndpoints) {
  const MapParams p;
  const Segment a = Synthetic({1.0, 2.0}, {-0.95, 2.0});
  // Meeting at half of corner_min_angle_rad.
  const double t = 0.5 * p.corner_min_angle_rad;
  const Segment shallow =
      Synthetic({-1.0, 2.0}, {-1.0 - 2.0 * std::cos(t), 2.0 + 2.0 * std::sin(t)});
  EXPECT_FALSE(map_detail::CornerBetween(a, shallow, p));
  // At a right angle, but the intersection is beyond corner_distance_m of a's end.
  const double x = -0.95 - 2.0 * p.corner_distance_m;
  EXPECT_FALSE(map_detail::CornerBetween(a, Synthetic({x, 1.96}, {x, 0.0}), p));
}

// ---- polygons of mapped worlds ----

TEST(NavMap, RoomAndBoxCornersAreLabelledAndConnectedIntoPolygons) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  const auto corner_at = [&](const Eigen::Vector2d& v) {
    for (const MapSegment& s : map.segments()) {
      if (s.end_kind == EndpointKind::kCorner && (s.segment.end - v).norm() < 0.05) {
        const MapSegment& next = map.segments()[static_cast<std::size_t>(s.end_link)];
        EXPECT_EQ(next.start_link, s.id);
        EXPECT_EQ(next.start_kind, EndpointKind::kCorner);
        EXPECT_EQ(next.segment.start, s.segment.end);  // snapped to the lines' intersection
        return true;
      }
    }
    return false;
  };
  for (const auto& v : room.world.rooms()[0]) EXPECT_TRUE(corner_at(v)) << v.transpose();
  for (std::size_t b = 0; b < 3; ++b) {  // the fourth box's top face is never seen
    for (const auto& v : room.world.obstacles()[b]) EXPECT_TRUE(corner_at(v)) << v.transpose();
  }
  // The room outline and the three boxes are closed polygons.
  int closed_of_8 = 0, closed_of_4 = 0;
  for (const auto& chain : map.Polygons()) {
    if (chain.front() != chain.back()) continue;
    closed_of_8 += chain.size() == 9 ? 1 : 0;
    closed_of_4 += chain.size() == 5 ? 1 : 0;
  }
  EXPECT_EQ(closed_of_8, 1);
  EXPECT_GE(closed_of_4, 3);  // the small box too, if its top face was seen
}

TEST(NavMap, FullCircleScansWrapAroundAndCloseTheRoom) {
  sim::SimSensorParams ring = NoiseFree(sim::SickPls());
  ring.num_beams = 720;
  ring.start_angle_rad = -kPi;
  ring.angle_increment_rad = kPi / 360.0;
  sim::World world;
  world.AddRoom({{0, 0}, {8, 0}, {8, 6}, {0, 6}});
  Mapper m(ring);
  m.Insert(world, Pose2(4.0, 3.0, 0.0), 1);  // beams 0 and 719 both look at the west wall
  m.Insert(world, Pose2(4.2, 2.9, 0.3), 2);
  ASSERT_EQ(m.map.segments().size(), 4u);
  for (const MapSegment& s : m.map.segments()) {
    EXPECT_EQ(s.start_kind, EndpointKind::kCorner);
    EXPECT_EQ(s.end_kind, EndpointKind::kCorner);
  }
  const auto polygons = m.map.Polygons();
  ASSERT_EQ(polygons.size(), 1u);
  EXPECT_EQ(polygons[0].size(), 5u);
  EXPECT_EQ(polygons[0].front(), polygons[0].back());
  // No field-of-view gap: the free area goes all round the sensor.
  EXPECT_EQ(m.map.Classify({1.0, 3.0}), Occupancy::kFree);
  EXPECT_EQ(m.map.Classify({7.0, 3.0}), Occupancy::kFree);
  EXPECT_EQ(m.map.Classify({9.0, 3.0}), Occupancy::kUnknown);
}

}  // namespace
}  // namespace navmap
