#pragma once
/// @file
/// Incremental total-least-squares line fitting. Point moments are accumulated with Welford's
/// update (O(1) per point and numerically stable far from the origin); the fit minimises the
/// sum of squared orthogonal distances, the least-squares regression of paper eqs. 4-6 without
/// its explicit-slope singularity.

#include <Eigen/Core>
#include <cmath>

#include "navmap/geometry/line.hpp"

namespace navmap {

/// Covariance of the polar line parameters (alpha, rho), row/column order alpha then rho.
using LineCovariance = Eigen::Matrix2d;

class LineMoments {
 public:
  void Add(const Eigen::Vector2d& p) {
    ++n_;
    const double dx = p.x() - mean_x_;
    const double dy = p.y() - mean_y_;
    mean_x_ += dx / static_cast<double>(n_);
    mean_y_ += dy / static_cast<double>(n_);
    sxx_ += dx * (p.x() - mean_x_);
    syy_ += dy * (p.y() - mean_y_);
    sxy_ += dx * (p.y() - mean_y_);
  }

  /// Combines the moments of two disjoint point sets (Chan et al. parallel update).
  void Merge(const LineMoments& o) {
    if (o.n_ == 0) return;
    if (n_ == 0) {
      *this = o;
      return;
    }
    const double n = static_cast<double>(n_ + o.n_);
    const double dx = o.mean_x_ - mean_x_, dy = o.mean_y_ - mean_y_;
    const double w = static_cast<double>(n_) * static_cast<double>(o.n_) / n;
    sxx_ += o.sxx_ + dx * dx * w;
    syy_ += o.syy_ + dy * dy * w;
    sxy_ += o.sxy_ + dx * dy * w;
    mean_x_ += dx * static_cast<double>(o.n_) / n;
    mean_y_ += dy * static_cast<double>(o.n_) / n;
    n_ += o.n_;
  }

  void Clear() { *this = LineMoments(); }

  [[nodiscard]] long count() const { return n_; }
  [[nodiscard]] Eigen::Vector2d centroid() const { return {mean_x_, mean_y_}; }

  /// The total-least-squares line (needs count() >= 2 and points not all equal), with its
  /// normal facing away from the origin of the points' frame.
  [[nodiscard]] Line Fit() const {
    // Normal angle minimising sum((p - mean) . n)^2: alpha = atan2(-2 Sxy, Syy - Sxx) / 2.
    const double alpha = 0.5 * std::atan2(-2.0 * sxy_, syy_ - sxx_);
    const double a = std::cos(alpha), b = std::sin(alpha);
    return Line::FromImplicit(a, b, -(a * mean_x_ + b * mean_y_)).FacingAwayFrom({0.0, 0.0});
  }

  /// Squared distance of p from the total-least-squares line of the points so far, without
  /// trigonometry (the normal is the scatter matrix's minor eigenvector). 0 if undefined.
  [[nodiscard]] double SquaredDistanceToFit(const Eigen::Vector2d& p) const {
    const double half_diff = 0.5 * (sxx_ - syy_);
    const double lambda = 0.5 * (sxx_ + syy_) - std::sqrt(half_diff * half_diff + sxy_ * sxy_);
    // Two candidate eigenvectors; the larger one is the better conditioned.
    const double v1x = sxy_, v1y = lambda - sxx_;
    const double v2x = lambda - syy_, v2y = sxy_;
    const double n1 = v1x * v1x + v1y * v1y, n2 = v2x * v2x + v2y * v2y;
    const bool first = n1 >= n2;
    const double nx = first ? v1x : v2x, ny = first ? v1y : v2y, nn = first ? n1 : n2;
    if (nn <= 0.0) return 0.0;
    const double d = nx * (p.x() - mean_x_) + ny * (p.y() - mean_y_);
    return d * d / nn;
  }

  /// Sum of squared orthogonal residuals to `line` (exact for the fitted line).
  [[nodiscard]] double SquaredResidualSum(const Line& line) const {
    const double a = line.a(), b = line.b();
    const double off = a * mean_x_ + b * mean_y_ + line.c();
    return a * a * sxx_ + 2.0 * a * b * sxy_ + b * b * syy_ + static_cast<double>(n_) * off * off;
  }

  /// First-order covariance of (alpha, rho) of the fitted `line` for isotropic point noise of
  /// variance `sigma2`: var(alpha) = s2/S_tt, var(rho) = s2/n + t_c^2 s2/S_tt, cov = -t_c s2/S_tt,
  /// where t is the coordinate along the direction and t_c that of the foot of the origin
  /// relative to the centroid.
  [[nodiscard]] LineCovariance Covariance(const Line& line, double sigma2) const {
    const Eigen::Vector2d d = line.direction();
    const double stt = d.x() * d.x() * sxx_ + 2.0 * d.x() * d.y() * sxy_ + d.y() * d.y() * syy_;
    const double t_c = d.dot(centroid());
    const double var_alpha = sigma2 / std::max(stt, 1e-12);
    LineCovariance cov;
    cov(0, 0) = var_alpha;
    cov(0, 1) = cov(1, 0) = -t_c * var_alpha;
    cov(1, 1) = sigma2 / static_cast<double>(n_) + t_c * t_c * var_alpha;
    return cov;
  }

 private:
  long n_ = 0;
  double mean_x_ = 0.0, mean_y_ = 0.0;
  double sxx_ = 0.0, syy_ = 0.0, sxy_ = 0.0;
};

}  // namespace navmap
