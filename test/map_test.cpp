// Tests of the navigation map as a whole: parameters, inserting scans, end labels, queries.
// The parts have their own: map_merge_test, map_corners_test, map_evidence_test,
// map_visibility_test, map_io_test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/map/map_io.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"
#include "support/map_fixtures.hpp"

namespace navmap {
namespace {

using test::Mapper;
using test::NearestWall;
using test::NoiseFree;
using test::Room;
using test::RoomMap;
using test::Synthetic;
using test::WallDistance;

/// Length of the union of every wall portion seen by the scans (portions of >= 8 valid beams).
double VisibleWallLength(const sim::World& world, const std::vector<sim::SimulatedScan>& scans) {
  std::map<int, std::vector<std::pair<double, double>>> seen;
  for (const auto& s : scans) {
    for (const sim::VisibleWall& v : s.visible_walls) {
      if (v.num_valid_beams < 8) continue;
      const sim::Wall& w = world.walls()[static_cast<std::size_t>(v.wall_id)];
      const Eigen::Vector2d d = (w.end - w.start).normalized();
      const double a = d.dot(s.T_world_sensor * v.start - w.start);
      const double b = d.dot(s.T_world_sensor * v.end - w.start);
      seen[v.wall_id].emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  double total = 0.0;
  for (auto& [id, intervals] : seen) {
    std::sort(intervals.begin(), intervals.end());
    double lo = intervals[0].first, hi = intervals[0].second;
    for (const auto& [a, b] : intervals) {
      if (a > hi) {
        total += hi - lo;
        lo = a;
      }
      hi = std::max(hi, b);
    }
    total += hi - lo;
  }
  return total;
}

bool HasField(const std::vector<Violation>& v, const std::string& field) {
  return std::any_of(v.begin(), v.end(), [&](const Violation& x) { return x.field == field; });
}

// ---- parameters ----

TEST(MapParams, DefaultsAreValid) { EXPECT_TRUE(MapParams{}.Validate().empty()); }

TEST(MapParams, ValidateNamesEveryBrokenFieldAndTheConstructorThrows) {
  MapParams p;
  p.merge_angle_rad = 0.0;
  p.merge_angle_sigmas = -1.0;
  p.merge_max_angle_rad = 2.0;
  p.merge_offset_m = 0.0;
  p.merge_gap_m = -0.1;
  p.end_window_m = 0.0;
  p.corner_distance_m = -1.0;
  p.corner_min_angle_rad = 0.0;
  p.cell_size_m = 0.0;
  p.point_cell_m = std::numeric_limits<double>::quiet_NaN();
  p.occupied_distance_m = -0.1;
  p.occlusion_jump_m = 0.0;
  p.no_return_free_m = -1.0;
  p.new_max_angle_sigma_rad = 0.0;
  p.see_through_margin_m = 0.0;
  p.contradiction_distance_m = -1.0;
  p.visibility_tolerance_m = -1.0;
  p.visibility_min_distance_m = -1.0;
  p.visibility_min_angle_rad = -1.0;
  p.visibility_min_new_fraction = 1.5;
  const std::vector<Violation> v = p.Validate();
  const std::vector<std::string> fields = {"merge_angle_rad",
                                           "merge_angle_sigmas",
                                           "merge_max_angle_rad",
                                           "merge_offset_m",
                                           "merge_gap_m",
                                           "end_window_m",
                                           "corner_distance_m",
                                           "corner_min_angle_rad",
                                           "cell_size_m",
                                           "point_cell_m",
                                           "occupied_distance_m",
                                           "occlusion_jump_m",
                                           "no_return_free_m",
                                           "new_max_angle_sigma_rad",
                                           "see_through_margin_m",
                                           "contradiction_distance_m",
                                           "visibility_tolerance_m",
                                           "visibility_min_distance_m",
                                           "visibility_min_angle_rad",
                                           "visibility_min_new_fraction"};
  EXPECT_EQ(v.size(), fields.size());
  for (const auto& f : fields) EXPECT_TRUE(HasField(v, "MapParams." + f)) << f;
  try {
    NavMap map(p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.violations().size(), fields.size());
    const std::string what = e.what();
    EXPECT_NE(what.find("MapParams.merge_gap_m = -0.1: must be >= 0"), std::string::npos) << what;
    EXPECT_NE(what.find("MapParams.point_cell_m = nan"), std::string::npos) << what;
    EXPECT_NE(what.find("MapParams.visibility_min_new_fraction = 1.5: must be in [0, 1]"),
              std::string::npos)
        << what;
  }
}

// ---- inserting ----

TEST(NavMap, FirstScanFormsTheMapWithNormalsFacingAwayFromTheSensor) {
  const sim::World world = sim::RoomWithBoxesWorld();
  Mapper m;
  NavMap empty_map;
  EXPECT_TRUE(empty_map.empty());
  const Pose2 pose(4.0, 4.5, 0.3);
  const InsertStats stats = m.Insert(world, pose, 1);
  EXPECT_FALSE(m.map.empty());
  EXPECT_EQ(stats.merged, 0);
  EXPECT_EQ(stats.added + stats.rejected, static_cast<int>(m.segments.size()));
  ASSERT_EQ(m.map.segments().size(), static_cast<std::size_t>(stats.added));
  EXPECT_GT(stats.added, 5);
  for (const MapSegment& s : m.map.segments()) {
    EXPECT_EQ(s.observations, 1);
    EXPECT_LT(s.segment.line.SignedDistance(pose.translation()), 0.0) << "segment " << s.id;
    EXPECT_GT((s.segment.end - s.segment.start)
                  .dot(Eigen::Vector2d(-s.segment.line.b(), s.segment.line.a())),
              0.0);
  }
  EXPECT_EQ(m.map.num_visibility_polygons(), 1u);
  EXPECT_GT(m.map.num_points(), 100u);
}

TEST(NavMap, ManyScansGiveSegmentsOnTheTrueWallsFacingTheFreeSide) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  double length = 0.0, on_walls = 0.0;
  for (const MapSegment& ms : map.segments()) {
    const Segment& s = ms.segment;
    length += s.length();
    for (double f = 0.0; f <= 1.0; f += 0.02) {
      on_walls +=
          NearestWall(room.world, s.start + f * (s.end - s.start)) <= 0.05 ? s.length() / 51 : 0.0;
    }
    // Well-observed segments: both ends within a few cm of one wall.
    if (ms.observations >= 5 && s.length() >= 0.5) {
      double best = 1e9;
      for (const sim::Wall& w : room.world.walls()) {
        best = std::min(best, std::max(WallDistance(w, s.start), WallDistance(w, s.end)));
      }
      EXPECT_LT(best, 0.05) << "segment " << ms.id << " " << s.start.transpose() << " -> "
                            << s.end.transpose();
    }
    // The normal faces away from the free side the wall was seen from.
    const Eigen::Vector2d mid = s.midpoint(), n = s.line.normal();
    EXPECT_TRUE(room.world.IsFree(mid - 0.15 * n, 0.0)) << "segment " << ms.id;
    EXPECT_FALSE(room.world.IsFree(mid + 0.15 * n, 0.0)) << "segment " << ms.id;
  }
  const double visible = VisibleWallLength(room.world, room.scans);
  EXPECT_NEAR(length, visible, 0.08 * visible)
      << "map " << length << " m, visible " << visible << " m";
  EXPECT_GT(on_walls, 0.95 * length);     // spurious pieces live until contradicted
  EXPECT_LE(map.segments().size(), 32u);  // 26 walls, of which the small box's top is unseen
}

TEST(NavMap, MemoryGrowsWithTheEnvironmentNotWithTheNumberOfScans) {
  const sim::World world = sim::RoomWithBoxesWorld();
  Mapper m;
  const std::vector<Pose2> poses = sim::SampleFreePoses(world, 1500, 11);
  m.InsertAll(world, {poses.begin(), poses.begin() + 300}, 1000);
  const std::size_t segments = m.map.segments().size(), bytes = m.map.MemoryBytes();
  const std::size_t polygons = m.map.num_visibility_polygons();
  long observations = 0;
  for (const MapSegment& s : m.map.segments()) observations += s.observations;
  m.InsertAll(world, {poses.begin() + 300, poses.end()}, 5000);  // four times as many again
  long observations_after = 0;
  for (const MapSegment& s : m.map.segments()) observations_after += s.observations;
  EXPECT_GT(observations_after, observations + 1200 * 5);  // the scans were merged, not dropped
  EXPECT_LE(m.map.segments().size(), segments + 5);
  EXPECT_LE(m.map.num_visibility_polygons(), polygons + 10);
  EXPECT_LT(static_cast<double>(m.map.MemoryBytes()), 1.2 * static_cast<double>(bytes))
      << "after 300 scans " << bytes << " bytes, after 1500 " << m.map.MemoryBytes();
}

TEST(NavMap, EndpointsAreLabelledFromTheNeighbouringBeams) {
  sim::World world;
  world.AddRoom({{-15, -15}, {15, -15}, {15, 15}, {-15, 15}});
  world.AddPolyline({{4, -3}, {4, 3}});    // front wall, ends free in front of the far wall
  world.AddPolyline({{10, 5}, {-10, 5}});  // left wall, beyond the field of view at x < 0
  world.AddBox({2.0, -0.3}, {2.3, 0.3});   // occludes the middle of the front wall
  Mapper m(NoiseFree(sim::SickPls()));
  m.Insert(world, Pose2(), 1);
  const auto find = [&](const Eigen::Vector2d& p) -> const MapSegment* {
    for (const MapSegment& s : m.map.segments()) {
      if (s.segment.DistanceTo(p) < 0.02) return &s;
    }
    return nullptr;
  };
  const MapSegment* lower = find({4.0, -2.0});
  const MapSegment* upper = find({4.0, 2.0});
  const MapSegment* left = find({3.0, 5.0});
  const MapSegment* box = find({2.0, 0.0});
  ASSERT_TRUE(lower && upper && left && box);
  EXPECT_NE(lower, upper);                               // split by the box's shadow
  EXPECT_EQ(lower->start_kind, EndpointKind::kEdge);     // at (4, -3)
  EXPECT_EQ(lower->end_kind, EndpointKind::kOcclusion);  // behind the box
  EXPECT_EQ(upper->start_kind, EndpointKind::kOcclusion);
  EXPECT_EQ(upper->end_kind, EndpointKind::kEdge);        // at (4, 3)
  EXPECT_EQ(left->start_kind, EndpointKind::kOcclusion);  // behind the front wall's end
  EXPECT_EQ(left->end_kind, EndpointKind::kRangeEnd);     // the last beam, at 90 deg
  EXPECT_NEAR(left->segment.end.x(), 0.0, 0.03);
  EXPECT_EQ(box->start_kind, EndpointKind::kEdge);
  EXPECT_EQ(box->end_kind, EndpointKind::kEdge);
}

TEST(NavMap, BadDataIsSkippedAndCountedNotThrown) {
  const sim::World world = sim::RoomWithBoxesWorld();
  Mapper m;
  m.Insert(world, Pose2(4.0, 4.0, 0.0), 1);
  const std::string before = MapToJson(m.map);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const InsertStats bad_pose = m.map.Insert(m.segments, m.last.scan, Pose2(nan, 0.0, 0.0));
  EXPECT_EQ(bad_pose.skipped, static_cast<int>(m.segments.size()));
  Segment broken = m.segments[0];
  broken.end.x() = nan;
  const InsertStats bad_segment = m.map.Insert({broken}, Scan(), Pose2(4.0, 4.0, 0.0));
  EXPECT_EQ(bad_segment.skipped, 1);
  EXPECT_EQ(MapToJson(m.map), before);
  EXPECT_FALSE(m.map.NearestPoint({nan, 1.0}, 1.0));
  EXPECT_EQ(m.map.Classify({nan, 1.0}), Occupancy::kUnknown);
  EXPECT_FALSE(m.map.RayCast({4.0, 4.0}, {0.0, 0.0}, 5.0));
}

// ---- queries ----

/// Brute force: range of the nearest crossing of the ray with any of `segments` (a, b pairs).
double NearestCrossing(const Eigen::Vector2d& o, const Eigen::Vector2d& d,
                       const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& segments,
                       int& index) {
  double best = std::numeric_limits<double>::infinity();
  index = -1;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Eigen::Vector2d e = segments[i].second - segments[i].first, b = segments[i].first - o;
    const double det = e.x() * d.y() - e.y() * d.x();
    if (std::abs(det) < 1e-12) continue;
    const double t = (e.x() * b.y() - e.y() * b.x()) / det,
                 u = (d.x() * b.y() - d.y() * b.x()) / det;
    if (t > 0 && u >= 0 && u <= 1 && t < best) {
      best = t;
      index = static_cast<int>(i);
    }
  }
  return best;
}

TEST(NavMap, RayCastHitsTheExpectedWallAtTheExpectedRange) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> walls, segments;
  for (const sim::Wall& w : room.world.walls()) walls.emplace_back(w.start, w.end);
  for (const MapSegment& s : map.segments()) segments.emplace_back(s.segment.start, s.segment.end);
  int within_5cm = 0, front = 0, rays = 0;
  const std::vector<Eigen::Vector2d> origins = {{5.0, 4.0}, {1.0, 7.0}, {8.5, 1.5}, {17.0, 3.5}};
  for (const Eigen::Vector2d& origin : origins) {
    for (int k = 0; k < 72; ++k) {
      const double a = k * kPi / 36.0 + 0.0123;  // off the directions that graze box corners
      const Eigen::Vector2d d(std::cos(a), std::sin(a));
      SCOPED_TRACE("from " + std::to_string(origin.x()) + ", " + std::to_string(origin.y()) +
                   " at " + std::to_string(a));
      int wall = -1, segment = -1;
      const double truth = NearestCrossing(origin, d, walls, wall);
      const double on_map = NearestCrossing(origin, d, segments, segment);
      const auto hit = map.RayCast(origin, d, 50.0);
      ASSERT_TRUE(hit);
      EXPECT_EQ(hit->segment_id, segment);  // the grid walk finds what testing every segment does
      EXPECT_NEAR(hit->range_m, on_map, 1e-9);
      EXPECT_NEAR((hit->point - (origin + on_map * d)).norm(), 0.0, 1e-9);
      EXPECT_FALSE(map.RayCast(origin, d, 0.999 * on_map));
      if (wall >= 20) continue;  // the small box down the corridor is seen too rarely
      // The map's wall is where the true one is (a young spurious piece may be in the way).
      ++rays;
      front += hit->from_front ? 1 : 0;
      within_5cm +=
          std::abs(hit->range_m - truth) <= 0.05 &&
          WallDistance(room.world.walls()[static_cast<std::size_t>(wall)], hit->point) <= 0.05;
    }
  }
  EXPECT_GT(rays, 250);
  EXPECT_GE(within_5cm, 0.95 * rays) << within_5cm << " of " << rays;
  EXPECT_GE(front, 0.98 * rays) << front << " of " << rays;
  EXPECT_FALSE(map.RayCast({5.0, 4.0}, {1.0, 0.0}, 0.0));
}

TEST(NavMap, SpatialQueriesEqualBruteForce) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  std::vector<Eigen::Vector2d> all_points;
  map.PointsNear({10.0, 4.0}, 1e3, all_points);
  ASSERT_EQ(all_points.size(), map.num_points());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(-2.0, 22.0), uy(-2.0, 10.0), ur(0.0, 3.0);
  std::vector<int> ids;
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    const double r = q % 50 == 0 ? 30.0 : ur(rng);
    SCOPED_TRACE("query " + std::to_string(q));
    map.SegmentsNear(p, r, ids);
    std::vector<int> expected;
    double nearest = std::numeric_limits<double>::infinity();
    for (const MapSegment& s : map.segments()) {
      if (s.segment.DistanceTo(p) <= r) expected.push_back(s.id);
      nearest = std::min(nearest, s.segment.DistanceTo(p));
    }
    EXPECT_EQ(ids, expected);
    const auto sd = map.SignedDistance(p, r);
    ASSERT_EQ(sd.has_value(), nearest <= r);
    if (sd) {
      EXPECT_DOUBLE_EQ(std::abs(sd->signed_distance_m), nearest);
      const Line& line = map.segments()[static_cast<std::size_t>(sd->segment_id)].segment.line;
      EXPECT_EQ(sd->signed_distance_m < 0.0, line.SignedDistance(p) < 0.0);
    }
    double best = std::numeric_limits<double>::infinity();
    for (const auto& x : all_points) best = std::min(best, (x - p).norm());
    const auto np = map.NearestPoint(p, r);
    ASSERT_EQ(np.has_value(), best <= r);
    if (np) {
      EXPECT_DOUBLE_EQ((*np - p).norm(), best);
    }
  }
  // From inside the room the nearest wall is in front: negative signed distance.
  const auto inside = map.SignedDistance({5.0, 1.0}, 5.0);
  ASSERT_TRUE(inside);
  EXPECT_NEAR(inside->signed_distance_m, -1.0, 0.03);
}

