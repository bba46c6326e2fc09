#pragma once
// Map segment bookkeeping: the grid hash entries of a segment, the radius query, its line and
// extent from the refit state, the robust end estimate, endpoint kinds, corner links, and the
// removal of segments (fused or contradicted).

#include <Eigen/Core>
#include <algorithm>
#include <climits>
#include <cmath>
#include <functional>
#include <unordered_map>
#include <vector>

#include "map_state.hpp"

namespace navmap::map_detail {

inline Eigen::Vector2d TurnLeft(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }
/// The direction of a map segment's start -> end: its normal turned +90 deg.
inline Eigen::Vector2d AlongLine(const Line& line) { return TurnLeft(line.normal()); }

inline void IndexSegment(MapState& map, int id) {
  const Segment& s = map.segments[static_cast<std::size_t>(id)].segment;
  map.segment_lo = map.segment_lo.cwiseMin(s.start.cwiseMin(s.end));
  map.segment_hi = map.segment_hi.cwiseMax(s.start.cwiseMax(s.end));
  ForEachCellOnSegment(s.start, s.end, map.params.cell_size_m,
                       [&](Cell c) { map.segment_index.Add(c, id); });
}
/// Removes the index entries of segment `id` for its current extent.
inline void UnindexSegment(MapState& map, int id) {
  const Segment& s = map.segments[static_cast<std::size_t>(id)].segment;
  ForEachCellOnSegment(s.start, s.end, map.params.cell_size_m,
                       [&](Cell c) { map.segment_index.Remove(c, id); });
}

/// Ids of segments whose extent comes within `radius_m` of p, ascending (grid hash candidates,
/// then the exact distance).
inline void CollectNear(const MapState& map, const Eigen::Vector2d& p, double radius_m,
                        std::vector<int>& ids) {
  ids.clear();
  if (!(radius_m >= 0.0) || !std::isfinite(p.x()) || !std::isfinite(p.y())) return;
  const double r = radius_m + 1e-6;  // cells touched only at a corner are still found
  const double cell = map.params.cell_size_m;
  map.segment_index.ForEachInBox(CellOf(p.array() - r, cell), CellOf(p.array() + r, cell),
                                 [&](const std::vector<int>& in_cell) {
                                   for (const int id : in_cell) {
                                     const Segment& s =
                                         map.segments[static_cast<std::size_t>(id)].segment;
                                     if (s.DistanceTo(p) <= radius_m) ids.push_back(id);
                                   }
                                 });
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
}

/// The line re-normalised until FromImplicit leaves it unchanged, so that a map saved as
/// (a, b, c) loads back bit-exactly through Line::FromImplicit.
inline Line Canonical(Line line) {
  for (int i = 0; i < 8; ++i) {
    const Line again = Line::FromImplicit(line.a(), line.b(), line.c());
    if (again.a() == line.a() && again.b() == line.b() && again.c() == line.c()) break;
    line = again;
  }
  return line;
}

/// Recomputes a segment's line, counts, residual and covariance from its refit state; the
/// normal keeps the side of `hint` (the side the wall was seen from). The endpoints are left
/// to SetExtent.
inline void SetLine(MapSegment& ms, const SegmentState& st, const Line& hint) {
  const LineMoments& lm = st.moments;
  const bool degenerate = lm.count() < 2 || lm.sxx() + lm.syy() <= 0.0;
  Line line = degenerate ? hint : lm.Fit();
  if (line.normal().dot(hint.normal()) < 0.0) line = line.Flipped();
  Segment& s = ms.segment;
  s.line = Canonical(line);
  s.num_points = static_cast<int>(std::min<long>(lm.count(), INT_MAX));
  s.first_beam = s.last_beam = -1;
  const double count = static_cast<double>(std::max<long>(lm.count(), 1));
  const double ssr = degenerate ? 0.0 : std::max(0.0, lm.SquaredResidualSum(s.line));
  s.mean_residual_m = std::sqrt(ssr / count);
  const double sigma = static_cast<double>(st.range_noise_m);
  const double sigma2 = std::max(sigma * sigma, ssr / std::max(1.0, count - 2.0));
  s.covariance = lm.count() >= 1 ? lm.Covariance(s.line, sigma2) : LineCovariance::Zero();
}

/// Sets the endpoints at along-line coordinates t_start <= t_end (along AlongLine(line)).
inline void SetExtent(Segment& s, double t_start, double t_end) {
  const Eigen::Vector2d dir = AlongLine(s.line), foot = -s.line.c() * s.line.normal();
  s.start = foot + t_start * dir;
  s.end = foot + t_end * dir;
}

/// Labels from the scans: a true end (edge) beats a blocked view (occlusion, range end).
inline int Strength(EndpointKind k) {
  switch (k) {
    case EndpointKind::kEdge:
      return 3;
    case EndpointKind::kOcclusion:
      return 2;
    case EndpointKind::kRangeEnd:
      return 1;
    default:
      return 0;
  }
}
inline EndpointKind Stronger(EndpointKind a, EndpointKind b) {
  return Strength(b) > Strength(a) ? b : a;
}
inline bool Blocked(EndpointKind k) {
  return k == EndpointKind::kOcclusion || k == EndpointKind::kRangeEnd;
}

/// One end of a segment along its line, seen outwards (t grows away from the segment): its
/// position, how many unblocked views of it were averaged (0: only views cut short by an
/// occlusion or the range, which say "at least this far"), and its label.
struct EndEstimate {
  double t = 0.0;
  int count = 0;
  EndpointKind kind = EndpointKind::kUnknown;
};
inline constexpr int kMaxEndCount = 50;  ///< the running mean keeps adapting after this many

/// Combines an end with a newly observed one. An observed end more than `window_m` beyond
/// extends the segment; one more than `window_m` short of it is a partial view and changes
/// nothing; in between the end is the same one seen again: unblocked views are averaged
/// (a robust estimate: the union of noisy extents would creep outwards), blocked ones only
/// push an end no unblocked view has seen yet.
inline EndEstimate UpdateEnd(const EndEstimate& cur, const EndEstimate& obs, double window_m) {
  if (obs.t > cur.t + window_m) return obs;
  if (obs.t < cur.t - window_m) return cur;
  if (obs.count == 0) {
    if (cur.count > 0) return cur;
    return {std::max(cur.t, obs.t), 0, Stronger(cur.kind, obs.kind)};
  }
  if (cur.count == 0) return obs;
  const int c = cur.count + obs.count;
  const double t =
      cur.t + (obs.t - cur.t) * static_cast<double>(obs.count) / static_cast<double>(c);
  return {t, std::min(c, kMaxEndCount), Stronger(cur.kind, obs.kind)};
}

/// The displayed endpoint kinds: kCorner where linked, else what the scans saw.
inline void UpdateKinds(MapSegment& ms, const SegmentState& st) {
  ms.start_kind = ms.start_link >= 0 ? EndpointKind::kCorner : st.seen_start;
  ms.end_kind = ms.end_link >= 0 ? EndpointKind::kCorner : st.seen_end;
}

/// Clears both corner links of segment `id` (and the partners' side of them).
inline void Unlink(MapState& map, int id) {
  MapSegment& ms = map.segments[static_cast<std::size_t>(id)];
  if (ms.start_link >= 0) {
    const auto j = static_cast<std::size_t>(ms.start_link);
    map.segments[j].end_link = -1;
    UpdateKinds(map.segments[j], map.states[j]);
  }
  if (ms.end_link >= 0) {
    const auto j = static_cast<std::size_t>(ms.end_link);
    map.segments[j].start_link = -1;
    UpdateKinds(map.segments[j], map.states[j]);
  }
  ms.start_link = ms.end_link = -1;
  UpdateKinds(ms, map.states[static_cast<std::size_t>(id)]);
}

/// Old id -> new id for the segments an operation moved or removed (-1); others keep theirs.
using IdRemap = std::unordered_map<int, int>;
inline int Remapped(const IdRemap& remap, int id) {
  const auto it = remap.find(id);
  return it == remap.end() ? id : it->second;
}

/// Removes the segments `dead`, filling each hole with the last segment (ids stay indices).
/// Costs O(removed), not O(map).
inline IdRemap RemoveSegments(MapState& map, std::vector<int> dead) {
  std::sort(dead.begin(), dead.end(), std::greater<int>());
  dead.erase(std::unique(dead.begin(), dead.end()), dead.end());
  IdRemap remap;
  std::unordered_map<int, int> origin;  // position -> original id, for moved segments
  for (const int d : dead) {            // descending: a hole is always filled by a live segment
    Unlink(map, d);
    UnindexSegment(map, d);
    remap[d] = -1;
    const int last = static_cast<int>(map.segments.size()) - 1;
    if (d != last) {
      UnindexSegment(map, last);
      const auto ud = static_cast<std::size_t>(d), ul = static_cast<std::size_t>(last);
      map.segments[ud] = map.segments[ul];
      map.states[ud] = map.states[ul];
      MapSegment& moved = map.segments[ud];
      moved.id = d;
      if (moved.start_link >= 0) {
        map.segments[static_cast<std::size_t>(moved.start_link)].end_link = d;
      }
      if (moved.end_link >= 0) {
        map.segments[static_cast<std::size_t>(moved.end_link)].start_link = d;
      }
      IndexSegment(map, d);
      const auto it = origin.find(last);
      const int original = it == origin.end() ? last : it->second;
      remap[original] = d;
      origin[d] = original;
    }
    map.segments.pop_back();
    map.states.pop_back();
  }
  return remap;
}

}  // namespace navmap::map_detail
