#pragma once
/// @file
/// The incremental polygonal navigation map (paper sections 6-7): the first segmented scan is the
/// map; each corrected scan's segments are merged in. Map segments live in the map frame.
///
/// What the map keeps (memory grows with the environment, not with the number of scans):
/// - segments: one MapSegment per wall piece plus the accumulated point moments it is refitted
///   from (the joint total-least-squares line of every point merged into it);
/// - a uniform grid hash (MapParams::cell_size_m) over segments and visibility polygons;
/// - a point map: one point per MapParams::point_cell_m cell of a world-fixed grid;
/// - visibility polygons (paper section 6: visible and invisible regions), simplified, in float,
///   stored only for scans that see a new part of the world.
///
/// Segment ids are indices: segments()[i].id == i. An Insert may fuse two map segments that a
/// scan shows to be one wall, or remove segments the scan contradicts (negative evidence); the
/// last segment then takes the freed id, so ids from before an Insert are not valid after it.
/// Queries are const and may run concurrently with each other (not with Insert).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/limits.hpp"
#include "navmap/params/table.hpp"
#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/segment.hpp"

namespace navmap {

/// What ends a map segment at one of its endpoints.
enum class EndpointKind : std::uint8_t {
  kUnknown = 0,  ///< the neighbouring beams continue without a depth jump (not yet explained)
  kCorner,       ///< meets another segment at an angle (a real corner); see MapSegment links
  kOcclusion,    ///< the wall continues behind something nearer (depth jump towards the sensor)
  kRangeEnd,     ///< next to a no-return / max-range beam, or at the edge of the field of view
  kEdge,         ///< the surface ends in front of something farther (depth jump away from the
                 ///< sensor): the free end of a wall or a convex corner seen from one side
};

struct MapSegment {
  int id = -1;  ///< index in NavMap::segments()
  /// Map frame. The line's normal faces away from the side the wall was seen from, and the
  /// direction start -> end is the normal turned +90 deg (counter-clockwise as seen by the
  /// observer, as the segmenters order beams). num_points counts every merged point;
  /// mean_residual_m is the RMS distance of those points from the line; max_residual_m the
  /// largest max residual of the merged scan segments; covariance is that of the joint fit;
  /// first_beam = last_beam = -1 (no meaning in the map).
  Segment segment;
  EndpointKind start_kind = EndpointKind::kUnknown;
  EndpointKind end_kind = EndpointKind::kUnknown;
  int observations = 0;  ///< scan segments merged into it (the first included)
  int start_link = -1;   ///< id of the segment whose end meets this start at a corner, or -1
  int end_link = -1;     ///< id of the segment whose start meets this end at a corner, or -1
};

enum class Occupancy : std::uint8_t { kUnknown = 0, kFree, kOccupied };

struct RayHit {
  int segment_id = -1;
  double range_m = 0.0;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  bool from_front = true;  ///< the ray hits the side the wall was seen from (direction . n > 0)
};

/// The nearest map segment to a point and the point's oriented distance from it.
struct SegmentDistance {
  int segment_id = -1;
  /// Distance to the segment (its extent, not the infinite line), with the sign of the oriented
  /// line (eq. 9): negative on the side the wall was seen from, positive behind it.
  double signed_distance_m = 0.0;
  Eigen::Vector2d closest_point = Eigen::Vector2d::Zero();  ///< on the segment
};

/// One stored visibility polygon (the area seen free by one scan), map frame.
struct VisibilityPolygon {
  Pose2 T_map_sensor;                     ///< where the scan was taken
  std::vector<Eigen::Vector2d> vertices;  ///< simple polygon, not repeated at the end
};

/// Bytes held by each part of the map (capacities, hash nodes and buckets included).
struct MapMemory {
  std::size_t segments = 0;    ///< MapSegment records and their refit state
  std::size_t index = 0;       ///< grid hash of segments and visibility polygons
  std::size_t points = 0;      ///< the point map
  std::size_t visibility = 0;  ///< visibility polygon vertices
  [[nodiscard]] std::size_t total() const { return segments + index + points + visibility; }
};

struct MapParams {
  // The main gates of merging, polygons, the index and Classify; their refinements below.
  /// Merging (paper section 7): max angle between the oriented lines of a match [rad], in
  /// (0, pi/2); widened for uncertain lines, see merge_angle_sigmas.
  double merge_angle_rad = 3.0 * kDeg;
  /// Max distance of the shorter segment's ends from the longer one's line [m], > 0.
  double merge_offset_m = 0.08;
  /// Max gap along the line between the two extents [m], >= 0.
  double merge_gap_m = 0.3;
  /// Polygons (paper section 6): endpoints this close to the lines' intersection connect [m], > 0.
  double corner_distance_m = 0.15;
  /// Spatial index cell (segments and visibility polygons) [m], in [limits::kMinIndexCellM,
  /// 1e6).
  double cell_size_m = 1.0;
  /// One stored map point per cell of this size [m], in [limits::kMinCellSizeM, 1e6).
  double point_cell_m = 0.05;
  /// Classify: this close to a segment is occupied [m], >= 0.
  double occupied_distance_m = 0.1;

