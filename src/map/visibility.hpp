#pragma once
// Visible regions (paper section 6): the visibility polygon of a scan is the area between the
// scanner and what its beams hit. Consecutive beam ends are joined, so at a depth jump the
// polygon closes along the ray. Valid beams count as free up to their range less two range
// sigmas; invalid and no-return beams only up to MapParams::no_return_free_m (below the minimum
// range: not at all). Polygons are simplified (Douglas-Peucker), kept in float, and stored only
// for scans that see a part of the world not yet seen free (AddsFreeSpace).

#include <Eigen/Core>
#include <vector>

#include "map_state.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/scan/scan.hpp"

namespace navmap::map_detail {

/// The visibility polygon of `scan` in the sensor frame: the scanner (unless the beams go all
/// round) and the free end of every beam, in beam order.
std::vector<Eigen::Vector2d> ScanPolygon(const Scan& scan, const MapParams& p);

/// Douglas-Peucker simplification of a closed ring (explicit stack); keeps vertex 0.
std::vector<Eigen::Vector2d> SimplifyRing(const std::vector<Eigen::Vector2d>& ring,
                                          double tol_m);

/// The area of a simple polygon (shoelace formula), >= 0 whatever its orientation.
double Area(const std::vector<Eigen::Vector2d>& poly);

/// Inside some stored visibility polygon (grid hash candidates only).
bool SeenFree(const MapState& map, const Eigen::Vector2d& p);

/// Registers polygon `id` in the cells it overlaps (those wholly inside also get the mark).
void IndexPolygon(MapState& map, int id);

/// Whether the scan's visibility polygon adds to what is known free: always when its own
/// position is not yet free; never when a stored one was taken nearby (pose gates); else when
/// enough of its sample points are new.
bool AddsFreeSpace(const MapState& map, const Scan& scan, const Pose2& T_map_sensor);

/// Stores the scan's visibility polygon if it adds to what is known free; true if stored.
bool MaybeStoreVisibility(MapState& map, const Scan& scan, const Pose2& T_map_sensor);

}  // namespace navmap::map_detail
