// Tests of the navigation map (merge, polygons, visibility, queries) and its JSON / SVG files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "navmap/map/map_io.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/segmentation/iepf.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

using sim::kPi;

sim::SimSensorParams NoiseFree(sim::SimSensorParams p) {
  p.range_sigma_m = p.far_range_sigma_m = 0.0;
  return p;
}

/// Scans of `world` from `poses` (true poses), segmented by IEPF and inserted.
struct Mapper {
  explicit Mapper(sim::SimSensorParams sensor = sim::SickPls(), MapParams params = {})
      : simulator(sensor), map(params) {}

  InsertStats Insert(const sim::World& world, const Pose2& pose, std::uint64_t seed) {
    last = simulator.Simulate(world, pose, seed);
    segments = segmenter.Run(last.scan).segments;
    return map.Insert(segments, last.scan, pose);
  }
  void InsertAll(const sim::World& world, const std::vector<Pose2>& poses, std::uint64_t seed) {
    for (std::size_t i = 0; i < poses.size(); ++i) Insert(world, poses[i], seed + i);
  }

  sim::Simulator simulator;
  IepfSegmenter segmenter;
  NavMap map;
  sim::SimulatedScan last;
  std::vector<Segment> segments;
};

double WallDistance(const sim::Wall& w, const Eigen::Vector2d& p) {
  return sim::detail::PointSegmentDistance(p, w.start, w.end);
}
/// Distance of p from the nearest wall of the world.
double NearestWall(const sim::World& world, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const sim::Wall& w : world.walls()) best = std::min(best, WallDistance(w, p));
  return best;
}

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

/// The map of RoomWithBoxesWorld from 300 true poses (built once).
struct RoomMap {
  sim::World world = sim::RoomWithBoxesWorld();
  std::vector<Pose2> poses = sim::SampleFreePoses(world, 300, 7);
  std::vector<sim::SimulatedScan> scans;
  Mapper mapper;
  RoomMap() {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      mapper.Insert(world, poses[i], 100 + i);
      scans.push_back(mapper.last);
    }
  }
};
const RoomMap& Room() {
  static const RoomMap room;
  return room;
}

Segment Synthetic(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  Segment s;
  s.line = Line::Through(a, b);
  s.start = a;
  s.end = b;
  s.num_points = 20;
  s.first_beam = s.last_beam = 0;  // the scan has no beams: the map spreads points over it
  return s;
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

// ---- merging ----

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

TEST(NavMap, SegmentsThatBeamsPassThroughAreRemoved) {
  const sim::World world = sim::RoomWithBoxesWorld();
  Mapper m;
  m.Insert(world, Pose2(2.0, 4.5, 0.0), 1);
  const std::size_t real = m.map.segments().size();
  const InsertStats fake = m.map.Insert({Synthetic({5.0, 3.5}, {5.0, 5.0})}, Scan(), Pose2());
  ASSERT_EQ(fake.added, 1);
  int removed = 0;
  for (int i = 0; i < 4; ++i)
    removed +=
        m.Insert(world, Pose2(2.0 + 0.05 * i, 4.5, 0.05 * i), 10 + static_cast<std::uint64_t>(i))
            .removed;
  EXPECT_EQ(removed, 1);
  std::vector<int> near;
  m.map.SegmentsNear({5.0, 4.25}, 0.3, near);
  EXPECT_TRUE(near.empty());
  EXPECT_LE(m.map.segments().size(), real + 2);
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

TEST(NavMap, ClassifiesFreeBetweenSensorAndWallsOccupiedOnWallsUnknownElsewhere) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  int between = 0, free = 0, occupied = 0;
  for (std::size_t k = 0; k < room.scans.size(); k += 5) {
    const sim::SimulatedScan& s = room.scans[k];
    EXPECT_EQ(map.Classify(s.T_world_sensor.translation()), Occupancy::kFree);
    for (std::size_t i = 0; i < s.truth.size(); i += 10) {
      // Walls 20-23 are the small box down the corridor, seen too rarely to be mapped whole.
      if (s.truth[i].wall_id < 0 || s.truth[i].wall_id >= 20) continue;
      const Eigen::Vector2d hit = s.T_world_sensor * s.TruePoint(i);
      EXPECT_EQ(map.Classify(hit), Occupancy::kOccupied) << hit.transpose();
      for (const double f : {0.25, 0.5, 0.75}) {
        const Eigen::Vector2d p = s.T_world_sensor * (f * s.TruePoint(i));
        if (NearestWall(room.world, p) < 0.15) continue;  // too near a wall: occupied
        ++between;
        const Occupancy c = map.Classify(p);
        free += c == Occupancy::kFree ? 1 : 0;
        occupied += c == Occupancy::kOccupied ? 1 : 0;
      }
    }
  }
  // Visibility polygons are kept only for scans that add free space, so a sliver of a scan may
  // be left out (visibility_min_new_fraction); a spurious segment lives until contradicted.
  EXPECT_GT(between, 1000);
  EXPECT_GE(free, 0.99 * between) << free << " of " << between
                                  << " points between sensor and walls";
  EXPECT_LE(occupied, 0.005 * between) << occupied << " of " << between;
  const std::vector<Eigen::Vector2d> unknown = {{-1.0, 4.0}, {5.0, -1.0}, {15.0, 1.5},
                                                {15.0, 7.0}, {10.5, 1.5}, {25.0, 4.0},  // outside
                                                {2.5, 2.5},  {6.75, 6.0}, {3.0, 6.0}};  // in boxes
  for (const auto& p : unknown) EXPECT_EQ(map.Classify(p), Occupancy::kUnknown) << p.transpose();
}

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

// ---- files ----

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/navmap_map_test_" + name;
}

