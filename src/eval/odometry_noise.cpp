/// @file
/// Thrun's odometry motion model (Probabilistic Robotics, Table 5.6) applied to the increments
/// of a reference trajectory, with a scale error and a heading drift on top.

#include "navmap/eval/odometry_noise.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "navmap/geometry/angles.hpp"

namespace navmap::eval {
namespace {

std::string Printed(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

/// |angle| or |angle - pi|, whichever is smaller: a backward step's rotations, folded.
double Folded(double angle_rad) {
  return std::min(std::fabs(WrapAngle(angle_rad)), std::fabs(WrapAngle(angle_rad - kPi)));
}

}  // namespace

std::vector<Violation> OdometryNoiseParams::Validate() const {
  std::vector<Violation> violations;
  const auto non_negative = [&](double value, const char* field) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      violations.push_back({std::string("OdometryNoiseParams.") + field, Printed(value),
                            "must be finite and >= 0"});
    }
  };
  non_negative(alpha1, "alpha1");
  non_negative(alpha2, "alpha2");
  non_negative(alpha3, "alpha3");
  non_negative(alpha4, "alpha4");
  non_negative(min_bearing_step_m, "min_bearing_step_m");
  if (!(std::isfinite(scale_error) && scale_error > -1.0)) {
    violations.push_back(
        {"OdometryNoiseParams.scale_error", Printed(scale_error), "must be finite and > -1"});
  }
  if (!std::isfinite(heading_drift_rad_per_m)) {
    violations.push_back({"OdometryNoiseParams.heading_drift_rad_per_m",
                          Printed(heading_drift_rad_per_m), "must be finite"});
  }
  return violations;
}

OdometryStep DecomposeStep(const Pose2& T_a_b, const OdometryNoiseParams& params) {
  OdometryStep step;
  step.trans_m = std::hypot(T_a_b.x(), T_a_b.y());
  step.rot1_rad = step.trans_m > 0.0 ? std::atan2(T_a_b.y(), T_a_b.x()) : 0.0;
  step.rot2_rad = WrapAngle(T_a_b.theta() - step.rot1_rad);
  // The rotations the variances see: folded for a backward step, none for a step too short
  // to have a bearing (ROS AMCL does the same).
  const bool has_bearing = step.trans_m >= params.min_bearing_step_m;
  const double rot1 = has_bearing ? Folded(step.rot1_rad) : 0.0;
  const double rot2 = has_bearing ? Folded(step.rot2_rad) : std::fabs(T_a_b.theta());
  const double trans2 = step.trans_m * step.trans_m;
  step.var_rot1 = params.alpha1 * rot1 * rot1 + params.alpha2 * trans2;
  step.var_trans = params.alpha3 * trans2 + params.alpha4 * (rot1 * rot1 + rot2 * rot2);
  step.var_rot2 = params.alpha1 * rot2 * rot2 + params.alpha2 * trans2;
  return step;
}

Pose2 ComposeStep(double rot1_rad, double trans_m, double rot2_rad) {
  return {trans_m * std::cos(rot1_rad), trans_m * std::sin(rot1_rad), rot1_rad + rot2_rad};
}

double StandardNormal(std::mt19937_64& rng) {
  constexpr double kTwoPowMinus53 = 1.0 / 9007199254740992.0;
  const double u1 = 1.0 - static_cast<double>(rng() >> 11) * kTwoPowMinus53;  // (0, 1]
  const double u2 = static_cast<double>(rng() >> 11) * kTwoPowMinus53;        // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

std::uint64_t UniformIndex(std::mt19937_64& rng, std::uint64_t n) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t rejected = (kMax % n + 1) % n;  // 2^64 mod n: the top values are dropped
  std::uint64_t x = rng();
  while (x > kMax - rejected) x = rng();
  return x % n;
}

Trajectory CorruptOdometry(const Trajectory& reference, const OdometryNoiseParams& params) {
  ThrowIfInvalid(params.Validate());
  Trajectory odometry;
  odometry.reserve(reference.size());
  if (reference.empty()) return odometry;
  std::mt19937_64 rng(params.seed);
  odometry.push_back(reference.front());
  for (std::size_t k = 1; k < reference.size(); ++k) {
    const Pose2 T_a_b = reference[k - 1].T_world_robot.Between(reference[k].T_world_robot);
    const OdometryStep step = DecomposeStep(T_a_b, params);
    // Table 5.6: each part minus a sample of its variance.
    double rot1 = step.rot1_rad - std::sqrt(step.var_rot1) * StandardNormal(rng);
    double trans = step.trans_m - std::sqrt(step.var_trans) * StandardNormal(rng);
    double rot2 = step.rot2_rad - std::sqrt(step.var_rot2) * StandardNormal(rng);
    // The biases: odometry reads long by the scale error and turns as it goes.
    trans *= 1.0 + params.scale_error;
    const double drift_rad = params.heading_drift_rad_per_m * step.trans_m;
    rot1 += 0.5 * drift_rad;
    rot2 += 0.5 * drift_rad;
    odometry.push_back(
        {reference[k].stamp_s, odometry.back().T_world_robot * ComposeStep(rot1, trans, rot2)});
  }
  return odometry;
}

}  // namespace navmap::eval