TEST(NavMap, EmptyMapAnswersEveryQuery) {
  const NavMap map;
  std::vector<int> ids = {1, 2};
  map.SegmentsNear({0.0, 0.0}, 1e9, ids);
  EXPECT_TRUE(ids.empty());
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(map.NearestPoint({0.0, 0.0}, inf));
  EXPECT_FALSE(map.SignedDistance({0.0, 0.0}, inf));
  EXPECT_FALSE(map.RayCast({0.0, 0.0}, {1.0, 0.0}, 1e9));
  EXPECT_EQ(map.Classify({0.0, 0.0}), Occupancy::kUnknown);
  EXPECT_TRUE(map.Polygons().empty());
  EXPECT_EQ(map.num_points(), 0u);
  EXPECT_EQ(MapToJson(MapFromJson(MapToJson(map), "empty.json")), MapToJson(map));
}

TEST(NavMap, CopiesAreDeep) {
  const NavMap& original = Room().mapper.map;
  NavMap copy = original;
  const std::string json = MapToJson(original);
  copy.Insert({Synthetic({5.0, 3.5}, {5.0, 5.0})}, Scan(), Pose2());
  EXPECT_EQ(MapToJson(original), json);
  EXPECT_EQ(copy.segments().size(), original.segments().size() + 1);
}

}  // namespace
}  // namespace navmap
