// Merging a scan's segments into the map (merge.hpp): the gates, the joint refit of a matched
// map segment, and the fusion of two map segments one observation matched.
#include "merge.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>

#include "corners.hpp"
#include "segment_ops.hpp"

namespace navmap::map_detail {

namespace {

/// Two map segments that one observation matched are fused only if they match each other.
bool Compatible(const MapState& map, int a, int b) {
  const Segment& sa = map.segments[static_cast<std::size_t>(a)].segment;
  const Segment& sb = map.segments[static_cast<std::size_t>(b)].segment;
  return MatchOffset(sa, sb, std::max(0.0, sb.covariance(0, 0)), map.params).has_value();
}

/// What a map segment absorbs: an observation or another map segment.
struct Part {
  Segment segment;
  LineMoments moments;
  EndEstimate start, end;  ///< counts and kinds (positions are taken from `segment`)
  float range_noise_m = 0.0f;
  int observations = 1;
};

Part PartOf(const Observation& o) {
  return {o.segment,
          o.moments,
          {0.0, Blocked(o.start_kind) ? 0 : 1, o.start_kind},
          {0.0, Blocked(o.end_kind) ? 0 : 1, o.end_kind},
          o.range_noise_m,
          1};
}

Part PartOf(const MapSegment& ms, const SegmentState& st) {
  return {ms.segment,
          st.moments,
          {0.0, st.start_count, st.seen_start},
          {0.0, st.end_count, st.seen_end},
          st.range_noise_m,
          ms.observations};
}

/// Segment `t` absorbs `part`: joint refit of all points, then each end updated (UpdateEnd)
/// along the new line.
void Absorb(MapState& map, int t, Part part) {
  MapSegment& ms = map.segments[static_cast<std::size_t>(t)];
  SegmentState& st = map.states[static_cast<std::size_t>(t)];
  UnindexSegment(map, t);
  const Eigen::Vector2d old_start = ms.segment.start, old_end = ms.segment.end;
  const double max_residual_m = std::max(ms.segment.max_residual_m, part.segment.max_residual_m);
  st.moments.Merge(part.moments);
  st.range_noise_m = std::max(st.range_noise_m, part.range_noise_m);
  SetLine(ms, st, ms.segment.line);
  ms.segment.max_residual_m = max_residual_m;
  const Eigen::Vector2d dir = AlongLine(ms.segment.line);
  const double window_m = map.params.end_window_m;
  part.start.t = -dir.dot(part.segment.start);  // outwards from the start is -dir
  part.end.t = dir.dot(part.segment.end);
  const EndEstimate start =
      UpdateEnd({-dir.dot(old_start), st.start_count, st.seen_start}, part.start, window_m);
  const EndEstimate end =
      UpdateEnd({dir.dot(old_end), st.end_count, st.seen_end}, part.end, window_m);
  SetExtent(ms.segment, -start.t, std::max(end.t, -start.t));
  st.start_count = static_cast<std::uint16_t>(start.count);
  st.end_count = static_cast<std::uint16_t>(end.count);
  st.seen_start = start.kind;
  st.seen_end = end.kind;
  ms.observations += part.observations;
  UpdateKinds(ms, st);
  IndexSegment(map, t);
}

int AddSegment(MapState& map, const Observation& o) {
  const int id = static_cast<int>(map.segments.size());
  MapSegment ms;
  ms.id = id;
  ms.observations = 1;
  ms.segment.max_residual_m = o.segment.max_residual_m;
  const Part part = PartOf(o);
  SegmentState st;
  st.moments = o.moments;
  st.range_noise_m = o.range_noise_m;
  st.seen_start = o.start_kind;
  st.seen_end = o.end_kind;
  st.start_count = static_cast<std::uint16_t>(part.start.count);
  st.end_count = static_cast<std::uint16_t>(part.end.count);
  SetLine(ms, st, o.segment.line);
  const Eigen::Vector2d dir = AlongLine(ms.segment.line);
  SetExtent(ms.segment, dir.dot(o.segment.start),
            std::max(dir.dot(o.segment.end), dir.dot(o.segment.start)));
  UpdateKinds(ms, st);
  map.segments.push_back(ms);
  map.states.push_back(st);
  IndexSegment(map, id);
  return id;
}

/// Map segments fused into another: id -> the id it went into (a union-find forest).
using FusedInto = std::unordered_map<int, int>;

int Root(const FusedInto& fused, int id) {
  for (auto it = fused.find(id); it != fused.end(); it = fused.find(id)) id = it->second;
  return id;
}

/// Removes the map segments fused into others, renumbers `target` accordingly and connects
/// the corners of the segments this scan touched.
void FinishMerge(MapState& map, const FusedInto& fused, std::vector<int>& target) {
  std::vector<int> dead;
  for (const auto& [id, into] : fused) dead.push_back(id);
  const IdRemap remap = RemoveSegments(map, dead);
  for (int& t : target) t = t < 0 ? -1 : Remapped(remap, Root(fused, t));
  std::vector<int> touched = target;
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  if (!touched.empty() && touched.front() < 0) touched.erase(touched.begin());
  Relink(map, touched);
}

}  // namespace

std::optional<double> MatchOffset(const Segment& ms, const Segment& obs, double obs_var_alpha,
                                  const MapParams& p) {
  const double sigma = std::sqrt(obs_var_alpha + std::max(0.0, ms.covariance(0, 0)));
  const double gate =
      std::clamp(p.merge_angle_sigmas * sigma, p.merge_angle_rad, p.merge_max_angle_rad);
  if (ms.line.normal().dot(obs.line.normal()) < std::cos(gate)) return std::nullopt;
  const bool obs_shorter = obs.length() <= ms.length();
  const Segment& shorter = obs_shorter ? obs : ms;
  const Line& longer = obs_shorter ? ms.line : obs.line;
  const double offset = std::max(longer.Distance(shorter.start), longer.Distance(shorter.end));
  if (offset > p.merge_offset_m) return std::nullopt;
  const Eigen::Vector2d dir = AlongLine(ms.line);
  const double a0 = std::min(dir.dot(ms.start), dir.dot(ms.end));
  const double a1 = std::max(dir.dot(ms.start), dir.dot(ms.end));
  const double b0 = std::min(dir.dot(obs.start), dir.dot(obs.end));
  const double b1 = std::max(dir.dot(obs.start), dir.dot(obs.end));
  if (std::max(b0 - a1, a0 - b1) > p.merge_gap_m) return std::nullopt;
  return offset;
}

std::vector<int> FindMatches(const MapState& map, const Observation& o) {
  const MapParams& p = map.params;
  const Segment& obs = o.segment;
  const double r = p.merge_gap_m + p.merge_offset_m + 0.05;
  const Eigen::Vector2d lo = obs.start.cwiseMin(obs.end).array() - r;
  const Eigen::Vector2d hi = obs.start.cwiseMax(obs.end).array() + r;
  std::vector<int> ids;
  map.segment_index.ForEachInBox(
      CellOf(lo, p.cell_size_m), CellOf(hi, p.cell_size_m),
      [&](const std::vector<int>& cell) { ids.insert(ids.end(), cell.begin(), cell.end()); });
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::vector<std::pair<double, int>> scored;
  for (const int id : ids) {
    const Segment& ms = map.segments[static_cast<std::size_t>(id)].segment;
    if (MatchOffset(ms, obs, o.var_alpha, p))
      scored.emplace_back(o.moments.SquaredResidualSum(ms.line), id);
  }
  std::sort(scored.begin(), scored.end());
  ids.clear();
  for (const auto& [score, id] : scored) ids.push_back(id);
  return ids;
}

std::vector<int> MergeObservations(MapState& map, const std::vector<Observation>& obs,
                                   InsertStats& stats) {
  std::vector<std::vector<int>> matches(obs.size());
  for (std::size_t k = 0; k < obs.size(); ++k) matches[k] = FindMatches(map, obs[k]);
  FusedInto fused;
  std::vector<int> target(obs.size());
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Observation& o = obs[k];
    if (matches[k].empty()) {
      const double max_sigma = map.params.new_max_angle_sigma_rad;
      const bool confident = o.var_alpha <= max_sigma * max_sigma;
      target[k] = confident ? AddSegment(map, o) : -1;
      ++(confident ? stats.added : stats.rejected);
      continue;
    }
    const int t = Root(fused, matches[k].front());
    Absorb(map, t, PartOf(o));
    ++stats.merged;
    for (std::size_t m = 1; m < matches[k].size(); ++m) {
      const int r = Root(fused, matches[k][m]);
      if (r == t || !Compatible(map, t, r)) continue;
      const auto ur = static_cast<std::size_t>(r);
      Absorb(map, t, PartOf(map.segments[ur], map.states[ur]));
      fused[r] = t;
      ++stats.fused;
    }
    target[k] = t;
  }
  FinishMerge(map, fused, target);
  return target;
}

}  // namespace navmap::map_detail
