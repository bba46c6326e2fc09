#pragma once
/// @file
/// A polygonal 2D world for the scan simulator: a list of wall segments, each with an id, built
/// from rooms (closed polygons whose inside is free), obstacles (closed polygons whose inside is
/// solid: boxes, pillars) and open polylines (partitions); open areas are free ground without
/// walls (outdoors). Also a few ready-made worlds for tests and seeded random indoor and outdoor
/// generators. All coordinates are in the world frame, in metres.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/pose2.hpp"

namespace navmap::sim {

namespace detail {
/// A value printed for a Violation (shortest round-trip-ish form).
inline std::string ToText(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// Distance of p from the segment [a, b].
inline double PointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                   const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

/// Even-odd test: is p strictly inside the closed polygon (vertices in order, not repeated)?
inline bool InsidePolygon(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}
}  // namespace detail

/// One straight wall: the segment from `start` to `end` in the world frame.
struct Wall {
  int id = -1;                                      ///< index in World::walls()
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< [m], world frame
  Eigen::Vector2d end = Eigen::Vector2d::Zero();    ///< [m], world frame
  int shape = -1;  ///< which room, obstacle or polyline it belongs to (order of addition)

  [[nodiscard]] double length() const { return (end - start).norm(); }
};

/// Walls plus the knowledge of which side is free, so poses can be sampled in free space.
/// Invariant: walls()[i].id == i.
class World {
 public:
  /// Adds one wall (start != end) and returns its id.
  int AddWall(const Eigen::Vector2d& start, const Eigen::Vector2d& end) {
    walls_.push_back({static_cast<int>(walls_.size()), start, end, num_shapes_});
    return walls_.back().id;
  }
  /// A closed polygon (>= 3 vertices, last != first) whose inside is free space.
  void AddRoom(const std::vector<Eigen::Vector2d>& vertices) {
    rooms_.push_back(vertices);
    AddChain(vertices, /*closed=*/true);
  }
  /// A closed polygon (>= 3 vertices) whose inside is solid: a box, a pillar.
  void AddObstacle(const std::vector<Eigen::Vector2d>& vertices) {
    obstacles_.push_back(vertices);
    AddChain(vertices, /*closed=*/true);
  }
  /// An axis-aligned box obstacle with corners `min` and `max`.
  void AddBox(const Eigen::Vector2d& min, const Eigen::Vector2d& max) {
    AddObstacle({min, {max.x(), min.y()}, max, {min.x(), max.y()}});
  }
  /// A box obstacle of size (length_m, width_m) centred at `T_world_box`, turned by its heading.
  void AddBox(const Pose2& T_world_box, double length_m, double width_m) {
    const double hx = 0.5 * length_m, hy = 0.5 * width_m;
    AddObstacle({T_world_box * Eigen::Vector2d(-hx, -hy), T_world_box * Eigen::Vector2d(hx, -hy),
                 T_world_box * Eigen::Vector2d(hx, hy), T_world_box * Eigen::Vector2d(-hx, hy)});
  }
  /// An open chain of walls (>= 2 vertices): a partition of zero thickness, solid on both sides.
  void AddPolyline(const std::vector<Eigen::Vector2d>& vertices) {
    AddChain(vertices, /*closed=*/false);
  }
  /// A closed polygon (>= 3 vertices) of free ground without walls around it (outdoors): poses
  /// are sampled in it, and beams leave it unless something stands in their way.
  void AddOpenArea(const std::vector<Eigen::Vector2d>& vertices) {
    open_areas_.push_back(vertices);
    ++num_shapes_;
  }

  [[nodiscard]] const std::vector<Wall>& walls() const { return walls_; }
  [[nodiscard]] const std::vector<std::vector<Eigen::Vector2d>>& rooms() const { return rooms_; }
  [[nodiscard]] const std::vector<std::vector<Eigen::Vector2d>>& obstacles() const {
    return obstacles_;
  }
  [[nodiscard]] const std::vector<std::vector<Eigen::Vector2d>>& open_areas() const {
    return open_areas_;
  }

  /// True when p is inside some room or open area, outside every obstacle and at least
  /// `clearance_m` from every wall.
  [[nodiscard]] bool IsFree(const Eigen::Vector2d& p, double clearance_m) const {
    const auto inside = [&p](const auto& poly) { return detail::InsidePolygon(p, poly); };
    if (std::none_of(rooms_.begin(), rooms_.end(), inside) &&
        std::none_of(open_areas_.begin(), open_areas_.end(), inside)) {
      return false;
    }
    if (std::any_of(obstacles_.begin(), obstacles_.end(), inside)) return false;
    return std::all_of(walls_.begin(), walls_.end(), [&](const Wall& w) {
      return detail::PointSegmentDistance(p, w.start, w.end) >= clearance_m;
    });
  }

