// The incremental polygonal navigation map (paper sections 6-7). The steps live in the files
// next to this one: observation.hpp (a scan segment placed in the map, end labels), merge.cpp
// (gates, refit, fusion), corners.cpp (polygons), evidence.cpp (negative evidence),
// point_map.hpp, visibility.cpp.
#include "navmap/map/nav_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "evidence.hpp"
#include "map_state.hpp"
#include "merge.hpp"
#include "navmap/segmentation/params.hpp"
#include "observation.hpp"
#include "point_map.hpp"
#include "visibility.hpp"

namespace navmap {

std::vector<Violation> MapParams::Validate() const { return params::ValidateFields(*this); }

struct NavMap::Impl : map_detail::MapState {};

map_detail::MapState& detail::MapAccess::State(NavMap& map) { return *map.impl_; }
const map_detail::MapState& detail::MapAccess::State(const NavMap& map) { return *map.impl_; }

NavMap::NavMap(const MapParams& params) : impl_(std::make_unique<Impl>()) {
  ThrowIfInvalid(params.Validate());
  impl_->params = params;
}
NavMap::~NavMap() = default;
NavMap::NavMap(const NavMap& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
NavMap& NavMap::operator=(const NavMap& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
NavMap::NavMap(NavMap&&) noexcept = default;
NavMap& NavMap::operator=(NavMap&&) noexcept = default;

InsertStats NavMap::Insert(const std::vector<Segment>& segments, const Scan& scan,
                           const Pose2& T_map_sensor) {
  InsertStats stats;
  if (!map_detail::WithinLimits(T_map_sensor)) {
    stats.skipped = static_cast<int>(segments.size());
    return stats;
  }
  // 1. The scan's segments in the map frame, with their points' moments and end labels.
  std::vector<map_detail::Observation> obs;
  std::vector<int> obs_of(segments.size(), -1);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    if (auto o = map_detail::Observe(segments[k], scan, T_map_sensor, impl_->params)) {
      obs_of[k] = static_cast<int>(obs.size());
      obs.push_back(std::move(*o));
    } else {
      ++stats.skipped;
    }
  }
  // 2. Merge into matching map segments (refit, extend, fuse) or add; connect corners.
  std::vector<int> target = map_detail::MergeObservations(*impl_, obs, stats);
  // 3. Negative evidence against the segments the scan did not merge into.
  std::vector<int> merged;
  for (const int t : target) {
    if (t >= 0) merged.push_back(t);
  }
  std::sort(merged.begin(), merged.end());
  const map_detail::IdRemap remap =
      map_detail::ApplyNegativeEvidence(*impl_, scan, T_map_sensor, obs, merged, stats.removed);
  // 4. The point map, 5. the visible region.
  std::vector<int> segment_target(segments.size(), -1);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const int t = obs_of[k] >= 0 ? target[static_cast<std::size_t>(obs_of[k])] : -1;
    segment_target[k] = t >= 0 ? map_detail::Remapped(remap, t) : -1;
  }
  stats.points_added =
      map_detail::AddScanPoints(*impl_, scan, T_map_sensor, segments, segment_target);
  stats.visibility_stored = map_detail::MaybeStoreVisibility(*impl_, scan, T_map_sensor);
  return stats;
}

bool NavMap::empty() const { return impl_->segments.empty(); }
const std::vector<MapSegment>& NavMap::segments() const { return impl_->segments; }
const MapParams& NavMap::params() const { return impl_->params; }
std::size_t NavMap::num_points() const { return impl_->points.size(); }
std::size_t NavMap::num_visibility_polygons() const { return impl_->polygons.size(); }

void NavMap::SegmentsNear(const Eigen::Vector2d& p, double radius_m, std::vector<int>& ids) const {
  map_detail::CollectNear(*impl_, p, radius_m, ids);
}

std::optional<Eigen::Vector2d> NavMap::NearestPoint(const Eigen::Vector2d& p,
                                                    double radius_m) const {
  if (!(radius_m >= 0.0) || !map_detail::Finite(p)) return std::nullopt;
  std::optional<Eigen::Vector2d> best;
  double best_d2 = radius_m * radius_m;
  map_detail::SearchPoints(
      *impl_, p, radius_m,
      [&](const Eigen::Vector2d& q) {
        const double d2 = (q - p).squaredNorm();
        if (d2 <= best_d2) {
          best_d2 = d2;
          best = q;
        }
      },
      [&](double ring_min_m) { return !best || ring_min_m * ring_min_m < best_d2; });
  return best;
}

void NavMap::PointsNear(const Eigen::Vector2d& p, double radius_m,
                        std::vector<Eigen::Vector2d>& points) const {
  points.clear();
  if (!(radius_m >= 0.0) || !map_detail::Finite(p)) return;
  map_detail::SearchPoints(
      *impl_, p, radius_m,
      [&](const Eigen::Vector2d& q) {
        if ((q - p).squaredNorm() <= radius_m * radius_m) points.push_back(q);
      },
      [](double) { return true; });
}

std::optional<RayHit> NavMap::RayCast(const Eigen::Vector2d& origin,
                                      const Eigen::Vector2d& direction, double max_range_m) const {
  const double norm = direction.norm();
  if (!(max_range_m > 0.0) || !std::isfinite(max_range_m) || !(norm > 0.0) ||
      !map_detail::Finite(origin) || !std::isfinite(norm)) {
    return std::nullopt;
  }
  const Eigen::Vector2d d = direction / norm;
  double t0 = 0.0, t1 = max_range_m;  // only the part inside the segments' bounds can hit
  if (!map_detail::ClipRay(origin, d, impl_->segment_lo, impl_->segment_hi, t0, t1)) {
    return std::nullopt;
  }
  std::optional<RayHit> hit;
  map_detail::GridWalker walk(origin + t0 * d, origin + t1 * d, impl_->params.cell_size_m);
  do {
    if (const std::vector<int>* ids = impl_->segment_index.Find(walk.cell())) {
      for (const int id : *ids) {
        const Segment& s = impl_->segments[static_cast<std::size_t>(id)].segment;
        double u = 0.0;
        const double t = map_detail::RayCrossing(origin, d, s, u);
        if (t < 0.0 || t > max_range_m || (hit && t >= hit->range_m)) continue;
        hit = RayHit{id, t, origin + t * d, d.dot(s.line.normal()) > 0.0};
      }
    }
    if (hit && hit->range_m <= t0 + walk.t_exit()) break;  // nothing later can be nearer
  } while (walk.Next());
  return hit;
}

std::optional<SegmentDistance> NavMap::SignedDistance(const Eigen::Vector2d& p,
                                                      double max_distance_m) const {
  if (!(max_distance_m >= 0.0) || !map_detail::Finite(p) || empty()) return std::nullopt;
  std::vector<int> ids;
  // Growing search radius: the nearest segment within a radius is the nearest of all.
  std::optional<SegmentDistance> best;
  for (double radius = std::min(max_distance_m, impl_->params.cell_size_m);;
       radius = std::min(max_distance_m, 2.0 * radius)) {
    map_detail::CollectNear(*impl_, p, radius, ids);
    for (const int id : ids) {
      const Segment& s = impl_->segments[static_cast<std::size_t>(id)].segment;
      const double dist = s.DistanceTo(p);
      if (best && dist >= std::abs(best->signed_distance_m)) continue;
      const Eigen::Vector2d e = s.end - s.start;
      const double u =
          std::clamp((p - s.start).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
      const double sign = s.line.SignedDistance(p) < 0.0 ? -1.0 : 1.0;
      best = SegmentDistance{id, sign * dist, s.start + u * e};
    }
    if (best || radius >= max_distance_m || !(radius > 0.0)) break;
  }
  return best;
}

Occupancy NavMap::Classify(const Eigen::Vector2d& p) const {
  if (!map_detail::Finite(p)) return Occupancy::kUnknown;
  std::vector<int> ids;
  map_detail::CollectNear(*impl_, p, impl_->params.occupied_distance_m, ids);
  if (!ids.empty()) return Occupancy::kOccupied;
  return map_detail::SeenFree(*impl_, p) ? Occupancy::kFree : Occupancy::kUnknown;
}

std::vector<std::vector<int>> NavMap::Polygons() const {
  const auto& segs = impl_->segments;
  std::vector<bool> done(segs.size(), false);
  std::vector<std::vector<int>> out;
  const auto walk = [&](int first) {
    std::vector<int> chain;
    for (int id = first; id >= 0 && !done[static_cast<std::size_t>(id)];
         id = segs[static_cast<std::size_t>(id)].end_link) {
      done[static_cast<std::size_t>(id)] = true;
      chain.push_back(id);
    }
    const int next = segs[static_cast<std::size_t>(chain.back())].end_link;
    if (next == first) chain.push_back(first);  // closed
    if (chain.size() >= 2) out.push_back(std::move(chain));
  };
  for (const MapSegment& s : segs) {  // open chains from their first segment
    if (s.start_link < 0 && s.end_link >= 0) walk(s.id);
  }
  for (const MapSegment& s : segs) {  // what is left are closed polygons
    if (!done[static_cast<std::size_t>(s.id)] && s.end_link >= 0) walk(s.id);
  }
  return out;
}

std::vector<VisibilityPolygon> NavMap::VisibilityPolygons() const {
  std::vector<VisibilityPolygon> out;
  out.reserve(impl_->polygons.size());
  for (const map_detail::StoredPolygon& sp : impl_->polygons) {
    VisibilityPolygon vp;
    vp.T_map_sensor = Pose2(sp.pose[0], sp.pose[1], sp.pose[2]);
    for (const auto& v : sp.vertices) vp.vertices.emplace_back(v[0], v[1]);
    out.push_back(std::move(vp));
  }
  return out;
}

MapMemory NavMap::Memory() const {
  const map_detail::MapState& m = *impl_;
  MapMemory mem;
  mem.segments = m.segments.capacity() * sizeof(MapSegment) +
                 m.states.capacity() * sizeof(map_detail::SegmentState);
  mem.index = m.segment_index.MemoryBytes() + m.polygon_index.MemoryBytes() +
              m.polygon_pose_index.MemoryBytes();
  mem.points = map_detail::HashBytes(m.points);
  mem.visibility = m.polygons.capacity() * sizeof(map_detail::StoredPolygon);
  for (const auto& poly : m.polygons)
    mem.visibility += poly.vertices.capacity() * sizeof(poly.vertices[0]);
  return mem;
}
std::size_t NavMap::MemoryBytes() const { return Memory().total(); }

}  // namespace navmap
