#pragma once
/// @file
/// Incremental total-least-squares line fitting. Point moments are accumulated with Welford's
/// update (O(1) per point and numerically stable far from the origin); the fit minimises the
/// sum of squared orthogonal distances, the least-squares regression of paper eqs. 4-6 without
/// its explicit-slope singularity.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "navmap/geometry/line.hpp"

namespace navmap {

namespace detail {
/// 1/n for the counts of most segments, filled at compile time with the division itself
/// (correctly rounded, as at run time), so a lookup gives the very same value.
struct InverseCounts {
  static constexpr long kSize = 2048;
  double inverse[kSize] = {};
  constexpr InverseCounts() {
    for (long n = 1; n < kSize; ++n) inverse[n] = 1.0 / static_cast<double>(n);
  }
};
inline constexpr InverseCounts kInverseCounts{};
/// 1.0 / n, for n >= 1.
inline double InverseCount(long n) {
  return n < InverseCounts::kSize ? kInverseCounts.inverse[n] : 1.0 / static_cast<double>(n);
}
}  // namespace detail

/// Covariance of the polar line parameters (alpha, rho), row/column order alpha then rho.
using LineCovariance = Eigen::Matrix2d;

class LineMoments {
 public:
  /// The moments of n contiguous points in one pass. Sums are taken relative to the first
  /// point (shifted data), so they stay well conditioned far from the origin, and no division
  /// is needed per point.
  static LineMoments Of(const Eigen::Vector2d* points, long n) {
    if (n <= 0) return LineMoments();
    const Eigen::Vector2d o = points[0];
    // x and y side by side: one vector operation does both (the same sums, in the same order).
    Eigen::Vector2d s = Eigen::Vector2d::Zero(), ss = Eigen::Vector2d::Zero();
    double sxy = 0.0;
    for (long i = 0; i < n; ++i) {
      const Eigen::Vector2d d = points[i] - o;
      s += d;
      ss += d.cwiseProduct(d);
      sxy += d.x() * d.y();
    }
    return FromShiftedSums(n, o, s.x(), s.y(), ss.x(), ss.y(), sxy);
  }

  /// Moments from raw sums over n points taken relative to an origin o: sum of (p - o), of
  /// (x - ox)^2, (y - oy)^2 and (x - ox)(y - oy).
  static LineMoments FromShiftedSums(long n, const Eigen::Vector2d& o, double sx, double sy,
                                     double sxx, double syy, double sxy) {
    LineMoments m;
    if (n <= 0) return m;
    const double inv_n = detail::InverseCount(n);
    m.n_ = n;
    m.mean_x_ = o.x() + sx * inv_n;
    m.mean_y_ = o.y() + sy * inv_n;
    m.sxx_ = std::max(0.0, sxx - sx * sx * inv_n);
    m.syy_ = std::max(0.0, syy - sy * sy * inv_n);
    m.sxy_ = sxy - sx * sy * inv_n;
    return m;
  }

  /// Moments from their centroid and centred sums, as centroid(), sxx(), syy() and sxy() give
  /// them: a stored state comes back exactly (no arithmetic). n <= 0 gives no points.
  static LineMoments FromCentredSums(long n, const Eigen::Vector2d& centroid, double sxx,
                                     double syy, double sxy) {
    LineMoments m;
    if (n <= 0) return m;
    m.n_ = n;
    m.mean_x_ = centroid.x();
    m.mean_y_ = centroid.y();
    m.sxx_ = sxx;
    m.syy_ = syy;
    m.sxy_ = sxy;
    return m;
  }

  void Add(const Eigen::Vector2d& p) {
    ++n_;
    const double dx = p.x() - mean_x_;
    const double dy = p.y() - mean_y_;
    const double inv_n = detail::InverseCount(n_);
    mean_x_ += dx * inv_n;
    mean_y_ += dy * inv_n;
    sxx_ += dx * (p.x() - mean_x_);
    syy_ += dy * (p.y() - mean_y_);
    sxy_ += dx * (p.y() - mean_y_);
  }