  /// Lower and upper corner of the bounding box of the rooms and open areas (zero if there are
  /// none).
  [[nodiscard]] std::pair<Eigen::Vector2d, Eigen::Vector2d> RoomBounds() const {
    const auto& first = rooms_.empty() ? open_areas_ : rooms_;
    if (first.empty()) return {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    Eigen::Vector2d lo = first[0][0], hi = first[0][0];
    for (const auto* polys : {&rooms_, &open_areas_}) {
      for (const auto& poly : *polys) {
        for (const auto& v : poly) {
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
      }
    }
    return {lo, hi};
  }

 private:
  void AddChain(const std::vector<Eigen::Vector2d>& v, bool closed) {
    for (std::size_t i = 0; i + 1 < v.size(); ++i) AddWall(v[i], v[i + 1]);
    if (closed && v.size() >= 3) AddWall(v.back(), v.front());
    ++num_shapes_;
  }

  std::vector<Wall> walls_;
  std::vector<std::vector<Eigen::Vector2d>> rooms_;
  std::vector<std::vector<Eigen::Vector2d>> obstacles_;
  std::vector<std::vector<Eigen::Vector2d>> open_areas_;
  int num_shapes_ = 0;
};

/// Up to `count` poses drawn uniformly in the free space of the rooms and open areas
/// (World::IsFree with `clearance_m`), with uniform headings; reproducible for a given seed.
/// Fewer poses come back only if 1000 * count draws were not enough (a world with almost no
/// free space).
std::vector<Pose2> SampleFreePoses(const World& world, int count, std::uint64_t seed,
                                   double clearance_m = 0.3);

/// A 10 m x 8 m room (corner at the origin) with a 2 m wide, 10 m long corridor leaving its
/// east wall (x = 10, y in [3, 5]), three boxes (one turned by 30 deg) and a square pillar.
World RoomWithBoxesWorld();

/// An L-shaped office: a 16 m x 6 m wing along x and a 6 m x 8 m wing along y joined at the
/// origin corner; 0.4 m square pillars on a grid, an octagonal pillar and a 3 m partition.
World LShapedOfficeWorld();

/// A 40 m x 2.4 m corridor along x with 1 m wide, 0.3 m deep door recesses: on the south wall
/// at x = 5, 13, 21, 29, on the north wall at x = 9, 17, 25, 33. The wall pieces between the
/// recesses are collinear but distinct walls.
World LongCorridorWorld();

/// Parameters of RandomWorld.
struct RandomWorldParams {
  double min_room_size_m = 6.0;    ///< smallest room side [m], > 2
  double max_room_size_m = 16.0;   ///< largest room side [m], >= min_room_size_m
  int min_obstacles = 2;           ///< fewest obstacles, >= 0
  int max_obstacles = 8;           ///< most obstacles, >= min_obstacles
  double min_obstacle_size_m = 0.3;  ///< smallest obstacle diameter [m], > 0
  double max_obstacle_size_m = 1.6;  ///< largest obstacle diameter [m], >= min_obstacle_size_m
  double gap_m = 0.8;  ///< least free gap between obstacles and walls [m], >= 0
  double chamfer_probability = 0.5;  ///< chance that a room corner is cut off, in [0, 1]

  /// Every broken rule (field, value, rule); empty when the parameters are valid.
  [[nodiscard]] std::vector<Violation> Validate() const;
};

/// A random room: a rectangle with randomly cut corners (non-axis-aligned walls), turned by a
/// random heading about the origin, holding random convex obstacles (turned boxes, triangles to
/// heptagons) that keep `gap_m` from the walls and from each other. Reproducible for a seed.
/// Throws InvalidArgument for invalid params.
World RandomWorld(const RandomWorldParams& params, std::uint64_t seed);

/// Parameters of OutdoorWorld. Distances are from the world origin, the centre of the area in
/// which the scanner stands.
struct OutdoorWorldParams {
  double pose_area_size_m = 10.0;  ///< side of the open square where poses are sampled [m], > 0
  int min_buildings = 3;           ///< fewest buildings, >= 0
  int max_buildings = 6;           ///< most buildings, >= min_buildings
  double min_building_distance_m = 25.0;  ///< least distance of a building's nearest point [m],
                                          ///< > half the pose area's diagonal
  double max_building_distance_m = 45.0;  ///< most distance of it [m], >= min_building_distance_m
  double min_building_size_m = 8.0;   ///< shortest side of a building [m], > 0
  double max_building_size_m = 25.0;  ///< longest side [m], >= min_building_size_m
  int num_trees = 25;                 ///< trunks wanted (octagons), >= 0
  double min_trunk_radius_m = 0.15;   ///< [m], > 0
  double max_trunk_radius_m = 0.4;    ///< [m], >= min_trunk_radius_m
  int num_poles = 10;                 ///< poles wanted (squares), >= 0
  double pole_size_m = 0.1;           ///< side of a pole [m], > 0
  double clutter_radius_m = 40.0;     ///< trees and poles stand within this distance [m], > 0
  double gap_m = 1.0;  ///< least free gap between objects, and from the pose area [m], >= 0

  /// Every broken rule (field, value, rule); empty when the parameters are valid.
  [[nodiscard]] std::vector<Violation> Validate() const;
};

namespace detail {
/// Distance of p from the closed polygon's boundary.
double PolygonDistance(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly);
}  // namespace detail

/// A sparse outdoor scene: an open square of free ground (the pose area, no walls) around the
/// origin; rectangular buildings, each turned at random, whose nearest point lies
/// min_building_distance_m to max_building_distance_m away; tree trunks (octagons) and poles
/// (squares) scattered outside the pose area within clutter_radius_m. Objects keep gap_m from
/// each other (bounding circles). Beyond them there is nothing: most beams get no echo.
/// Reproducible for a seed. Throws InvalidArgument for invalid params.
World OutdoorWorld(const OutdoorWorldParams& params, std::uint64_t seed);

}  // namespace navmap::sim
