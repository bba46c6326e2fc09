#pragma once
/// @file
/// SE(2) rigid transforms. Naming convention: `T_a_b` maps points expressed in frame b into
/// frame a, so `T_a_c = T_a_b * T_b_c` and `p_a = T_a_b * p_b`.

#include <Eigen/Core>
#include <cmath>

#include "navmap/geometry/angles.hpp"

namespace navmap {

/// Wraps an angle into (-pi, pi].
inline double WrapAngle(double angle_rad) {
  double a = std::fmod(angle_rad + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

/// A rigid motion of the plane: rotation by `theta` then translation by (x, y).
/// Invariant: theta is kept in (-pi, pi]; its cosine and sine are computed once, here, since
/// transforming points is what a pose is mostly used for.
class Pose2 {
 public:
  Pose2() = default;
  Pose2(double x, double y, double theta_rad)
      : x_(x), y_(y), theta_(WrapAngle(theta_rad)), c_(std::cos(theta_)), s_(std::sin(theta_)) {}

  [[nodiscard]] double x() const { return x_; }
  [[nodiscard]] double y() const { return y_; }
  [[nodiscard]] double theta() const { return theta_; }
  [[nodiscard]] Eigen::Vector2d translation() const { return {x_, y_}; }
  [[nodiscard]] Eigen::Matrix2d rotation() const {
    Eigen::Matrix2d r;
    r << c_, -s_, s_, c_;
    return r;
  }

  /// Composition: (T_a_b * T_b_c) = T_a_c.
  [[nodiscard]] Pose2 operator*(const Pose2& T_b_c) const {
    return {x_ + c_ * T_b_c.x_ - s_ * T_b_c.y_, y_ + s_ * T_b_c.x_ + c_ * T_b_c.y_,
            theta_ + T_b_c.theta_};
  }

  /// Maps a point of frame b into frame a (this is T_a_b).
  [[nodiscard]] Eigen::Vector2d operator*(const Eigen::Vector2d& p_b) const {
    return {x_ + c_ * p_b.x() - s_ * p_b.y(), y_ + s_ * p_b.x() + c_ * p_b.y()};
  }

  /// T_b_a from T_a_b.
  [[nodiscard]] Pose2 Inverse() const {
    return {-c_ * x_ - s_ * y_, s_ * x_ - c_ * y_, -theta_};
  }

  /// The motion from this pose to `other`, both in the same frame w: T_this_other = T_w_this^-1 * T_w_other.
  [[nodiscard]] Pose2 Between(const Pose2& other) const { return Inverse() * other; }

 private:
  double x_ = 0.0;
  double y_ = 0.0;
  double theta_ = 0.0;
  double c_ = 1.0;  // cos(theta_)
  double s_ = 0.0;  // sin(theta_)
};

}  // namespace navmap
