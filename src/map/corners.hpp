#pragma once
// Polygons (paper section 6): neighbouring segments connect where one's end meets the other's
// start at a real angle. A corner is the intersection of the two lines; both endpoints are
// snapped to it, so polygons close exactly.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "map_state.hpp"

namespace navmap::map_detail {

/// The corner where a's end meets b's start: the lines' intersection, when they meet at
/// corner_min_angle_rad or more, the point is within corner_distance_m of both endpoints, and
/// snapping to it keeps both segments' directions.
std::optional<Eigen::Vector2d> CornerBetween(const Segment& a, const Segment& b,
                                             const MapParams& p);

/// Re-checks the links of the `touched` segments and links their free ends.
void Relink(MapState& map, const std::vector<int>& touched);

}  // namespace navmap::map_detail
