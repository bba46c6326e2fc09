// The ready-made and random worlds of navmap/sim/world.hpp.
#include "navmap/sim/world.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/pose2.hpp"

namespace navmap::sim {

namespace detail {

namespace {

/// A rectangular room w x h with corners cut off at random (a convex polygon), room frame.
std::vector<Eigen::Vector2d> RandomRoomOutline(double w, double h, double chamfer_p,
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
std::vector<Eigen::Vector2d> RandomObstacle(const Eigen::Vector2d& centre, double size_m,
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

/// A regular polygon of `sides` vertices on a circle of `radius_m` around `centre`.
std::vector<Eigen::Vector2d> RegularPolygon(const Eigen::Vector2d& centre, double radius_m,
                                            int sides, double heading_rad) {
  std::vector<Eigen::Vector2d> poly;
  for (int k = 0; k < sides; ++k) {
    const double angle_rad = heading_rad + 2.0 * kPi * k / sides;
    poly.push_back(centre + radius_m * Eigen::Vector2d(std::cos(angle_rad), std::sin(angle_rad)));
  }
  return poly;
}

}  // namespace

double PolygonDistance(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    best = std::min(best, PointSegmentDistance(p, poly[j], poly[i]));
  }
  return best;
}

}  // namespace detail

std::vector<Pose2> SampleFreePoses(const World& world, int count, std::uint64_t seed,
                                   double clearance_m) {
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

World RoomWithBoxesWorld() {
  World world;
  world.AddRoom({{0, 0}, {10, 0}, {10, 3}, {20, 3}, {20, 5}, {10, 5}, {10, 8}, {0, 8}});
  world.AddBox({2.0, 2.0}, {3.0, 3.0});
  world.AddBox({6.0, 5.5}, {7.5, 6.5});
  world.AddBox(Pose2(3.0, 6.0, kPi / 6.0), 1.2, 0.6);
  world.AddBox({15.0, 4.2}, {15.4, 4.6});
  return world;
}

World LShapedOfficeWorld() {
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

World LongCorridorWorld() {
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

std::vector<Violation> RandomWorldParams::Validate() const {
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

World RandomWorld(const RandomWorldParams& params, std::uint64_t seed) {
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

std::vector<Violation> OutdoorWorldParams::Validate() const {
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

World OutdoorWorld(const OutdoorWorldParams& params, std::uint64_t seed) {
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