  // Merging.
  /// The angle gate widens to this many sigmas of the two lines' angle uncertainty, so short,
  /// noisy scan segments are gated by their offset [1], >= 0 ...
  double merge_angle_sigmas = 3.0;
  /// ... but never beyond this [rad], in [merge_angle_rad, pi/2).
  double merge_max_angle_rad = 20.0 * kDeg;
  /// An observed end within this of a map segment's end is the same end seen again (averaged);
  /// farther out it extends the segment [m], > 0.
  double end_window_m = 0.2;
  /// A scan segment whose angle sigma (Segment::covariance) exceeds this only refines map
  /// segments, never starts one: short pieces of noisy close-range walls have random
  /// directions [rad], > 0.
  double new_max_angle_sigma_rad = 5.0 * kDeg;

  // Polygons and endpoint labels.
  /// Least angle between two segments meeting at a corner [rad], in (0, pi/2].
  double corner_min_angle_rad = 10.0 * kDeg;
  /// Least range jump to a neighbouring beam that makes a depth jump [m], > 0 (at least 3 range
  /// sigmas of the scan's sensor are used).
  double occlusion_jump_m = 0.3;

  // Negative evidence, counted once per scan for map segments the scan did not merge into:
  // its beams pass through the segment (at least see_through_margin_m before their hits and
  // from the segment's ends, 2 beams or more), or a well-fitted scan segment (angle sigma <=
  // new_max_angle_sigma_rad) passes within contradiction_distance_m of the segment's midpoint
  // with the segment facing the sensor. A segment contradicted by more than observations + 1
  // scans is removed (spurious pieces, moved objects), so they do not pile up.
  /// [m], > 0 (at least 3 range sigmas are used).
  double see_through_margin_m = 0.15;
  /// [m], >= 0.
  double contradiction_distance_m = 0.12;

  // Visible and invisible regions (paper section 6).
  /// Free space along invalid / no-return beams [m], in [0, limits::kMaxRangeM]. A no-return
  /// reading may be a dropout on a dark or glass surface, so by default only a small safe radius
  /// around the scanner is taken as free; set it up to the max range for sensors whose no-returns
  /// are trusted. Beams below the minimum range give no free space at all.
  double no_return_free_m = 0.5;
  /// Douglas-Peucker tolerance of stored visibility polygons [m], >= 0 (keep it below
  /// occupied_distance_m: the simplified boundary may bulge out by this much).
  double visibility_tolerance_m = 0.05;
  // A scan's visibility polygon is stored when the scan's position is not yet free, or when it
  // is away from every stored polygon's pose (farther than visibility_min_distance_m or turned
  // more than visibility_min_angle_rad) and at least visibility_min_new_fraction of its sample
  // points (3 along every fourth beam: at 20, 55 and 90 % of its free range) are not yet free.
  /// [m], >= 0.
  double visibility_min_distance_m = 0.5;
  /// [rad], >= 0.
  double visibility_min_angle_rad = 10.0 * kDeg;
  /// [1], in [0, 1].
  double visibility_min_new_fraction = 0.02;

