#pragma once
/// @file
/// Dead-reckoning prediction: the odometry increment between two scans with a motion-model
/// covariance, or a constant-velocity guess when there is no odometry.

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/segmentation/params.hpp"

namespace navmap {

struct MotionModelParams {
  double sigma_xy_min_m = 0.02;         ///< translation sigma of any increment [m], > 0
  double sigma_xy_per_m = 0.10;         ///< added per metre travelled [m/m], >= 0
  double sigma_theta_min_rad = 0.01;    ///< heading sigma of any increment [rad], > 0
  double sigma_theta_per_rad = 0.10;    ///< added per radian turned [rad/rad], >= 0
  double sigma_theta_per_m = 0.05;      ///< added per metre travelled [rad/m], >= 0
  double max_speed_mps = 2.0;           ///< faster odometry increments are jumps [m/s], > 0
  double max_turn_rate_radps = 2.0;     ///< faster turns are jumps [rad/s], > 0
  double max_jump_m = 0.5;              ///< plus this much translation at any rate [m], > 0
  double max_jump_rad = 0.3;            ///< plus this much heading at any rate [rad], > 0
  double constant_velocity_scale = 4.0; ///< sigma inflation without odometry [1], >= 1

  [[nodiscard]] std::vector<Violation> Validate() const {
    std::vector<Violation> out;
    auto check = [&out](bool ok, const char* f, double v, const char* rule) {
      detail::Check(out, ok, std::string("MotionModelParams.") + f, v, rule);
    };
    check(sigma_xy_min_m > 0, "sigma_xy_min_m", sigma_xy_min_m, "must be > 0");
    check(sigma_xy_per_m >= 0, "sigma_xy_per_m", sigma_xy_per_m, "must be >= 0");
    check(sigma_theta_min_rad > 0, "sigma_theta_min_rad", sigma_theta_min_rad, "must be > 0");
    check(sigma_theta_per_rad >= 0, "sigma_theta_per_rad", sigma_theta_per_rad, "must be >= 0");
    check(sigma_theta_per_m >= 0, "sigma_theta_per_m", sigma_theta_per_m, "must be >= 0");
    check(max_speed_mps > 0, "max_speed_mps", max_speed_mps, "must be > 0");
    check(max_turn_rate_radps > 0, "max_turn_rate_radps", max_turn_rate_radps, "must be > 0");
    check(max_jump_m > 0, "max_jump_m", max_jump_m, "must be > 0");
    check(max_jump_rad > 0, "max_jump_rad", max_jump_rad, "must be > 0");
    check(constant_velocity_scale >= 1, "constant_velocity_scale", constant_velocity_scale,
          "must be >= 1");
    return out;
  }

  /// Covariance of an increment u (robot frame of the earlier pose): diagonal in (x, y, theta).
  [[nodiscard]] Eigen::Matrix3d IncrementCovariance(const Pose2& u, double scale = 1.0) const {
    const double d = u.translation().norm(), turn = std::abs(u.theta());
    const double s_xy = scale * (sigma_xy_min_m + sigma_xy_per_m * d);
    const double s_th = scale * (sigma_theta_min_rad + sigma_theta_per_rad * turn + sigma_theta_per_m * d);
    return Eigen::Vector3d(s_xy * s_xy, s_xy * s_xy, s_th * s_th).asDiagonal();
  }

  /// An increment the robot cannot have made in `dt_s` seconds (a glitch of the odometry).
  [[nodiscard]] bool IsJump(const Pose2& u, double dt_s) const {
    const double dt = std::max(0.0, dt_s);
    return u.translation().norm() > max_jump_m + max_speed_mps * dt ||
           std::abs(u.theta()) > max_jump_rad + max_turn_rate_radps * dt;
  }
};

/// Covariance of T_w_a * u in the w frame, for a fixed T_w_a and an uncertain increment u:
/// the increment's covariance rotated into w.
inline Eigen::Matrix3d RotateCovariance(const Pose2& T_w_a, const Eigen::Matrix3d& cov_u) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  R.topLeftCorner<2, 2>() = T_w_a.rotation();
  return R * cov_u * R.transpose();
}

/// Covariance of the sensor pose T_w_r * T_r_s from that of the robot pose (first order: the
/// lever arm of the mounting turns heading uncertainty into translation uncertainty).
inline Eigen::Matrix3d SensorCovariance(const Pose2& T_w_r, const Pose2& T_r_s,
                                        const Eigen::Matrix3d& cov_robot) {
  const Eigen::Vector2d arm = T_w_r.rotation() * T_r_s.translation();
  Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
  J(0, 2) = -arm.y();
  J(1, 2) = arm.x();
  return J * cov_robot * J.transpose();
}

}  // namespace navmap
