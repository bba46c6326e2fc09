#pragma once
// Private to src/matching: which directions of the pose a scan match observes, and the solution
// remapping that keeps the prediction in the others (Zhang, Kaess and Singh, "On degeneracy of
// optimization-based state estimation problems", ICRA 2016).
//
// The scan terms' information H (J^T J in x [m], y [m], theta [rad]) is decomposed in
// commensurate units: theta is scaled by the RMS range of the matched points, so that a unit
// step in every coordinate moves the average point by about a metre. A direction is observed
// when its information amounts to at least `min_points` scan points lying across it
// (CorrelatorParams::min_observed_points, default 1: less than one point's worth means no point
// lies across it), each point counted with the information the match gives a point on average
// (the trace of H's translation block per matched point). The threshold does not grow with
// the points of the scan, so a corridor seen by 1000 points is as unobserved along its axis as
// one seen by 100.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "navmap/geometry/pose2.hpp"
#include "navmap/matching/correlator.hpp"

namespace navmap::detail {

struct Observability {
  Eigen::Matrix3d directions = Eigen::Matrix3d::Identity();  ///< eigenvectors, scaled coordinates
  Eigen::Vector3d information = Eigen::Vector3d::Zero();     ///< eigenvalues, ascending
  Eigen::Vector3d scale{1.0, 1.0, 1.0};  ///< scaled = scale .* (x, y, theta)
  int observed = 3;                      ///< directions observed: the last `observed` columns
  double threshold = 0.0;                ///< information an observed direction needs
};

/// The observability of a match whose scan terms give `H` from `matched_points` points at an RMS
/// range of `length_m`.
inline Observability Observe(const Eigen::Matrix3d& H, double matched_points, double length_m,
                             double min_points) {
  Observability o;
  if (!(matched_points > 0.0) || !H.allFinite()) {
    o.observed = 0;
    return o;
  }
  o.scale = Eigen::Vector3d(1.0, 1.0, std::max(length_m, 0.1));
  const Eigen::Matrix3d S_inv = o.scale.cwiseInverse().asDiagonal();
  const Eigen::Matrix3d Hs = S_inv * H * S_inv;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (Hs + Hs.transpose()));
  o.directions = eig.eigenvectors();
  o.information = eig.eigenvalues();
  const double per_point = H.topLeftCorner<2, 2>().trace() / matched_points;
  o.threshold = min_points * per_point;
  o.observed = 0;
  for (int i = 0; i < 3; ++i) o.observed += o.information(i) >= o.threshold && o.threshold > 0.0;
  return o;
}

/// (x, y, theta) of `T_map_sensor` minus the prior's, theta wrapped.
inline Eigen::Vector3d Difference(const Pose2& T_map_sensor, const Pose2& prior) {
  return {T_map_sensor.x() - prior.x(), T_map_sensor.y() - prior.y(),
          WrapAngle(T_map_sensor.theta() - prior.theta())};
}

/// The share of the scan's correction kept along eigen-direction i: all of it in an observed
/// direction (at least the threshold), none up to half the threshold, a smoothstep between.
/// Continuous, so that a match whose information is near the threshold does not flip between
/// two poses when its data change by a rounding (a millimetre-quantised live telegram against
/// its log); an observed direction is solved exactly as without the remapping.
inline double KeptShare(const Observability& o, int i) {
  if (!(o.threshold > 0.0)) return 1.0;
  const double t = std::clamp((o.information(i) / o.threshold - 0.5) / 0.5, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// `solved` with its correction from the prior shrunk along each eigen-direction by KeptShare:
/// along an unobserved direction the pose stays (nearly) the prior's.
inline Pose2 Remap(const Pose2& solved, const Pose2& prior, const Observability& o) {
  bool all = true;
  for (int i = 0; i < 3; ++i) all = all && KeptShare(o, i) == 1.0;
  if (all) return solved;  // bit for bit: a round trip through the eigenvectors is not
  const Eigen::Vector3d d = o.scale.cwiseProduct(Difference(solved, prior));
  Eigen::Vector3d kept = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    kept += KeptShare(o, i) * o.directions.col(i) * o.directions.col(i).dot(d);
  }
  const Eigen::Vector3d step = kept.cwiseQuotient(o.scale);
  return {prior.x() + step.x(), prior.y() + step.y(), WrapAngle(prior.theta() + step.z())};
}

/// The covariance of the remapped pose: along each eigen-direction the blend, by KeptShare, of
/// the scan's (plus the prior's when it was in the solve) and the prior's variance; the
/// prior's along an unobserved direction.
inline PoseCovariance RemappedCovariance(const Observability& o, const PoseCovariance& prior,
                                         bool prior_in_solve) {
  const Eigen::Matrix3d S = o.scale.asDiagonal();
  const Eigen::Matrix3d prior_scaled = S * prior * S;
  const Eigen::Matrix3d prior_info = prior_scaled.inverse();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d v = o.directions.col(i);
    const double w = KeptShare(o, i);
    const double observed = 1.0 / (o.information(i) + (prior_in_solve ? v.dot(prior_info * v) : 0.0));
    const double variance = w * (std::isfinite(observed) ? observed : 0.0) +
                            (1.0 - w) * v.dot(prior_scaled * v);
    cov += variance * v * v.transpose();
  }
  const Eigen::Matrix3d S_inv = o.scale.cwiseInverse().asDiagonal();
  return S_inv * cov * S_inv;
}

}  // namespace navmap::detail
