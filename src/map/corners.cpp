// Corners (corners.hpp): the links between neighbouring segments' ends, checked, made and
// snapped.
#include "corners.hpp"

#include <algorithm>
#include <cmath>

#include "segment_ops.hpp"

namespace navmap::map_detail {

namespace {

/// Moves the start (or end) of segment `id` to `p`, keeping the grid hash in sync.
void MoveEndpoint(MapState& map, int id, bool start, const Eigen::Vector2d& p) {
  UnindexSegment(map, id);
  Segment& s = map.segments[static_cast<std::size_t>(id)].segment;
  (start ? s.start : s.end) = p;
  IndexSegment(map, id);
}

/// Checks the link a.end -> b.start and snaps it, or clears it if it no longer holds.
void CheckLink(MapState& map, int a, int b) {
  const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
  const auto x = CornerBetween(map.segments[ua].segment, map.segments[ub].segment, map.params);
  if (x) {
    MoveEndpoint(map, a, false, *x);
    MoveEndpoint(map, b, true, *x);
    return;
  }
  map.segments[ua].end_link = -1;
  map.segments[ub].start_link = -1;
  UpdateKinds(map.segments[ua], map.states[ua]);
  UpdateKinds(map.segments[ub], map.states[ub]);
}

/// Links the end of `id` (or its start) to the best free endpoint of a neighbour.
void TryLink(MapState& map, int id, bool at_end, std::vector<int>& near) {
  const MapParams& p = map.params;
  const Segment& self = map.segments[static_cast<std::size_t>(id)].segment;
  CollectNear(map, at_end ? self.end : self.start, 2.0 * p.corner_distance_m, near);
  int best = -1;
  double best_cost = 0.0;
  Eigen::Vector2d best_x = Eigen::Vector2d::Zero();
  for (const int j : near) {
    const MapSegment& other = map.segments[static_cast<std::size_t>(j)];
    if (j == id || (at_end ? other.start_link : other.end_link) >= 0) continue;
    const Segment& a = at_end ? self : other.segment;
    const Segment& b = at_end ? other.segment : self;
    const auto x = CornerBetween(a, b, p);
    if (!x) continue;
    const double cost = std::max((*x - a.end).norm(), (*x - b.start).norm());
    if (best < 0 || cost < best_cost) {
      best = j;
      best_cost = cost;
      best_x = *x;
    }
  }
  if (best < 0) return;
  const int a = at_end ? id : best, b = at_end ? best : id;
  const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
  map.segments[ua].end_link = b;
  map.segments[ub].start_link = a;
  MoveEndpoint(map, a, false, best_x);
  MoveEndpoint(map, b, true, best_x);
  UpdateKinds(map.segments[ua], map.states[ua]);
  UpdateKinds(map.segments[ub], map.states[ub]);
}

}  // namespace

std::optional<Eigen::Vector2d> CornerBetween(const Segment& a, const Segment& b,
                                             const MapParams& p) {
  const double det = a.line.a() * b.line.b() - a.line.b() * b.line.a();  // sin of the angle
  if (!(std::abs(det) >= std::sin(p.corner_min_angle_rad))) return std::nullopt;
  const Eigen::Vector2d x((-a.line.c() * b.line.b() + a.line.b() * b.line.c()) / det,
                          (-a.line.a() * b.line.c() + a.line.c() * b.line.a()) / det);
  if ((x - a.end).norm() > p.corner_distance_m || (x - b.start).norm() > p.corner_distance_m) {
    return std::nullopt;
  }
  if (AlongLine(a.line).dot(x - a.start) <= 0.0 || AlongLine(b.line).dot(b.end - x) <= 0.0) {
    return std::nullopt;
  }
  return x;
}

void Relink(MapState& map, const std::vector<int>& touched) {
  std::vector<int> near;
  for (const int id : touched) {
    const MapSegment& ms = map.segments[static_cast<std::size_t>(id)];
    if (ms.start_link >= 0) CheckLink(map, ms.start_link, id);
    if (map.segments[static_cast<std::size_t>(id)].end_link >= 0) {
      CheckLink(map, id, map.segments[static_cast<std::size_t>(id)].end_link);
    }
    if (map.segments[static_cast<std::size_t>(id)].start_link < 0) TryLink(map, id, false, near);
    if (map.segments[static_cast<std::size_t>(id)].end_link < 0) TryLink(map, id, true, near);
  }
}

}  // namespace navmap::map_detail
