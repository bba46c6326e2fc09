// Visible regions (visibility.hpp): the scan's polygon, its simplification, the stored
// polygons' grid index and the test whether a scan adds free space.
#include "visibility.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "observation.hpp"

namespace navmap::map_detail {

namespace {

/// Free range along beam i, at most limits::kMaxRangeM (so is the polygon's extent).
double FreeRange(const Scan& scan, std::size_t i, const MapParams& p) {
  if (BeamValid(scan, i)) return std::max(0.0, scan.ranges_m[i] - 2.0 * SensorRangeNoise(scan));
  if (StatusOf(scan, i) == BeamStatus::kBelowMin) return 0.0;
  return std::min(p.no_return_free_m, limits::kMaxRangeM);
}

double DistanceToChord(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len = d.norm();
  if (len < 1e-12) return (p - a).norm();
  return std::abs(d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x())) / len;
}

/// Even-odd test against a stored polygon.
bool Inside(const StoredPolygon& poly, const Eigen::Vector2d& p) {
  if (p.x() < poly.lo[0] || p.y() < poly.lo[1] || p.x() > poly.hi[0] || p.y() > poly.hi[1]) {
    return false;
  }
  bool inside = false;
  const auto& v = poly.vertices;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    const double xi = v[i][0], yi = v[i][1], xj = v[j][0], yj = v[j][1];
    if ((yi > p.y()) != (yj > p.y()) && p.x() < (xj - xi) * (p.y() - yi) / (yj - yi) + xi) {
      inside = !inside;
    }
  }
  return inside;
}

/// In the polygon index, marks a cell that lies wholly inside some stored polygon.
constexpr int kInteriorCell = -1;

/// Whether a cell of the polygon index (its ids, or null) lies wholly inside a stored polygon.
bool InteriorCell(const std::vector<int>* ids) {
  return ids != nullptr && std::find(ids->begin(), ids->end(), kInteriorCell) != ids->end();
}

/// A stored polygon from map-frame vertices.
StoredPolygon Compact(const std::vector<Eigen::Vector2d>& poly, const Pose2& T_map_sensor) {
  StoredPolygon out;
  out.pose = {static_cast<float>(T_map_sensor.x()), static_cast<float>(T_map_sensor.y()),
              static_cast<float>(T_map_sensor.theta())};
  out.vertices.reserve(poly.size());
  for (const auto& v : poly)
    out.vertices.push_back({static_cast<float>(v.x()), static_cast<float>(v.y())});
  out.lo = out.hi = out.vertices.front();
  for (const auto& v : out.vertices) {
    out.lo = {std::min(out.lo[0], v[0]), std::min(out.lo[1], v[1])};
    out.hi = {std::max(out.hi[0], v[0]), std::max(out.hi[1], v[1])};
  }
  return out;
}

/// True when a stored polygon was taken near T_map_sensor (within the distance and angle gates).
bool NearStoredPose(const MapState& map, const Pose2& T_map_sensor) {
  const double reach = map.params.visibility_min_distance_m;
  const Eigen::Vector2d at = T_map_sensor.translation();
  const double cell = map.params.cell_size_m;
  bool near = false;
  map.polygon_pose_index.ForEachInBox(
      CellOf(at - Eigen::Vector2d::Constant(reach), cell),
      CellOf(at + Eigen::Vector2d::Constant(reach), cell), [&](const std::vector<int>& ids) {
        near = near || std::any_of(ids.begin(), ids.end(), [&](int id) {
                 const auto& pose = map.polygons[static_cast<std::size_t>(id)].pose;
                 const double d = std::hypot(at.x() - pose[0], at.y() - pose[1]);
                 const double turn = std::abs(WrapAngle(T_map_sensor.theta() - pose[2]));
                 return d < reach && turn < map.params.visibility_min_angle_rad;
               });
      });
  return near;
}

/// Whether at least `min_fraction` of the sample points of the scan's free area (at 20, 55 and
/// 90 % of the free range of every fourth beam) are not yet covered by a stored polygon. Stops
/// as soon as the answer is known.
bool EnoughNewFreeSpace(const MapState& map, const Scan& scan, const Pose2& T_map_sensor,
                        double min_fraction) {
  constexpr double kFractions[] = {0.2, 0.55, 0.9};
  constexpr std::size_t kStride = 4;
  const std::size_t n = std::min(scan.ranges_m.size(), scan.angles_rad.size());
  long total = 0;
  for (std::size_t i = 0; i < n; i += kStride) {
    const double r = FreeRange(scan, i, map.params);
    if (r > 0.0 && std::isfinite(r) && std::isfinite(scan.angles_rad[i])) total += 3;
  }
  if (total == 0) return false;
  const long needed =
      std::max(1L, static_cast<long>(std::ceil(min_fraction * static_cast<double>(total))));
  long uncovered = 0, seen = 0;
  for (std::size_t i = 0; i < n; i += kStride) {
    const double r = FreeRange(scan, i, map.params), a = scan.angles_rad[i];
    if (!(r > 0.0) || !std::isfinite(r) || !std::isfinite(a)) continue;
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    for (const double f : kFractions) {
      ++seen;
      if (!SeenFree(map, T_map_sensor * Eigen::Vector2d(f * r * dir))) ++uncovered;
      if (uncovered >= needed) return true;
      if (uncovered + (total - seen) < needed) return false;
    }
  }
  return false;
}

}  // namespace

