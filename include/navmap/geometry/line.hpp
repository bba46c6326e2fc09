#pragma once
/// @file
/// A straight line in the normalised implicit form a*x + b*y + c = 0 with a^2 + b^2 = 1
/// (paper eqs. 7-8). The line is oriented: (a, b) is its unit normal, and the signed distance
/// (eq. 9) is negative on the side the normal points away from. Lines built by this library
/// point their normal away from the sensor origin, so a point between the origin and the line
/// has a negative distance, as in the paper. No explicit slope form is used anywhere.

#include <Eigen/Core>
#include <cmath>

#include "navmap/geometry/pose2.hpp"

namespace navmap {

class Line {
 public:
  /// The x axis (normal +y, through the origin).
  Line() = default;

  /// From any (a, b, c) with (a, b) != 0; normalises so that a^2 + b^2 = 1 (eq. 8).
  static Line FromImplicit(double a, double b, double c) {
    const double n = std::sqrt(a * a + b * b);
    return Line(a / n, b / n, c / n);
  }

  /// From the normal angle alpha and the distance rho >= 0 of the line from the origin:
  /// x cos(alpha) + y sin(alpha) = rho.
  static Line FromPolar(double alpha_rad, double rho_m) {
    return Line(std::cos(alpha_rad), std::sin(alpha_rad), -rho_m);
  }

  /// The line through p and q (p != q), oriented with its normal away from the origin.
  static Line Through(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    const Eigen::Vector2d d = q - p;
    Line line = FromImplicit(-d.y(), d.x(), d.y() * p.x() - d.x() * p.y());
    return line.FacingAwayFrom({0.0, 0.0});
  }

  [[nodiscard]] double a() const { return a_; }
  [[nodiscard]] double b() const { return b_; }
  [[nodiscard]] double c() const { return c_; }
  [[nodiscard]] Eigen::Vector2d normal() const { return {a_, b_}; }
  /// Unit direction (b, -a), as in the paper's Fig. 10.
  [[nodiscard]] Eigen::Vector2d direction() const { return {b_, -a_}; }
  /// Angle of the normal, in (-pi, pi].
  [[nodiscard]] double alpha() const { return std::atan2(b_, a_); }
  /// Signed distance of the origin's foot point along the normal: rho = -c.
  [[nodiscard]] double rho() const { return -c_; }

  /// Signed (oriented) distance of p from the line, eq. 9.
  [[nodiscard]] double SignedDistance(const Eigen::Vector2d& p) const {
    return a_ * p.x() + b_ * p.y() + c_;
  }
  [[nodiscard]] double Distance(const Eigen::Vector2d& p) const {
    return std::abs(SignedDistance(p));
  }
  /// Orthogonal projection of p onto the line.
  [[nodiscard]] Eigen::Vector2d Project(const Eigen::Vector2d& p) const {
    return p - SignedDistance(p) * normal();
  }
  /// The same line with the opposite orientation.
  [[nodiscard]] Line Flipped() const { return Line(-a_, -b_, -c_); }
  /// The same line, oriented so that `p` has a negative (or zero) signed distance.
  [[nodiscard]] Line FacingAwayFrom(const Eigen::Vector2d& p) const {
    return SignedDistance(p) > 0.0 ? Flipped() : *this;
  }

  /// The line expressed in frame a, given this line in frame b.
  [[nodiscard]] Line TransformedBy(const Pose2& T_a_b) const {
    const Eigen::Vector2d n_a = T_a_b.rotation() * normal();
    return Line(n_a.x(), n_a.y(), c_ - n_a.dot(T_a_b.translation()));
  }

 private:
  Line(double a, double b, double c) : a_(a), b_(b), c_(c) {}

  double a_ = 0.0;
  double b_ = 1.0;
  double c_ = 0.0;
};

}  // namespace navmap