TEST(MapIo, JsonRoundTripGivesTheSameMap) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  const std::string path = TempPath("round_trip.json");
  SaveMap(map, path);
  NavMap loaded = LoadMap(path);
  EXPECT_EQ(MapToJson(loaded), MapToJson(map));
  ASSERT_EQ(loaded.segments().size(), map.segments().size());
  for (std::size_t i = 0; i < map.segments().size(); ++i) {
    const MapSegment &a = map.segments()[i], &b = loaded.segments()[i];
    EXPECT_EQ(a.segment.start, b.segment.start);
    EXPECT_EQ(a.segment.end, b.segment.end);
    EXPECT_EQ(a.segment.line.c(), b.segment.line.c());
    EXPECT_EQ(a.segment.covariance, b.segment.covariance);
    EXPECT_EQ(a.start_kind, b.start_kind);
    EXPECT_EQ(a.end_link, b.end_link);
    EXPECT_EQ(a.observations, b.observations);
  }
  EXPECT_EQ(loaded.num_points(), map.num_points());
  EXPECT_EQ(loaded.num_visibility_polygons(), map.num_visibility_polygons());
  EXPECT_EQ(loaded.Polygons(), map.Polygons());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-1.0, 21.0), uy(-1.0, 9.0);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    EXPECT_EQ(loaded.Classify(p), map.Classify(p));
    EXPECT_EQ(loaded.NearestPoint(p, 0.5), map.NearestPoint(p, 0.5));
  }
  // The refit state came back too: the same next scan changes both maps identically.
  NavMap original = map;
  const Pose2 pose(6.0, 2.0, 1.0);
  const sim::SimulatedScan s = room.mapper.simulator.Simulate(room.world, pose, 77);
  IepfSegmenter segmenter;
  const std::vector<Segment> segs = segmenter.Run(s.scan).segments;
  original.Insert(segs, s.scan, pose);
  loaded.Insert(segs, s.scan, pose);
  EXPECT_EQ(MapToJson(loaded), MapToJson(original));
  std::remove(path.c_str());
}

/// The map's JSON with the first occurrence of `from` replaced by `to`.
std::string Edited(const std::string& json, const std::string& from, const std::string& to) {
  const std::size_t at = json.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? json : json.substr(0, at) + to + json.substr(at + from.size());
}

void ExpectParseError(const std::string& json, const std::vector<std::string>& parts) {
  try {
    (void)MapFromJson(json, "map.json");
    ADD_FAILURE() << "no ParseError for " << parts.front();
  } catch (const ParseError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), "map.json");
    EXPECT_EQ(what.rfind("map.json:", 0), 0u) << what;
    for (const auto& part : parts) EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