  /// Removes a point that was added before (the reverse Welford update), in O(1).
  void Remove(const Eigen::Vector2d& p) {
    if (n_ <= 1) {
      Clear();
      return;
    }
    const double n_old = static_cast<double>(n_);
    const double new_mean_x = (n_old * mean_x_ - p.x()) / (n_old - 1.0);
    const double new_mean_y = (n_old * mean_y_ - p.y()) / (n_old - 1.0);
    sxx_ = std::max(0.0, sxx_ - (p.x() - mean_x_) * (p.x() - new_mean_x));
    syy_ = std::max(0.0, syy_ - (p.y() - mean_y_) * (p.y() - new_mean_y));
    sxy_ -= (p.x() - mean_x_) * (p.y() - new_mean_y);
    mean_x_ = new_mean_x;
    mean_y_ = new_mean_y;
    --n_;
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
  /// The centred sums of the points: sum of (x - x_c)^2, of (y - y_c)^2 and of
  /// (x - x_c)(y - y_c), (x_c, y_c) the centroid. The first two are >= 0.
  [[nodiscard]] double sxx() const { return sxx_; }
  [[nodiscard]] double syy() const { return syy_; }
  [[nodiscard]] double sxy() const { return sxy_; }

  /// The total-least-squares line (needs count() >= 2 and points not all equal), with its
  /// normal facing away from the origin of the points' frame. The normal is the minor
  /// eigenvector of the scatter matrix, found without trigonometry.
  [[nodiscard]] Line Fit() const {
    const Eigen::Vector2d n = MinorAxis();
    return Line::FromImplicit(n.x(), n.y(), -(n.x() * mean_x_ + n.y() * mean_y_))
        .FacingAwayFrom({0.0, 0.0});
  }

  /// The total-least-squares line as an unnormalised normal and the centroid, for many squared
  /// distances at one square root and one division: SquaredDistance(p) is
  /// SquaredDistanceToFit(p) to rounding.
  struct FitForm {
    Eigen::Vector2d normal, centroid;
    double inv_norm2 = 0.0;
    [[nodiscard]] double SquaredDistance(const Eigen::Vector2d& p) const {
      const double d = normal.dot(p - centroid);
      return d * d * inv_norm2;
    }
  };
  [[nodiscard]] FitForm Form() const {
    const Eigen::Vector2d n = MinorAxis();
    const double nn = n.squaredNorm();
    return {n, centroid(), nn > 0.0 ? 1.0 / nn : 0.0};
  }

  /// Squared distance of p from the total-least-squares line of the points so far, without
  /// trigonometry (the normal is the scatter matrix's minor eigenvector). 0 if undefined.
  [[nodiscard]] double SquaredDistanceToFit(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d n = MinorAxis();
    const double nn = n.squaredNorm();
    if (nn <= 0.0) return 0.0;
    const double d = n.x() * (p.x() - mean_x_) + n.y() * (p.y() - mean_y_);
    return d * d / nn;
  }

  /// SquaredDistanceToFit(p) > t * t, with the same answer, but without its division unless
  /// the two sides are within rounding of each other (then it is taken).
  [[nodiscard]] bool FartherThan(const Eigen::Vector2d& p, double t) const {
    // MinorAxis() spelt out, with p's offset along both candidate axes worked out before the
    // choice between them (the same numbers, sooner: this decides a branch).
    const double half_diff = 0.5 * (sxx_ - syy_);
    const double lambda = 0.5 * (sxx_ + syy_) - std::sqrt(half_diff * half_diff + sxy_ * sxy_);
    const double v1x = sxy_, v1y = lambda - sxx_, v2x = lambda - syy_, v2y = sxy_;
    const double qx = p.x() - mean_x_, qy = p.y() - mean_y_;
    const double norm1 = v1x * v1x + v1y * v1y, norm2 = v2x * v2x + v2y * v2y;
    const double d1 = v1x * qx + v1y * qy, d2 = v2x * qx + v2y * qy;
    const bool first = norm1 >= norm2;
    const double norm = first ? norm1 : norm2;
    const bool axis = norm > 0.0;  // else MinorAxis() is (0, 1)
    const double d = axis ? (first ? d1 : d2) : 0.0 * qx + 1.0 * qy;
    const double nn = axis ? norm : 1.0;
    const double dd = d * d, tt = t * t;
    // dd / nn > tt for sure when dd > tt nn (1 + 1e-12), and not when dd < tt nn (1 - 1e-12):
    // the products are off by a few units in the last place at most (no underflow above 1e-300).
    const double bound = tt * nn;
    if (bound >= 1e-300 && bound < std::numeric_limits<double>::infinity()) {
      if (dd > bound * (1.0 + 1e-12)) return true;
      if (dd < bound * (1.0 - 1e-12)) return false;
    }
    return SquaredDistanceToFit(p) > tt;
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
  // An (unnormalised) eigenvector of the smallest eigenvalue of [[Sxx, Sxy], [Sxy, Syy]]: of
  // the two candidate forms the longer one is the better conditioned. Zero when the scatter is
  // isotropic (no direction), in which case an arbitrary axis is returned by Fit().
  // (Scalar selects rather than a reference to one of two vectors keep it all in registers.)
  [[nodiscard]] Eigen::Vector2d MinorAxis() const {
    const double half_diff = 0.5 * (sxx_ - syy_);
    const double lambda = 0.5 * (sxx_ + syy_) - std::sqrt(half_diff * half_diff + sxy_ * sxy_);
    const double v1x = sxy_, v1y = lambda - sxx_, v2x = lambda - syy_, v2y = sxy_;
    const double norm1 = v1x * v1x + v1y * v1y, norm2 = v2x * v2x + v2y * v2y;
    const bool first = norm1 >= norm2;
    const double vx = first ? v1x : v2x, vy = first ? v1y : v2y;
    return (first ? norm1 : norm2) > 0.0 ? Eigen::Vector2d(vx, vy) : Eigen::Vector2d(0.0, 1.0);
  }

  long n_ = 0;
  double mean_x_ = 0.0, mean_y_ = 0.0;
  double sxx_ = 0.0, syy_ = 0.0, sxy_ = 0.0;
};

}  // namespace navmap
