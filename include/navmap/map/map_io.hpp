#pragma once
/// @file
/// Saving and loading a NavMap as JSON, and drawing it as SVG.
///
/// ## The map file (JSON, `"format": "navmap-map"`, `"version": 1`)
///
/// One object; every key below is required and no other key is allowed. Numbers are written in
/// the shortest form that reads back to the same double (float for points and visibility
/// polygons), so save -> load -> save gives the same bytes and the same map. Map frame, metres,
/// radians.
///
/// ```
/// {
///   "format": "navmap-map",
///   "version": 1,
///   "params": {"merge_angle_rad": 0.0523, ...},   // every MapParams field, by its name
///   "segments": [
///     {"id": 0,                          // == its index in the array
///      "start": [x, y], "end": [x, y],   // on the line; start -> end = normal turned +90 deg
///      "line": [a, b, c],                // a x + b y + c = 0, a^2 + b^2 = 1, normal away from
///                                        // the side the wall was seen from
///      "num_points": 812,                // == fit.n (points merged into the segment)
///      "observations": 17,               // scan segments merged into it
///      "mean_residual_m": 0.012,         // RMS distance of the merged points from the line
///      "max_residual_m": 0.05,
///      "covariance": [[var_alpha, cov], [cov, var_rho]],   // of (alpha, rho), symmetric
///      "start_kind": "corner",           // "unknown" | "corner" | "occlusion" | "range_end" |
///      "end_kind": "occlusion",          // "edge"; "corner" exactly when linked, else the
///      "seen_start_kind": "range_end",   // seen_*_kind: what the scans saw at that end (never
///      "seen_end_kind": "occlusion",     // "corner")
///      "start_link": 3,                  // id whose end meets this start at a corner, or -1
///      "end_link": -1,                   // id whose start meets this end, or -1; links are
///                                        // mutual (segments[3].end_link == 0)
///      "fit": {"n": 812, "mean": [x, y],  // refit state: count, centroid and centred scatter
///              "sxx": 41.2, "syy": 0.3, "sxy": -3.5,  // sums of every merged point
///              "sigma_m": 0.05,          // range noise of the sensors that saw it
///              "end_counts": [12, 0],    // unblocked views averaged into start / end (<= 50)
///              "contradictions": 0}}     // scans that contradicted it (negative evidence)
///   ],
///   "polygons": [[0, 1, 2, 3, 0], [5, 6]],   // NavMap::Polygons(), derived from the links and
///                                            // checked on load; closed ones repeat their first id
///   "points": [[ix, iy, x, y, count], ...],  // point map: cell (ix, iy) of size
///                                            // params.point_cell_m, the point in it (inside
///                                            // the cell) and how many points it averages;
///                                            // each cell once
///   "visibility": [{"pose": [x, y, theta],   // where the scan was taken
///                   "vertices": [[x, y], ...]}]  // >= 3 vertices, simple polygon, not closed
/// }
/// ```
///
/// Loading checks the types, ranges and consistency of every field (unit normals, endpoints on
/// their line, links mutual, kinds, counts, valid params) and throws ParseError
/// `file:line: field: what`, e.g. `map.json:14: segments[2].line: expected an array of 3
/// elements`, or `map.json:3: version: unsupported version 2 (expected 1)`. Hostile files are
/// refused in linear time and before any large allocation, with the limits of navmap/limits.hpp
/// (JSON depth, keys, elements and values; coordinates; vertices within kMaxRangeM of their
/// pose; cell sizes; the index's cells): docs/map_format.md lists them.

#include <string>
#include <vector>

#include "navmap/geometry/pose2.hpp"
#include "navmap/map/nav_map.hpp"

namespace navmap {

/// The map as a JSON document (the format above).
[[nodiscard]] std::string MapToJson(const NavMap& map);
/// A map from a JSON document in memory (LoadMap without the file); `source` names it in
/// errors. Throws ParseError.
[[nodiscard]] NavMap MapFromJson(const std::string& json, const std::string& source);

/// Writes the map to `path`. Throws Error if the file cannot be written.
void SaveMap(const NavMap& map, const std::string& path);
/// Reads a map written by SaveMap. Throws ParseError (file, line, field) on any bad input.
[[nodiscard]] NavMap LoadMap(const std::string& path);

/// What SaveMapSvg draws besides the map.
struct MapSvgOptions {
  std::string caption;              ///< extra caption line (e.g. the log name), may be empty
  double width_px = 1200.0;         ///< picture width [px], > 0
  bool draw_free_space = true;      ///< the visibility polygons, light fill
  bool draw_points = false;         ///< the point map
  bool draw_endpoint_kinds = true;  ///< markers at corners, occlusions, range ends and edges
};

/// Draws the seen-free area (light fill), the segments (dark), corners and other endpoint
/// kinds, the estimated trajectory (blue) and, if given, the odometry trajectory (red, dashed)
/// for comparison, with a caption of the map's size. Throws Error if the file cannot be written.
void SaveMapSvg(const NavMap& map, const std::string& path,
                const std::vector<Pose2>& trajectory = {},
                const std::vector<Pose2>& odometry_trajectory = {},
                const MapSvgOptions& options = {});

}  // namespace navmap