TEST(MapIo, EveryParameterRoundTrips) {
  MapParams p;
  p.merge_angle_rad = 0.041;
  p.merge_angle_sigmas = 2.5;
  p.merge_max_angle_rad = 0.3;
  p.merge_offset_m = 0.07;
  p.merge_gap_m = 0.25;
  p.end_window_m = 0.18;
  p.corner_distance_m = 0.14;
  p.corner_min_angle_rad = 0.2;
  p.cell_size_m = 0.9;
  p.point_cell_m = 0.04;
  p.occupied_distance_m = 0.11;
  p.occlusion_jump_m = 0.35;
  p.no_return_free_m = 0.7;
  p.new_max_angle_sigma_rad = 0.08;
  p.see_through_margin_m = 0.16;
  p.contradiction_distance_m = 0.13;
  p.visibility_tolerance_m = 0.03;
  p.visibility_min_distance_m = 0.2;
  p.visibility_min_angle_rad = 0.15;
  p.visibility_min_new_fraction = 0.03;
  const MapParams q = MapFromJson(MapToJson(NavMap(p)), "params.json").params();
  const std::string json = MapToJson(NavMap(q));
  EXPECT_EQ(json, MapToJson(NavMap(p)));
  EXPECT_EQ(q.merge_angle_rad, p.merge_angle_rad);
  EXPECT_EQ(q.merge_angle_sigmas, p.merge_angle_sigmas);
  EXPECT_EQ(q.merge_max_angle_rad, p.merge_max_angle_rad);
  EXPECT_EQ(q.merge_offset_m, p.merge_offset_m);
  EXPECT_EQ(q.merge_gap_m, p.merge_gap_m);
  EXPECT_EQ(q.end_window_m, p.end_window_m);
  EXPECT_EQ(q.corner_distance_m, p.corner_distance_m);
  EXPECT_EQ(q.corner_min_angle_rad, p.corner_min_angle_rad);
  EXPECT_EQ(q.cell_size_m, p.cell_size_m);
  EXPECT_EQ(q.point_cell_m, p.point_cell_m);
  EXPECT_EQ(q.occupied_distance_m, p.occupied_distance_m);
  EXPECT_EQ(q.occlusion_jump_m, p.occlusion_jump_m);
  EXPECT_EQ(q.no_return_free_m, p.no_return_free_m);
  EXPECT_EQ(q.new_max_angle_sigma_rad, p.new_max_angle_sigma_rad);
  EXPECT_EQ(q.see_through_margin_m, p.see_through_margin_m);
  EXPECT_EQ(q.contradiction_distance_m, p.contradiction_distance_m);
  EXPECT_EQ(q.visibility_tolerance_m, p.visibility_tolerance_m);
  EXPECT_EQ(q.visibility_min_distance_m, p.visibility_min_distance_m);
  EXPECT_EQ(q.visibility_min_angle_rad, p.visibility_min_angle_rad);
  EXPECT_EQ(q.visibility_min_new_fraction, p.visibility_min_new_fraction);
  // A missing parameter is named.
  ExpectParseError(Edited(json, "\"cell_size_m\": 0.9, ", ""),
                   {"params: missing field \"cell_size_m\""});
}

TEST(MapIo, CorruptJsonThrowsParseErrorNamingTheField) {
  Mapper m;
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.0, 4.5, 0.0), 3);
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.5, 4.0, 0.5), 4);
  const std::string json = MapToJson(m.map);
  ASSERT_NO_THROW((void)MapFromJson(json, "map.json"));
  ExpectParseError(Edited(json, "\"version\": 1", "\"version\": 2"),
                   {"version: unsupported version 2 (expected 1)"});
  ExpectParseError(Edited(json, "\"format\": \"navmap-map\"", "\"format\": \"other\""),
                   {"format: expected \"navmap-map\""});
  ExpectParseError(Edited(json, "\"format\": \"navmap-map\"", "\"format\": 3"),
                   {"format: expected a string"});
  const std::size_t obs_at = json.find("\"observations\": ");
  const std::string no_observations =
      json.substr(0, obs_at) + json.substr(json.find(", ", obs_at) + 2);
  ExpectParseError(no_observations, {"segments[0]: missing field \"observations\""});
  ExpectParseError(Edited(json, "\"observations\": ", "\"observation\": "),
                   {"segments[0].observation: unknown field"});
  const std::size_t line_at = json.find("\"line\": [");
  const std::size_t comma = json.find(',', line_at);
  ExpectParseError(json.substr(0, comma) + "]" + json.substr(json.find(']', comma) + 1),
                   {"segments[0].line: expected an array of 3 elements"});
  ExpectParseError(Edited(json, "\"line\": [", "\"line\": [0.5, "),
                   {"segments[0].line: expected an array of 3 elements"});
  ExpectParseError(Edited(json, "\"num_points\": ", "\"num_points\": -"),
                   {"segments[0].num_points"});
  ExpectParseError(Edited(json, "\"start_kind\": \"", "\"start_kind\": \"x"),
                   {"segments[0].start_kind: invalid endpoint kind"});
  ExpectParseError(Edited(json, "\"version\": 1,", "\"version\": 1, \"extra\": true,"),
                   {"extra: unknown field"});
  ExpectParseError(Edited(json, "\"merge_gap_m\": 0.3", "\"merge_gap_m\": -0.3"),
                   {"params.merge_gap_m: must be >= 0 (is -0.3)"});
  ExpectParseError(Edited(json, "\"sxx\": ", "\"sxx\": -"), {"segments[0].fit.sxx: must be >= 0"});
  ExpectParseError(Edited(json, "\"points\": [\n    [", "\"points\": [\n    [1e9, "),
                   {"points[0]"});
  ExpectParseError(Edited(json, "\"visibility\": [",
                          "\"visibility\": [{\"pose\": [0, 0, 0], \"vertices\": [[0, 0]]}, "),
                   {"visibility[0].vertices: a polygon needs at least 3 vertices"});
  ExpectParseError(json.substr(0, json.size() / 2), {"map.json:"});
  ExpectParseError("{\"format\": \"navmap-map\", \"format\": 1}", {"duplicate key \"format\""});
}

