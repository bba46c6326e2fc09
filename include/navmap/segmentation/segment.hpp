#pragma once
/// @file
/// Line segments as the segmenters produce them, and the compact form kept in maps.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "navmap/geometry/line.hpp"
#include "navmap/geometry/line_fit.hpp"

namespace navmap {

/// A fitted line segment in the frame of the points it was fitted to (the sensor frame for
/// segmenter output). The endpoints are the projections of the first and last point onto the
/// fitted line; the line's normal faces away from the frame origin (the sensor).
struct Segment {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< projection of the first point [m]
  Eigen::Vector2d end = Eigen::Vector2d::Zero();    ///< projection of the last point [m]
  Line line;                                        ///< total-least-squares line
  int num_points = 0;                               ///< points the line was fitted to
  int first_beam = 0;                               ///< index of the first beam used
  int last_beam = 0;                                ///< index of the last beam used (inclusive)
  double mean_residual_m = 0.0;  ///< mean point-to-segment distance of the fitted points
  double max_residual_m = 0.0;   ///< max point-to-segment distance of the fitted points
  LineCovariance covariance = LineCovariance::Zero();  ///< of (alpha [rad], rho [m])

  [[nodiscard]] double length() const { return (end - start).norm(); }
  /// Unit vector from start to end.
  [[nodiscard]] Eigen::Vector2d direction() const { return (end - start).normalized(); }
  [[nodiscard]] Eigen::Vector2d normal() const { return line.normal(); }
  /// Perpendicular distance of the supporting line from the origin.
  [[nodiscard]] double distance_to_origin() const { return std::abs(line.c()); }
  [[nodiscard]] Eigen::Vector2d midpoint() const { return 0.5 * (start + end); }

  /// Distance of p from the segment (not the infinite line).
  [[nodiscard]] double DistanceTo(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d d = end - start;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - start).dot(d) / len2, 0.0, 1.0) : 0.0;
    return (p - (start + t * d)).norm();
  }
};

/// The paper's compact map form (Fig. 10): endpoints, direction, normal, length, number of
/// points and distance to the origin, in single precision; at most 48 bytes.
struct CompactSegment {
  float start[2];
  float end[2];
  float direction[2];
  float normal[2];
  float length_m;
  float distance_m;  ///< signed: -c of the normalised line
  std::uint32_t num_points;

  static CompactSegment From(const Segment& s) {
    CompactSegment c{};
    const Eigen::Vector2d dir = s.direction();
    c.start[0] = static_cast<float>(s.start.x());
    c.start[1] = static_cast<float>(s.start.y());
    c.end[0] = static_cast<float>(s.end.x());
    c.end[1] = static_cast<float>(s.end.y());
    c.direction[0] = static_cast<float>(dir.x());
    c.direction[1] = static_cast<float>(dir.y());
    c.normal[0] = static_cast<float>(s.line.a());
    c.normal[1] = static_cast<float>(s.line.b());
    c.length_m = static_cast<float>(s.length());
    c.distance_m = static_cast<float>(-s.line.c());
    c.num_points = static_cast<std::uint32_t>(s.num_points);
    return c;
  }

  [[nodiscard]] Line line() const {
    return Line::FromImplicit(normal[0], normal[1], -static_cast<double>(distance_m));
  }
};
static_assert(sizeof(CompactSegment) <= 48, "the paper's compact segment takes at most 48 bytes");

}  // namespace navmap
