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
#include "navmap/geometry/pose2.hpp"

namespace navmap::sim {

inline constexpr double kPi = 3.14159265358979323846;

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
inline std::vector<Pose2> SampleFreePoses(const World& world, int count, std::uint64_t seed,
                                          double clearance_m = 0.3) {
  std::vector<Pose2> poses;
  const auto [lo, hi] = world.RoomBounds();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uh(-kPi, kPi);
  for (long draws = 0; static_cast<int>(poses.size()) < count && draws < 1000L * count; ++draws) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    const double heading_rad = uh(rng);
    if (world.IsFree(p, clearance_m)) poses.emplace_back(p.x(), p.y(), heading_rad);
  }
  return poses;
}

/// A 10 m x 8 m room (corner at the origin) with a 2 m wide, 10 m long corridor leaving its
/// east wall (x = 10, y in [3, 5]), three boxes (one turned by 30 deg) and a square pillar.
inline World RoomWithBoxesWorld() {
  World world;
  world.AddRoom({{0, 0}, {10, 0}, {10, 3}, {20, 3}, {20, 5}, {10, 5}, {10, 8}, {0, 8}});
  world.AddBox({2.0, 2.0}, {3.0, 3.0});
  world.AddBox({6.0, 5.5}, {7.5, 6.5});
  world.AddBox(Pose2(3.0, 6.0, kPi / 6.0), 1.2, 0.6);
  world.AddBox({15.0, 4.2}, {15.4, 4.6});
  return world;
}

/// An L-shaped office: a 16 m x 6 m wing along x and a 6 m x 8 m wing along y joined at the
/// origin corner; 0.4 m square pillars on a grid, an octagonal pillar and a 3 m partition.
inline World LShapedOfficeWorld() {
  World world;
  world.AddRoom({{0, 0}, {16, 0}, {16, 6}, {6, 6}, {6, 14}, {0, 14}});
  for (const double x : {4.0, 8.0, 12.0}) world.AddBox({x - 0.2, 2.8}, {x + 0.2, 3.2});
  for (const double y : {8.0, 11.0}) world.AddBox({2.8, y - 0.2}, {3.2, y + 0.2});
  std::vector<Eigen::Vector2d> octagon;
  for (int k = 0; k < 8; ++k) {
    const double angle_rad = kPi / 8.0 + k * kPi / 4.0;
    octagon.emplace_back(14.0 + 0.35 * std::cos(angle_rad), 4.5 + 0.35 * std::sin(angle_rad));
  }
  world.AddObstacle(octagon);
  world.AddPolyline({{10.0, 6.0}, {10.0, 4.5}, {11.5, 4.5}});
  return world;
}

/// A 40 m x 2.4 m corridor along x with 1 m wide, 0.3 m deep door recesses: on the south wall
/// at x = 5, 13, 21, 29, on the north wall at x = 9, 17, 25, 33. The wall pieces between the
/// recesses are collinear but distinct walls.
inline World LongCorridorWorld() {
  std::vector<Eigen::Vector2d> outline{{0.0, 0.0}};
  for (const double x : {5.0, 13.0, 21.0, 29.0}) {
    outline.insert(outline.end(), {{x, 0.0}, {x, -0.3}, {x + 1.0, -0.3}, {x + 1.0, 0.0}});
  }
  outline.insert(outline.end(), {{40.0, 0.0}, {40.0, 2.4}});
  for (const double x : {33.0, 25.0, 17.0, 9.0}) {
    outline.insert(outline.end(), {{x + 1.0, 2.4}, {x + 1.0, 2.7}, {x, 2.7}, {x, 2.4}});
  }
  outline.emplace_back(0.0, 2.4);
  World world;
  world.AddRoom(outline);
  return world;
}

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

  [[nodiscard]] std::vector<Violation> Validate() const {
    std::vector<Violation> out;
    const auto check = [&out](bool ok, const char* field, double value, const char* rule) {
      if (ok) return;
      out.push_back({"RandomWorldParams." + std::string(field), detail::ToText(value), rule});
    };
    check(min_room_size_m > 2.0, "min_room_size_m", min_room_size_m, "must be > 2");
    check(max_room_size_m >= min_room_size_m, "max_room_size_m", max_room_size_m,
          "must be >= min_room_size_m");
    check(min_obstacles >= 0, "min_obstacles", min_obstacles, "must be >= 0");
    check(max_obstacles >= min_obstacles, "max_obstacles", max_obstacles,
          "must be >= min_obstacles");
    check(min_obstacle_size_m > 0.0, "min_obstacle_size_m", min_obstacle_size_m, "must be > 0");
    check(max_obstacle_size_m >= min_obstacle_size_m, "max_obstacle_size_m", max_obstacle_size_m,
          "must be >= min_obstacle_size_m");
    check(gap_m >= 0.0, "gap_m", gap_m, "must be >= 0");
    check(chamfer_probability >= 0.0 && chamfer_probability <= 1.0, "chamfer_probability",
          chamfer_probability, "must be in [0, 1]");
    return out;
  }
};

