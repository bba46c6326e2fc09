#pragma once
// The point map for point-point matching: one point per point_cell_m cell of a world-fixed
// grid, the mean of the points that fell into it. Points of beams that belong to a map segment
// are stored projected onto its line (denoised, so re-observing a wall fills no new cells);
// other valid beams as measured.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "map_state.hpp"
#include "observation.hpp"
#include "segment_ops.hpp"

namespace navmap::map_detail {

/// Adds p to its cell; true if the cell is new.
inline bool AddPoint(MapState& map, const Eigen::Vector2d& p) {
  if (!Finite(p)) return false;
  PointCell& cell = map.points[KeyOf(CellOf(p, map.params.point_cell_m))];
  const bool fresh = cell.count == 0;
  if (cell.count < UINT32_MAX) ++cell.count;
  const double w = 1.0 / static_cast<double>(cell.count);
  cell.x = static_cast<float>(cell.x + w * (p.x() - cell.x));
  cell.y = static_cast<float>(cell.y + w * (p.y() - cell.y));
  return fresh;
}

/// The point on the nearest map segment within `radius_m` of p, projected inside its extent.
inline std::optional<Eigen::Vector2d> SnapToSegment(const MapState& map, const Eigen::Vector2d& p,
                                                    double radius_m, std::vector<int>& near) {
  CollectNear(map, p, radius_m, near);
  std::optional<Eigen::Vector2d> best;
  double best_d = radius_m;
  for (const int id : near) {
    const Segment& s = map.segments[static_cast<std::size_t>(id)].segment;
    const double t = (p - s.start).dot(s.end - s.start);
    if (t < 0.0 || t > (s.end - s.start).squaredNorm()) continue;
    const double d = s.line.Distance(p);
    if (d <= best_d) {
      best_d = d;
      best = s.line.Project(p);
    }
  }
  return best;
}

/// Adds every valid beam of `scan`; beams of segment k (sensor frame `segments[k]`, merged
/// into map segment `target[k]`, or skipped if -1) are projected onto that map segment, other
/// beams onto the nearest map segment within max(merge_offset_m, 4 range sigmas), if any.
inline int AddScanPoints(MapState& map, const Scan& scan, const Pose2& T_map_sensor,
                         const std::vector<Segment>& segments, const std::vector<int>& target) {
  const std::size_t n = std::min(scan.ranges_m.size(), scan.angles_rad.size());
  std::vector<int> owner(n, -1);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    if (target[k] < 0) continue;
    const int first = std::max(0, segments[k].first_beam);
    const int last = std::min(static_cast<int>(n) - 1, segments[k].last_beam);
    for (int i = first; i <= last; ++i) owner[static_cast<std::size_t>(i)] = target[k];
  }
  int added = 0;
  std::vector<int> near;
  const double snap_m = std::max(map.params.merge_offset_m, 4.0 * SensorRangeNoise(scan));
  for (std::size_t i = 0; i < n; ++i) {
    if (!BeamValid(scan, i)) continue;
    Eigen::Vector2d p = T_map_sensor * scan.Point(i);
    if (owner[i] >= 0) {
      p = map.segments[static_cast<std::size_t>(owner[i])].segment.line.Project(p);
    } else if (const auto q = SnapToSegment(map, p, snap_m, near)) {
      p = *q;
    }
    if (AddPoint(map, p)) ++added;
  }
  return added;
}

/// Calls f(point) for the stored points in the cells within Chebyshev ring `ring` of `c`.
template <typename F>
void ForEachPointInRing(const MapState& map, Cell c, std::int32_t ring, F&& f) {
  const auto visit = [&](std::int32_t x, std::int32_t y) {
    const auto it = map.points.find(KeyOf({x, y}));
    if (it != map.points.end()) f(Eigen::Vector2d(it->second.x, it->second.y));
  };
  if (ring == 0) {
    visit(c.x, c.y);
    return;
  }
  for (std::int32_t d = -ring; d <= ring; ++d) {
    visit(c.x + d, c.y - ring);
    visit(c.x + d, c.y + ring);
  }
  for (std::int32_t d = -ring + 1; d <= ring - 1; ++d) {
    visit(c.x - ring, c.y + d);
    visit(c.x + ring, c.y + d);
  }
}

/// Calls f(point) for every stored point that may lie within radius_m of p (a superset), ring
/// by ring outwards while `more(ring_min_distance)` says so; all cells when fewer are stored.
template <typename F, typename More>
void SearchPoints(const MapState& map, const Eigen::Vector2d& p, double radius_m, F&& f,
                  More&& more) {
  const double cell = map.params.point_cell_m;
  const double rings = std::ceil(radius_m / cell);
  if ((2.0 * rings + 1.0) * (2.0 * rings + 1.0) > static_cast<double>(map.points.size())) {
    for (const auto& [key, pc] : map.points) f(Eigen::Vector2d(pc.x, pc.y));
    return;
  }
  const Cell c = CellOf(p, cell);
  for (std::int32_t r = 0; r <= static_cast<std::int32_t>(rings); ++r) {
    if (!more(std::max(0.0, (static_cast<double>(r) - 1.0) * cell))) return;
    ForEachPointInRing(map, c, r, f);
  }
}

}  // namespace navmap::map_detail
