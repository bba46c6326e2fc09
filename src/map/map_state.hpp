#pragma once
// The state of a NavMap (private to src/map): segments with their refit state, the grid hash
// over segments and visibility polygons, the point map and the stored visibility polygons.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "grid.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/map/nav_map.hpp"

namespace navmap::map_detail {

/// What a map segment is refitted from, parallel to MapState::segments.
struct SegmentState {
  LineMoments moments;         ///< every point merged into the segment, map frame
  float range_noise_m = 0.0f;  ///< range noise of the sensors that saw it (the largest)
  EndpointKind seen_start = EndpointKind::kUnknown;  ///< label from the scans (no corners)
  EndpointKind seen_end = EndpointKind::kUnknown;
  std::uint16_t start_count = 0;  ///< unblocked views averaged into the start (see UpdateEnd)
  std::uint16_t end_count = 0;
  int contradictions = 0;  ///< scans that contradicted it (negative evidence)
};

/// One cell of the point map: the mean of the points that fell into it.
struct PointCell {
  float x = 0.0f, y = 0.0f;
  std::uint32_t count = 0;
};

/// A visibility polygon in compact form.
struct StoredPolygon {
  std::array<float, 3> pose{};      ///< x, y, theta of T_map_sensor
  std::array<float, 2> lo{}, hi{};  ///< bounding box
  std::vector<std::array<float, 2>> vertices;
};

struct MapState {
  MapParams params;
  std::vector<MapSegment> segments;
  std::vector<SegmentState> states;
  GridIndex segment_index;
  /// Bounds of every segment extent ever indexed (never shrinks): ray casts are clipped to it.
  Eigen::Vector2d segment_lo{1e300, 1e300}, segment_hi{-1e300, -1e300};
  /// Cells a stored polygon's boundary crosses hold its id (one per polygon that crosses them);
  /// a cell wholly inside one holds the interior marker instead, and no later polygon's id
  /// (see IndexPolygon).
  GridIndex polygon_index;
  /// The stored polygons by the cell of the pose they were taken from.
  GridIndex polygon_pose_index;
  std::unordered_map<std::uint64_t, PointCell> points;
  std::vector<StoredPolygon> polygons;
};

}  // namespace navmap::map_detail

namespace navmap::detail {
/// Lets src/map reach a NavMap's state (JSON save and load).
struct MapAccess {
  static map_detail::MapState& State(NavMap& map);
  static const map_detail::MapState& State(const NavMap& map);
};
}  // namespace navmap::detail