namespace detail {
/// A rectangular room w x h with corners cut off at random (a convex polygon), room frame.
inline std::vector<Eigen::Vector2d> RandomRoomOutline(double w, double h, double chamfer_p,
                                                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const Eigen::Vector2d corners[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  std::vector<Eigen::Vector2d> outline;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d& c = corners[k];
    if (u01(rng) >= chamfer_p) {
      outline.push_back(c);
      continue;
    }
    const double cut_m = (0.1 + 0.2 * u01(rng)) * std::min(w, h);
    const Eigen::Vector2d to_prev = (corners[(k + 3) % 4] - c).normalized();
    const Eigen::Vector2d to_next = (corners[(k + 1) % 4] - c).normalized();
    outline.insert(outline.end(), {c + cut_m * to_prev, c + cut_m * to_next});
  }
  return outline;
}

/// A random convex obstacle of diameter `size_m` around `centre`: a turned box or a polygon of
/// 3 to 7 vertices on a circle.
inline std::vector<Eigen::Vector2d> RandomObstacle(const Eigen::Vector2d& centre, double size_m,
                                                   std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double heading_rad = 2.0 * kPi * u01(rng);
  const int num_vertices = u01(rng) < 0.5 ? 4 : 3 + static_cast<int>(5.0 * u01(rng));
  std::vector<Eigen::Vector2d> poly;
  for (int k = 0; k < num_vertices; ++k) {
    const double jitter = num_vertices == 4 ? 0.0 : 0.3 * (u01(rng) - 0.5);
    const double angle_rad = heading_rad + (k + jitter) * 2.0 * kPi / num_vertices;
    poly.push_back(centre + 0.5 * size_m * Eigen::Vector2d(std::cos(angle_rad),
                                                           std::sin(angle_rad)));
  }
  return poly;
}
}  // namespace detail