  /// Every broken rule, one Violation per field ("MapParams.<field>").
  [[nodiscard]] std::vector<Violation> Validate() const;
};

/// The table of MapParams; its order is that of the map file's "params".
template <>
struct params::Table<MapParams> {
  static constexpr const char* kName = "MapParams";
  using M = MapParams;
  using R = params::Range<M>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("merge_angle_rad", &M::merge_angle_rad, "rad", R::Gt(0).Lt(kPi / 2, "pi/2"),
                     "max angle between the oriented lines of a merge"),
      params::Number("merge_offset_m", &M::merge_offset_m, "m", R::Gt(0),
                     "max distance of the shorter segment's ends from the longer one's line"),
      params::Number("merge_gap_m", &M::merge_gap_m, "m", R::Ge(0),
                     "max gap along the line between the two extents"),
      params::Number("corner_distance_m", &M::corner_distance_m, "m", R::Gt(0),
                     "endpoints this close to the lines' intersection connect"),
      params::Number("cell_size_m", &M::cell_size_m, "m",
                     R::Ge(limits::kMinIndexCellM).Lt(1e6, "1e6"),
                     "spatial index cell (segments and visibility polygons)"),
      params::Number("point_cell_m", &M::point_cell_m, "m",
                     R::Ge(limits::kMinCellSizeM).Lt(1e6, "1e6"),
                     "one stored map point per cell of this size"),
      params::Number("occupied_distance_m", &M::occupied_distance_m, "m", R::Ge(0),
                     "this close to a segment is occupied"),
      params::Number("merge_angle_sigmas", &M::merge_angle_sigmas, "1", R::Ge(0),
                     "the angle gate widens to this many sigmas of the lines' angles"),
      params::Number("merge_max_angle_rad", &M::merge_max_angle_rad, "rad",
                     R::GeField(&M::merge_angle_rad, "merge_angle_rad").Lt(kPi / 2, "pi/2"),
                     "... but never beyond this"),
      params::Number("end_window_m", &M::end_window_m, "m", R::Gt(0),
                     "an observed end this near a map end is that end seen again"),
      params::Number("new_max_angle_sigma_rad", &M::new_max_angle_sigma_rad, "rad", R::Gt(0),
                     "scan segments of a larger angle sigma never start a map segment"),
      params::Number("corner_min_angle_rad", &M::corner_min_angle_rad, "rad",
                     R::Gt(0).Le(kPi / 2, "pi/2"), "least angle between segments at a corner"),
      params::Number("occlusion_jump_m", &M::occlusion_jump_m, "m", R::Gt(0),
                     "least range jump to a neighbouring beam that makes a depth jump"),
      params::Number("see_through_margin_m", &M::see_through_margin_m, "m", R::Gt(0),
                     "negative evidence: beams passing this far through a segment"),
      params::Number("contradiction_distance_m", &M::contradiction_distance_m, "m", R::Ge(0),
                     "negative evidence: a scan segment this near a segment's midpoint"),
      params::Number("no_return_free_m", &M::no_return_free_m, "m", R::Ge(0).Le(limits::kMaxRangeM),
                     "free space along no-return beams"),
      params::Number("visibility_tolerance_m", &M::visibility_tolerance_m, "m", R::Ge(0),
                     "Douglas-Peucker tolerance of stored visibility polygons"),
      params::Number("visibility_min_distance_m", &M::visibility_min_distance_m, "m", R::Ge(0),
                     "a polygon is stored this far from every stored polygon's pose"),
      params::Number("visibility_min_angle_rad", &M::visibility_min_angle_rad, "rad", R::Ge(0),
                     "... or turned this much"),
      params::Number("visibility_min_new_fraction", &M::visibility_min_new_fraction, "1",
                     R::Ge(0).Le(1), "... and with this fraction of its samples not yet free"));
};