std::vector<Eigen::Vector2d> ScanPolygon(const Scan& scan, const MapParams& p) {
  const std::size_t n = std::min(scan.ranges_m.size(), scan.angles_rad.size());
  std::vector<Eigen::Vector2d> poly;
  if (n < 2) return poly;
  if (!FullCircle(scan)) poly.emplace_back(0.0, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = FreeRange(scan, i, p), a = scan.angles_rad[i];
    if (std::isfinite(r) && std::isfinite(a)) poly.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return poly;
}

std::vector<Eigen::Vector2d> SimplifyRing(const std::vector<Eigen::Vector2d>& ring, double tol_m) {
  const std::size_t n = ring.size();
  if (n < 4) return ring;
  std::vector<bool> keep(n + 1, false);
  keep[0] = keep[n] = true;
  const auto at = [&](std::size_t i) -> const Eigen::Vector2d& { return ring[i % n]; };
  std::vector<std::pair<std::size_t, std::size_t>> stack{{0, n}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    double worst = -1.0;
    std::size_t k_worst = i;
    for (std::size_t k = i + 1; k < j; ++k) {
      const double d = DistanceToChord(at(k), at(i), at(j));
      if (d > worst) {
        worst = d;
        k_worst = k;
      }
    }
    if (worst > tol_m) {
      keep[k_worst] = true;
      stack.emplace_back(i, k_worst);
      stack.emplace_back(k_worst, j);
    }
  }
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (keep[i]) out.push_back(ring[i]);
  }
  return out;
}

double Area(const std::vector<Eigen::Vector2d>& poly) {
  double twice = 0.0;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    twice += poly[j].x() * poly[i].y() - poly[i].x() * poly[j].y();
  }
  return 0.5 * std::abs(twice);
}

bool SeenFree(const MapState& map, const Eigen::Vector2d& p) {
  const std::vector<int>* ids = map.polygon_index.Find(CellOf(p, map.params.cell_size_m));
  if (ids == nullptr) return false;
  if (InteriorCell(ids)) return true;
  // The newest polygons first: they were taken nearest to where the robot is now.
  return std::any_of(ids->rbegin(), ids->rend(), [&](int id) {
    return id != kInteriorCell && Inside(map.polygons[static_cast<std::size_t>(id)], p);
  });
}

void IndexPolygon(MapState& map, int id) {
  const StoredPolygon& poly = map.polygons[static_cast<std::size_t>(id)];
  const double cell = map.params.cell_size_m;
  map.polygon_pose_index.Add(CellOf(Eigen::Vector2d(poly.pose[0], poly.pose[1]), cell), id);
  // A cell wholly inside a stored polygon is free whatever else covers it: it holds the marker
  // and takes no further ids. So the interior cells grow with the area seen and not with how
  // often it is seen (scans of 1 km, each stored, held 1.5 million ids apiece); only the cells
  // a polygon's boundary crosses take its id.
  ForEachCellOfPolygon(poly.vertices, cell, [&](Cell c, bool interior) {
    if (InteriorCell(map.polygon_index.Find(c))) return;
    map.polygon_index.Add(c, interior ? kInteriorCell : id);
  });
}

bool AddsFreeSpace(const MapState& map, const Scan& scan, const Pose2& T_map_sensor) {
  if (map.polygons.empty() || !SeenFree(map, T_map_sensor.translation())) return true;
  if (NearStoredPose(map, T_map_sensor)) return false;
  return EnoughNewFreeSpace(map, scan, T_map_sensor, map.params.visibility_min_new_fraction);
}

bool MaybeStoreVisibility(MapState& map, const Scan& scan, const Pose2& T_map_sensor) {
  if (!AddsFreeSpace(map, scan, T_map_sensor)) return false;
  std::vector<Eigen::Vector2d> poly = ScanPolygon(scan, map.params);
  if (poly.size() < 3) return false;
  for (auto& v : poly) v = T_map_sensor * v;
  poly = SimplifyRing(poly, map.params.visibility_tolerance_m);
  if (poly.size() < 3 || Area(poly) < 1e-3) return false;
  map.polygons.push_back(Compact(poly, T_map_sensor));
  IndexPolygon(map, static_cast<int>(map.polygons.size()) - 1);
  return true;
}

}  // namespace navmap::map_detail