/// A random room: a rectangle with randomly cut corners (non-axis-aligned walls), turned by a
/// random heading about the origin, holding random convex obstacles (turned boxes, triangles to
/// heptagons) that keep `gap_m` from the walls and from each other. Reproducible for a seed.
/// Throws InvalidArgument for invalid params.
inline World RandomWorld(const RandomWorldParams& params, std::uint64_t seed) {
  ThrowIfInvalid(params.Validate());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  const double w = uniform(params.min_room_size_m, params.max_room_size_m);
  const double h = uniform(params.min_room_size_m, params.max_room_size_m);
  const Pose2 T_world_room(0.0, 0.0, uniform(-kPi, kPi));
  World room_frame;  // built in the room frame first, to test placements
  room_frame.AddRoom(detail::RandomRoomOutline(w, h, params.chamfer_probability, rng));
  const int wanted = params.min_obstacles +
                     static_cast<int>(u01(rng) * (params.max_obstacles - params.min_obstacles + 1));
  std::vector<std::pair<Eigen::Vector2d, double>> placed;  // centre, radius
  for (int attempt = 0; static_cast<int>(placed.size()) < wanted && attempt < 200; ++attempt) {
    const double size_m = uniform(params.min_obstacle_size_m, params.max_obstacle_size_m);
    const Eigen::Vector2d centre(uniform(0.0, w), uniform(0.0, h));
    const double radius_m = 0.5 * size_m;
    if (!room_frame.IsFree(centre, radius_m + params.gap_m)) continue;
    const bool clear = std::all_of(placed.begin(), placed.end(), [&](const auto& other) {
      return (other.first - centre).norm() >= other.second + radius_m + params.gap_m;
    });
    if (!clear) continue;
    placed.emplace_back(centre, radius_m);
    room_frame.AddObstacle(detail::RandomObstacle(centre, size_m, rng));
  }
  World world;
  const auto to_world = [&T_world_room](std::vector<Eigen::Vector2d> poly) {
    for (auto& v : poly) v = T_world_room * v;
    return poly;
  };
  for (const auto& room : room_frame.rooms()) world.AddRoom(to_world(room));
  for (const auto& obstacle : room_frame.obstacles()) world.AddObstacle(to_world(obstacle));
  return world;
}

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

  [[nodiscard]] std::vector<Violation> Validate() const {
    std::vector<Violation> out;
    const auto check = [&out](bool ok, const char* field, double value, const char* rule) {
      if (ok) return;
      out.push_back({"OutdoorWorldParams." + std::string(field), detail::ToText(value), rule});
    };
    check(pose_area_size_m > 0.0, "pose_area_size_m", pose_area_size_m, "must be > 0");
    check(min_buildings >= 0, "min_buildings", min_buildings, "must be >= 0");
    check(max_buildings >= min_buildings, "max_buildings", max_buildings,
          "must be >= min_buildings");
    check(min_building_distance_m > pose_area_size_m / std::sqrt(2.0),
          "min_building_distance_m", min_building_distance_m,
          "must be > half the diagonal of the pose area");
    check(max_building_distance_m >= min_building_distance_m, "max_building_distance_m",
          max_building_distance_m, "must be >= min_building_distance_m");
    check(min_building_size_m > 0.0, "min_building_size_m", min_building_size_m, "must be > 0");
    check(max_building_size_m >= min_building_size_m, "max_building_size_m",
          max_building_size_m, "must be >= min_building_size_m");
    check(num_trees >= 0, "num_trees", num_trees, "must be >= 0");
    check(min_trunk_radius_m > 0.0, "min_trunk_radius_m", min_trunk_radius_m, "must be > 0");
    check(max_trunk_radius_m >= min_trunk_radius_m, "max_trunk_radius_m", max_trunk_radius_m,
          "must be >= min_trunk_radius_m");
    check(num_poles >= 0, "num_poles", num_poles, "must be >= 0");
    check(pole_size_m > 0.0, "pole_size_m", pole_size_m, "must be > 0");
    check(clutter_radius_m > 0.0, "clutter_radius_m", clutter_radius_m, "must be > 0");
    check(gap_m >= 0.0, "gap_m", gap_m, "must be >= 0");
    return out;
  }
};

namespace detail {
/// A regular polygon of `sides` vertices on a circle of `radius_m` around `centre`.
inline std::vector<Eigen::Vector2d> RegularPolygon(const Eigen::Vector2d& centre, double radius_m,
                                                   int sides, double heading_rad) {
  std::vector<Eigen::Vector2d> poly;
  for (int k = 0; k < sides; ++k) {
    const double angle_rad = heading_rad + 2.0 * kPi * k / sides;
    poly.push_back(centre + radius_m * Eigen::Vector2d(std::cos(angle_rad), std::sin(angle_rad)));
  }
  return poly;
}

/// Distance of p from the closed polygon's boundary.
inline double PolygonDistance(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    best = std::min(best, PointSegmentDistance(p, poly[j], poly[i]));
  }
  return best;
}
}  // namespace detail