/// Statistics of one insertion.
struct InsertStats {
  int merged = 0;    ///< scan segments that refined a map segment
  int added = 0;     ///< scan segments added as new map segments
  int fused = 0;     ///< map segments fused into another (a scan segment matched both)
  int rejected = 0;  ///< scan segments too uncertain to start a map segment (not merged either)
  int removed = 0;   ///< map segments removed by negative evidence
  int skipped = 0;   ///< scan segments with non-finite, degenerate or out-of-reach geometry, or a
                     ///< pose beyond navmap/limits.hpp
  int points_added = 0;            ///< new cells of the point map
  bool visibility_stored = false;  ///< the scan's visibility polygon was kept
};

namespace detail {
struct MapAccess;
}  // namespace detail

class NavMap {
 public:
  /// Throws InvalidArgument listing every violation of params.Validate().
  explicit NavMap(const MapParams& params = {});
  ~NavMap();
  NavMap(const NavMap& other);             // deep copy
  NavMap& operator=(const NavMap& other);  // deep copy
  NavMap(NavMap&&) noexcept;
  NavMap& operator=(NavMap&&) noexcept;

  /// Merges a corrected scan: `segments` in the sensor frame (segmenter output for `scan`, so
  /// first_beam / last_beam index its beams), placed by T_map_sensor; `scan` (sensor frame)
  /// gives the points for the refit, the point map, the endpoint labels and the visibility
  /// polygon. Bad data never throws: non-finite segments (or a non-finite pose) are skipped and
  /// counted.
  InsertStats Insert(const std::vector<Segment>& segments, const Scan& scan,
                     const Pose2& T_map_sensor);

  [[nodiscard]] bool empty() const;
  [[nodiscard]] const std::vector<MapSegment>& segments() const;
  /// Ids of segments whose extent comes within `radius_m` of p (spatial index, no full scan),
  /// ascending. `ids` is cleared first.
  void SegmentsNear(const Eigen::Vector2d& p, double radius_m, std::vector<int>& ids) const;
  /// The stored map point nearest to p within `radius_m`, if any (for point-point matching).
  [[nodiscard]] std::optional<Eigen::Vector2d> NearestPoint(const Eigen::Vector2d& p,
                                                            double radius_m) const;
  /// Every stored map point within `radius_m` of p (`points` is cleared first).
  void PointsNear(const Eigen::Vector2d& p, double radius_m,
                  std::vector<Eigen::Vector2d>& points) const;
  [[nodiscard]] std::size_t num_points() const;
  /// First segment hit by the ray from `origin` along unit `direction` within `max_range_m`
  /// (either side of the segment; see RayHit::from_front).
  [[nodiscard]] std::optional<RayHit> RayCast(const Eigen::Vector2d& origin,
                                              const Eigen::Vector2d& direction,
                                              double max_range_m) const;
  /// The nearest segment within `max_distance_m` of p and p's signed distance from it.
  [[nodiscard]] std::optional<SegmentDistance> SignedDistance(const Eigen::Vector2d& p,
                                                              double max_distance_m) const;
  /// Occupied (within occupied_distance_m of a segment), else known free (inside a stored
  /// visibility polygon), else unknown.
  [[nodiscard]] Occupancy Classify(const Eigen::Vector2d& p) const;
  /// Chains of segment ids connected at their endpoints (each id's end meets the next id's
  /// start), in chain order; a closed polygon repeats its first id at the end. Only chains of
  /// two or more segments.
  [[nodiscard]] std::vector<std::vector<int>> Polygons() const;
  [[nodiscard]] std::size_t num_visibility_polygons() const;
  /// The stored visibility polygons, in insertion order.
  [[nodiscard]] std::vector<VisibilityPolygon> VisibilityPolygons() const;
  /// Bytes held by the map (segments, index, points, visibility polygons).
  [[nodiscard]] std::size_t MemoryBytes() const;
  [[nodiscard]] MapMemory Memory() const;

  [[nodiscard]] const MapParams& params() const;

 private:
  friend struct detail::MapAccess;  // map_io (JSON) reads and restores the refit state
  struct Impl;
  // Implementation state lives in src/map/nav_map.cpp.
  std::unique_ptr<Impl> impl_;
};

}  // namespace navmap
