#pragma once
/// @file
/// Dead-reckoning prediction: the odometry increment between two scans with a motion-model
/// covariance, or a constant-velocity guess when there is no odometry.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/params/table.hpp"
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
  /// Without a usable time step (stamps zero, repeated or going back), a step is a jump when
  /// it is longer than max_jump_m plus this many times the 90th percentile of the log's recent
  /// steps' lengths [1], > 0 (its turn alone is never a jump: RecentSteps).
  double step_jump_factor = 3.0;

  [[nodiscard]] std::vector<Violation> Validate() const;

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

template <>
struct params::Table<MotionModelParams> {
  static constexpr const char* kName = "MotionModelParams";
  using M = MotionModelParams;
  using R = params::Range<M>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("sigma_xy_min_m", &M::sigma_xy_min_m, "m", R::Gt(0),
                     "translation sigma of any increment"),
      params::Number("sigma_xy_per_m", &M::sigma_xy_per_m, "m/m", R::Ge(0),
                     "added per metre travelled"),
      params::Number("sigma_theta_min_rad", &M::sigma_theta_min_rad, "rad", R::Gt(0),
                     "heading sigma of any increment"),
      params::Number("sigma_theta_per_rad", &M::sigma_theta_per_rad, "rad/rad", R::Ge(0),
                     "added per radian turned"),
      params::Number("sigma_theta_per_m", &M::sigma_theta_per_m, "rad/m", R::Ge(0),
                     "added per metre travelled"),
      params::Number("max_speed_mps", &M::max_speed_mps, "m/s", R::Gt(0),
                     "faster odometry increments are jumps"),
      params::Number("max_turn_rate_radps", &M::max_turn_rate_radps, "rad/s", R::Gt(0),
                     "faster turns are jumps"),
      params::Number("max_jump_m", &M::max_jump_m, "m", R::Gt(0),
                     "plus this much translation at any rate"),
      params::Number("max_jump_rad", &M::max_jump_rad, "rad", R::Gt(0),
                     "plus this much heading at any rate"),
      params::Number("constant_velocity_scale", &M::constant_velocity_scale, "1", R::Ge(1),
                     "sigma inflation without odometry"),
      params::Number("step_jump_factor", &M::step_jump_factor, "1", R::Gt(0),
                     "without usable stamps: steps longer than this many 90th percentiles of "
                     "the recent steps' lengths are jumps"));
};

inline std::vector<Violation> MotionModelParams::Validate() const {
  return params::ValidateFields(*this);
}

/// The recent odometry steps of a log (their lengths). When the stamps say nothing of the time
/// between two scans, a step is judged against these instead of against a rate.
class RecentSteps {
 public:
  static constexpr std::size_t kWindow = 64;  ///< steps kept
  static constexpr std::size_t kMinSteps = 8; ///< steps needed before any is judged

  void Add(const Pose2& u) {
    distance_m_[next_] = u.translation().norm();
    next_ = (next_ + 1) % kWindow;
    size_ = std::min(size_ + 1, kWindow);
  }
  [[nodiscard]] std::size_t size() const { return size_; }

  /// A step longer than max_jump_m plus step_jump_factor times the 90th percentile of the
  /// recent steps' lengths. False until kMinSteps steps were seen. The turn alone never makes a
  /// jump here: without a time, a keyframe log's turn at a corner (30-40 degrees between scans
  /// that mostly go straight) cannot be told from a glitch by its size; a turn the odometry got
  /// wrong is left to the match and its searches.
  [[nodiscard]] bool IsJump(const Pose2& u, const MotionModelParams& m) const {
    if (size_ < kMinSteps) return false;
    return u.translation().norm() > m.max_jump_m + m.step_jump_factor * Quantile90(distance_m_);
  }

 private:
  [[nodiscard]] double Quantile90(const std::array<double, kWindow>& values) const {
    std::array<double, kWindow> v = values;
    const auto k = static_cast<std::ptrdiff_t>((size_ * 9) / 10);
    std::nth_element(v.begin(), v.begin() + k, v.begin() + static_cast<std::ptrdiff_t>(size_));
    return v[static_cast<std::size_t>(k)];
  }

  std::array<double, kWindow> distance_m_{};
  std::size_t next_ = 0, size_ = 0;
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
