#pragma once
// Merging a scan's segments into the map (paper section 7): a scan segment that matches a map
// segment under the angle, offset and gap gates refines it (joint least-squares refit of all
// their points) and extends its extent; the others are added. A scan segment that matches two
// map segments shows they are one wall: they are fused.

#include <optional>
#include <vector>

#include "map_state.hpp"
#include "observation.hpp"

namespace navmap::map_detail {

/// The offset of a match of `obs` with map segment `ms`, or nothing if a gate fails:
/// 1. angle between the oriented normals <= merge_angle_rad, widened to merge_angle_sigmas of
///    the two angle sigmas up to merge_max_angle_rad (walls seen from opposite sides never
///    match);
/// 2. the shorter segment's endpoints within merge_offset_m of the longer one's line;
/// 3. the two extents, along the map line, overlap or leave a gap <= merge_gap_m.
std::optional<double> MatchOffset(const Segment& ms, const Segment& obs, double obs_var_alpha,
                                  const MapParams& p);

/// Map segments matching observation `o`, best first: the smallest mean squared distance of
/// its points from their line. Candidates from the grid hash.
std::vector<int> FindMatches(const MapState& map, const Observation& o);

/// Merges every observation; returns, per observation, the id of the map segment it ended in
/// (-1: rejected, too uncertain to start a segment). Observations are matched against the map
/// as it was before this scan.
std::vector<int> MergeObservations(MapState& map, const std::vector<Observation>& obs,
                                   InsertStats& stats);

}  // namespace navmap::map_detail
