// Tests of the map's visible regions: scan polygons, their simplification, free space.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "map_state.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/sim/simulator.hpp"
#include "support/map_fixtures.hpp"
#include "visibility.hpp"

namespace navmap {
namespace {

using test::NearestWall;
using test::Room;
using test::RoomMap;

// ---- polygons ----

TEST(MapVisibility, SimplifyRingDropsPointsWithinTheToleranceAndKeepsTheCorners) {
  // A 2 m square with extra points on its sides, one 1 cm off, one 10 cm off.
  const std::vector<Eigen::Vector2d> ring = {{0.0, 0.0}, {1.0, 0.01}, {2.0, 0.0}, {2.0, 1.0},
                                             {2.0, 2.0}, {1.0, 2.1},  {0.0, 2.0}, {0.0, 1.0}};
  const auto simple = map_detail::SimplifyRing(ring, 0.05);
  const std::vector<Eigen::Vector2d> expected = {
      {0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}, {1.0, 2.1}, {0.0, 2.0}};
  ASSERT_EQ(simple.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(simple[i], expected[i]) << i;
  EXPECT_EQ(map_detail::SimplifyRing(ring, 0.0).size(), ring.size() - 2);  // collinear ones go
  EXPECT_NEAR(map_detail::Area(simple), 4.1, 1e-12);
  std::vector<Eigen::Vector2d> clockwise(simple.rbegin(), simple.rend());
  EXPECT_NEAR(map_detail::Area(clockwise), 4.1, 1e-12);
}

TEST(MapVisibility, ScanPolygonStartsAtTheScannerAndStopsTwoSigmasShortOfTheHits) {
  Scan scan;
  scan.sensor.max_range_m = 30.0;
  scan.sensor.range_noise_m = 0.01;
  for (int i = 0; i < 3; ++i) {
    scan.ranges_m.push_back(2.0);
    scan.angles_rad.push_back(0.5 * i);
    scan.status.push_back(BeamStatus::kValid);
  }
  const auto poly = map_detail::ScanPolygon(scan, MapParams{});
  ASSERT_EQ(poly.size(), 4u);
  EXPECT_EQ(poly[0], Eigen::Vector2d(0.0, 0.0));
  for (std::size_t i = 1; i < poly.size(); ++i) {
    EXPECT_NEAR(poly[i].norm(), 2.0 - 2.0 * 0.01, 1e-12) << i;
    EXPECT_NEAR(std::atan2(poly[i].y(), poly[i].x()), 0.5 * static_cast<double>(i - 1), 1e-12);
  }
}

// ---- mapped worlds ----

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

// The index answers as the polygons do: a point is seen free exactly when a stored polygon holds
// it (even-odd, over all of them), at every point of a 0.23 m lattice over the room's polygons.
// The index keeps only a marker in a cell wholly inside one polygon, and the ids of the polygons
// whose boundary crosses the others.
TEST(MapVisibility, SeenFreeIsWhetherAStoredPolygonHoldsThePoint) {
  const NavMap& map = Room().mapper.map;
  const std::vector<VisibilityPolygon> polygons = map.VisibilityPolygons();
  ASSERT_GE(polygons.size(), 4u);
  Eigen::Vector2d lo = polygons[0].vertices[0], hi = lo;
  for (const auto& poly : polygons) {
    for (const auto& v : poly.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
  const auto holds = [](const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
    bool inside = false;
    for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
      if ((v[i].y() > p.y()) != (v[j].y() > p.y()) &&
          p.x() < (v[j].x() - v[i].x()) * (p.y() - v[i].y()) / (v[j].y() - v[i].y()) + v[i].x()) {
        inside = !inside;
      }
    }
    return inside;
  };
  const map_detail::MapState& state = detail::MapAccess::State(map);
  int points = 0, free = 0, wrong = 0;
  for (double x = lo.x() - 0.5; x <= hi.x() + 0.5; x += 0.23) {
    for (double y = lo.y() - 0.5; y <= hi.y() + 0.5; y += 0.23) {
      const Eigen::Vector2d p(x, y);
      const bool expected =
          std::any_of(polygons.begin(), polygons.end(),
                      [&](const VisibilityPolygon& q) { return holds(q.vertices, p); });
      ++points;
      free += expected ? 1 : 0;
      if (map_detail::SeenFree(state, p) != expected && ++wrong <= 5) {
        ADD_FAILURE() << p.transpose() << ": index says " << !expected;
      }
    }
  }
  EXPECT_EQ(wrong, 0) << "of " << points << " points";
  EXPECT_GT(free, points / 4) << points;
  EXPECT_LT(free, points);
}

}  // namespace
}  // namespace navmap
