#pragma once
// Negative evidence against map segments a scan did not merge into: its beams pass through
// the segment, or a well-fitted scan segment runs through the segment's midpoint with another
// direction. A segment contradicted by more than observations + 1 scans is removed (spurious
// pieces from noisy segmentations, objects that moved), so such pieces do not pile up as scans
// are added.

#include <Eigen/Core>
#include <unordered_map>
#include <vector>

#include "map_state.hpp"
#include "observation.hpp"
#include "segment_ops.hpp"

namespace navmap::map_detail {

/// Range along the ray o + t d (unit d) at which it crosses segment s, or -1; `u` is the
/// crossing's position along the segment, in [0, 1].
double RayCrossing(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Segment& s,
                   double& u);

/// The map segments beams of `scan` pass through well before their hits, with the number of
/// such beams.
std::unordered_map<int, int> BeamsThrough(const MapState& map, const Scan& scan,
                                          const Pose2& T_map_sensor);

/// Counts the scan's negative evidence against the segments it did not merge into (`merged`,
/// sorted) and removes those contradicted too often (O(evidence), not O(map)).
IdRemap ApplyNegativeEvidence(MapState& map, const Scan& scan, const Pose2& T_map_sensor,
                              const std::vector<Observation>& obs, const std::vector<int>& merged,
                              int& removed);

}  // namespace navmap::map_detail