TEST(MapIo, InconsistentOrMissingFilesThrowParseErrorWithTheFileName) {
  Mapper m;
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.0, 4.5, 0.0), 3);
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.5, 4.0, 0.5), 4);
  const std::string json = MapToJson(m.map);
  // A link that does not point back: segment n's end_link moved to another segment.
  const int count = static_cast<int>(m.map.segments().size());
  std::size_t at = 0;
  int n = -1, k = -1;
  while (k < 0 && (at = json.find("\"end_link\": ", at)) != std::string::npos) {
    at += std::string("\"end_link\": ").size();
    k = std::stoi(json.substr(at, 12));
    ++n;
  }
  ASSERT_GE(k, 0) << "no corner in the map";
  ASSERT_GE(count, 3);
  int other = (k + 1) % count;
  if (other == n) other = (k + 2) % count;
  const std::string relinked =
      json.substr(0, at) + std::to_string(other) + json.substr(json.find(',', at));
  ExpectParseError(relinked, {"segments[" + std::to_string(n) +
                              "].end_link: the linked segment's start_link does not point back"});
  // A file that does not exist, and the file name in errors.
  EXPECT_THROW((void)LoadMap(TempPath("missing.json")), ParseError);
  const std::string path = TempPath("corrupt.json");
  std::ofstream(path) << Edited(json, "\"version\": 1", "\"version\": 7");
  try {
    (void)LoadMap(path);
    ADD_FAILURE() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find(path + ":3: version: unsupported version 7"),
              std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

TEST(MapIo, SvgDrawsTheSegmentsTrajectoriesAndCaption) {
  const RoomMap& room = Room();
  std::vector<Pose2> odometry;
  for (const Pose2& p : room.poses) odometry.emplace_back(p.x() + 0.1, p.y(), p.theta());
  const std::string path = TempPath("map.svg");
  MapSvgOptions options;
  options.caption = "RoomWithBoxesWorld, 300 scans";
  SaveMapSvg(room.mapper.map, path, room.poses, odometry, options);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string svg = text.str();
  std::size_t lines = 0;
  for (std::size_t at = svg.find("stroke:#212121"); at != std::string::npos;
       at = svg.find("stroke:#212121", at + 1))
    ++lines;
  EXPECT_EQ(lines, room.mapper.map.segments().size());
  EXPECT_NE(svg.find("stroke:#1565c0"), std::string::npos);    // trajectory
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);  // odometry
  EXPECT_NE(svg.find("fill:#dcebf7"), std::string::npos);      // seen-free area
  EXPECT_NE(svg.find("RoomWithBoxesWorld, 300 scans"), std::string::npos);
  EXPECT_NE(svg.find(std::to_string(room.mapper.map.segments().size()) + " segments"),
            std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_THROW(SaveMapSvg(room.mapper.map, "/nonexistent-dir/map.svg"), Error);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace navmap