/// A sparse outdoor scene: an open square of free ground (the pose area, no walls) around the
/// origin; rectangular buildings, each turned at random, whose nearest point lies
/// min_building_distance_m to max_building_distance_m away; tree trunks (octagons) and poles
/// (squares) scattered outside the pose area within clutter_radius_m. Objects keep gap_m from
/// each other (bounding circles). Beyond them there is nothing: most beams get no echo.
/// Reproducible for a seed. Throws InvalidArgument for invalid params.
inline World OutdoorWorld(const OutdoorWorldParams& params, std::uint64_t seed) {
  ThrowIfInvalid(params.Validate());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  const double h = 0.5 * params.pose_area_size_m;
  World world;
  world.AddOpenArea({{-h, -h}, {h, -h}, {h, h}, {-h, h}});
  std::vector<std::pair<Eigen::Vector2d, double>> placed;  // bounding circles
  const auto clear = [&](const Eigen::Vector2d& c, double radius_m) {
    return std::all_of(placed.begin(), placed.end(), [&](const auto& other) {
      return (other.first - c).norm() >= other.second + radius_m + params.gap_m;
    });
  };
  const int spread = params.max_buildings - params.min_buildings + 1;
  const int buildings = params.min_buildings + static_cast<int>(u01(rng) * spread);
  for (int attempt = 0, built = 0; built < buildings && attempt < 200; ++attempt) {
    const double w = uniform(params.min_building_size_m, params.max_building_size_m);
    const double d = uniform(params.min_building_size_m, params.max_building_size_m);
    const double bearing_rad = uniform(-kPi, kPi);
    const double near_m = uniform(params.min_building_distance_m, params.max_building_distance_m);
    const Eigen::Vector2d c = (near_m + 0.5 * d) * Eigen::Vector2d(std::cos(bearing_rad),
                                                                   std::sin(bearing_rad));
    const double heading_rad = bearing_rad + uniform(-0.5, 0.5);  // within 29 deg of facing
    const Pose2 T_world_building(c.x(), c.y(), heading_rad);
    const double hx = 0.5 * d, hy = 0.5 * w;
    const std::vector<Eigen::Vector2d> box = {
        T_world_building * Eigen::Vector2d(-hx, -hy), T_world_building * Eigen::Vector2d(hx, -hy),
        T_world_building * Eigen::Vector2d(hx, hy), T_world_building * Eigen::Vector2d(-hx, hy)};
    const double nearest_m = detail::PolygonDistance(Eigen::Vector2d::Zero(), box);
    const double radius_m = std::hypot(hx, hy);
    if (nearest_m < params.min_building_distance_m ||
        nearest_m > params.max_building_distance_m || !clear(c, radius_m)) {
      continue;
    }
    placed.emplace_back(c, radius_m);
    world.AddObstacle(box);
    ++built;
  }
  // Trunks and poles: outside the pose area (and gap_m from it), within the clutter radius.
  const auto scatter = [&](int count, const auto& radius, int sides) {
    for (int attempt = 0, done = 0; done < count && attempt < 100 * count; ++attempt) {
      const double r_m = radius();
      const double x = uniform(-params.clutter_radius_m, params.clutter_radius_m);
      const double y = uniform(-params.clutter_radius_m, params.clutter_radius_m);
      const Eigen::Vector2d c(x, y);
      if (c.norm() > params.clutter_radius_m) continue;
      if (c.cwiseAbs().maxCoeff() < h + params.gap_m + r_m || !clear(c, r_m)) continue;
      placed.emplace_back(c, r_m);
      const double heading_rad = uniform(0.0, 2.0 * kPi / sides);
      world.AddObstacle(detail::RegularPolygon(c, r_m, sides, heading_rad));
      ++done;
    }
  };
  scatter(params.num_trees,
          [&] { return uniform(params.min_trunk_radius_m, params.max_trunk_radius_m); }, 8);
  scatter(params.num_poles, [&] { return params.pole_size_m / std::sqrt(2.0); }, 4);
  return world;
}

}  // namespace navmap::sim
