#pragma once
// Ceres cost functions of the correlator. The pose block is (x, y, theta) of T_map_sensor.
// Every residual is whitened (divided by its sigma). The scan terms have analytic Jacobians
// (checked against numeric ones in matching_test); the prior uses automatic differentiation.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cmath>

namespace navmap::detail {

/// Segment-point: signed distance (eq. 9) of a scan point p to a map line a x + b y + c = 0
/// after p_map = R(theta) p + t, whitened. Analytic Jacobian:
/// d/dt = (a, b), d/dtheta = n . (dR/dtheta p) with dR/dtheta p = (-s px - c py, c px - s py).
class PointToLineCost final : public ceres::SizedCostFunction<1, 3> {
 public:
  PointToLineCost(const Eigen::Vector2d& p, double la, double lb, double lc, double w)
      : px_(p.x()), py_(p.y()), a_(la), b_(lb), c_(lc), w_(w) {}

  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const double* pose = params[0];
    const double c = std::cos(pose[2]), s = std::sin(pose[2]);
    const double qx = c * px_ - s * py_ + pose[0], qy = s * px_ + c * py_ + pose[1];
    r[0] = w_ * (a_ * qx + b_ * qy + c_);
    if (jac != nullptr && jac[0] != nullptr) {
      jac[0][0] = w_ * a_;
      jac[0][1] = w_ * b_;
      jac[0][2] = w_ * (a_ * (-s * px_ - c * py_) + b_ * (c * px_ - s * py_));
    }
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector2d& p, double a, double b, double c,
                                     double inv_sigma) {
    return new PointToLineCost(p, a, b, c, inv_sigma);
  }

 private:
  double px_, py_, a_, b_, c_, w_;
};

/// Segment-segment: the integral of the squared distance of the scan segment (from e1 to e2,
/// length L) to the map line, L/3 (d1^2 + d1 d2 + d2^2), as the squared norm of two residuals:
/// sqrt(L) (d1 + d2) / 2 (offset) and sqrt(L) (d1 - d2) / (2 sqrt 3) (angle).
class SegmentToLineCost final : public ceres::SizedCostFunction<2, 3> {
 public:
  SegmentToLineCost(const Eigen::Vector2d& e1, const Eigen::Vector2d& e2, double la, double lb,
                    double lc, double inv_sigma)
      : d1_(e1, la, lb, lc, 1.0), d2_(e2, la, lb, lc, 1.0),
        w_(std::sqrt((e2 - e1).norm()) * inv_sigma) {}

  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    double d1, d2, j1[3], j2[3];
    double* jp1[1] = {j1};
    double* jp2[1] = {j2};
    const bool want = jac != nullptr && jac[0] != nullptr;
    d1_.Evaluate(params, &d1, want ? jp1 : nullptr);
    d2_.Evaluate(params, &d2, want ? jp2 : nullptr);
    const double k0 = 0.5 * w_, k1 = w_ / (2.0 * std::sqrt(3.0));
    r[0] = k0 * (d1 + d2);
    r[1] = k1 * (d1 - d2);
    if (want) {
      for (int i = 0; i < 3; ++i) {
        jac[0][i] = k0 * (j1[i] + j2[i]);
        jac[0][3 + i] = k1 * (j1[i] - j2[i]);
      }
    }
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector2d& e1, const Eigen::Vector2d& e2,
                                     double a, double b, double c, double inv_sigma) {
    return new SegmentToLineCost(e1, e2, a, b, c, inv_sigma);
  }

 private:
  PointToLineCost d1_, d2_;
  double w_;
};

/// Point-point: the transformed scan point minus its map point, whitened.
class PointToPointCost final : public ceres::SizedCostFunction<2, 3> {
 public:
  PointToPointCost(const Eigen::Vector2d& p, const Eigen::Vector2d& q, double w)
      : px_(p.x()), py_(p.y()), qx_(q.x()), qy_(q.y()), w_(w) {}

  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const double* pose = params[0];
    const double c = std::cos(pose[2]), s = std::sin(pose[2]);
    r[0] = w_ * (c * px_ - s * py_ + pose[0] - qx_);
    r[1] = w_ * (s * px_ + c * py_ + pose[1] - qy_);
    if (jac != nullptr && jac[0] != nullptr) {
      jac[0][0] = w_;
      jac[0][1] = 0.0;
      jac[0][2] = w_ * (-s * px_ - c * py_);
      jac[0][3] = 0.0;
      jac[0][4] = w_;
      jac[0][5] = w_ * (c * px_ - s * py_);
    }
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector2d& p, const Eigen::Vector2d& q,
                                     double inv_sigma) {
    return new PointToPointCost(p, q, inv_sigma);
  }

 private:
  double px_, py_, qx_, qy_, w_;
};

/// The odometry prior: L (pose - mean), with L^T L the inverse covariance and the angle
/// difference wrapped.
struct PosePriorCost {
  PosePriorCost(const Eigen::Vector3d& prior_mean, const Eigen::Matrix3d& L)
      : mean(prior_mean), sqrt_information(L) {}
  template <typename T>
  bool operator()(const T* pose, T* r) const {
    const T dtheta = pose[2] - mean.z();
    const T d[3] = {pose[0] - mean.x(), pose[1] - mean.y(),
                    ceres::atan2(ceres::sin(dtheta), ceres::cos(dtheta))};
    for (int i = 0; i < 3; ++i) {
      r[i] = sqrt_information(i, 0) * d[0] + sqrt_information(i, 1) * d[1] +
             sqrt_information(i, 2) * d[2];
    }
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector3d& mean, const Eigen::Matrix3d& L) {
    return new ceres::AutoDiffCostFunction<PosePriorCost, 3, 3>(new PosePriorCost(mean, L));
  }
  Eigen::Vector3d mean;
  Eigen::Matrix3d sqrt_information;
};

}  // namespace navmap::detail
