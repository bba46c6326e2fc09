#pragma once
/// @file
/// Corrupted odometry for benchmarks on logs with a reference trajectory: the increments of the
/// reference, each passed through the odometry motion model of Thrun, Burgard and Fox,
/// "Probabilistic Robotics" (2005), Table 5.6 (sample_motion_model_odometry), then integrated
/// from the reference's first pose. A step from pose a to pose b is decomposed exactly as
///     rot1 = atan2(y_b - y_a, x_b - x_a) - theta_a,  trans = |t_b - t_a|,
///     rot2 = theta_b - theta_a - rot1,
/// and each part gets zero-mean Gaussian noise of variance
///     var(rot1)  = alpha1 rot1^2 + alpha2 trans^2
///     var(trans) = alpha3 trans^2 + alpha4 (rot1^2 + rot2^2)
///     var(rot2)  = alpha1 rot2^2 + alpha2 trans^2.
/// As in ROS AMCL's implementation of the model, a backward step (|rot1| > pi/2) enters the
/// variances with rot1 and rot2 folded by pi, and a step shorter than min_bearing_step_m has no
/// meaningful bearing: its variances use rot1 = 0 and rot2 = the heading change. On top of the
/// noise, odometry is biased: the noisy translation is scaled by (1 + scale_error), and the
/// heading turns by heading_drift_rad_per_m per metre of the step (half before the translation,
/// half after it).
///
/// The noise comes from std::mt19937_64 seeded with `seed`, through navmap's own uniform and
/// Gaussian transforms (the standard library's distributions differ between implementations),
/// so a seed gives the same corrupted odometry on every run and every platform.

#include <cstdint>
#include <random>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/eval/trajectory.hpp"

namespace navmap::eval {

struct OdometryNoiseParams {
  /// Variance of a rotation per squared rotation [rad^2/rad^2]; finite and >= 0.
  double alpha1 = 0.01;
  /// Variance of a rotation per squared translation [rad^2/m^2]; finite and >= 0.
  double alpha2 = 0.0005;
  /// Variance of a translation per squared translation [m^2/m^2]; finite and >= 0.
  double alpha3 = 0.0025;
  /// Variance of a translation per squared rotation [m^2/rad^2]; finite and >= 0.
  double alpha4 = 0.0001;
  /// Relative error of every translation (0.01: odometry reads 1 % long); finite, > -1.
  double scale_error = 0.01;
  /// Heading drift per metre travelled [rad/m] (default 0.1 deg/m, counter-clockwise); finite.
  double heading_drift_rad_per_m = 0.1 * kPi / 180.0;
  /// Steps shorter than this have no bearing for the variances (see the file comment) [m];
  /// finite and >= 0.
  double min_bearing_step_m = 0.01;
  /// Seed of the std::mt19937_64 the noise is drawn from.
  std::uint64_t seed = 1;

  /// Every broken rule ("OdometryNoiseParams.<field>").
  [[nodiscard]] std::vector<Violation> Validate() const;
};

/// One step of the model: the exact decomposition of a motion and the variances of its parts.
struct OdometryStep {
  double rot1_rad = 0.0;
  double trans_m = 0.0;
  double rot2_rad = 0.0;
  double var_rot1 = 0.0;   ///< [rad^2]
  double var_trans = 0.0;  ///< [m^2]
  double var_rot2 = 0.0;   ///< [rad^2]
};

/// The decomposition of the motion T_a_b (pose b in the frame of pose a) and its variances.
[[nodiscard]] OdometryStep DecomposeStep(const Pose2& T_a_b, const OdometryNoiseParams& params);

/// The motion of a step from its parts: rotate by rot1, translate by trans, rotate by rot2.
[[nodiscard]] Pose2 ComposeStep(double rot1_rad, double trans_m, double rot2_rad);

/// A standard normal sample from `rng`, by the Box-Muller transform of two 53-bit uniforms:
/// the same sequence for a seed on every platform.
[[nodiscard]] double StandardNormal(std::mt19937_64& rng);

/// A uniform integer in [0, n) from `rng` (rejection sampling, no modulo bias); n > 0.
[[nodiscard]] std::uint64_t UniformIndex(std::mt19937_64& rng, std::uint64_t n);

/// The corrupted odometry of `reference`: same size and stamps, the first pose equal to the
/// reference's first, every later pose the integral of the noisy, biased increments. Throws
/// InvalidArgument if `params` is invalid.
[[nodiscard]] Trajectory CorruptOdometry(const Trajectory& reference,
                                         const OdometryNoiseParams& params = {});

}  // namespace navmap::eval
