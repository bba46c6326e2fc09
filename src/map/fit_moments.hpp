#pragma once
// The refit state of a map segment: count, centroid and centred scatter sums of every point
// merged into it. Kept as plain fields (LineMoments does not expose its scatter sums, which the
// JSON round trip needs bit-exactly); converted to LineMoments exactly for the fit and the
// covariance.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "navmap/geometry/line_fit.hpp"

namespace navmap::map_detail {

struct FitMoments {
  long n = 0;
  double mean_x = 0.0, mean_y = 0.0;
  double sxx = 0.0, syy = 0.0, sxy = 0.0;  ///< centred sums of squares and products

  /// Moments of n points in one pass, shifted by the first point (as LineMoments::Of).
  static FitMoments Of(const Eigen::Vector2d* pts, long count) {
    FitMoments m;
    if (count <= 0) return m;
    const Eigen::Vector2d o = pts[0];
    double sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
    for (long i = 0; i < count; ++i) {
      const double dx = pts[i].x() - o.x(), dy = pts[i].y() - o.y();
      sx += dx;
      sy += dy;
      sxx += dx * dx;
      syy += dy * dy;
      sxy += dx * dy;
    }
    const double inv = 1.0 / static_cast<double>(count);
    m.n = count;
    m.mean_x = o.x() + sx * inv;
    m.mean_y = o.y() + sy * inv;
    m.sxx = std::max(0.0, sxx - sx * sx * inv);
    m.syy = std::max(0.0, syy - sy * sy * inv);
    m.sxy = sxy - sx * sy * inv;
    return m;
  }

  /// Chan et al.'s parallel combination of two disjoint point sets: every point has weight 1,
  /// so each merged observation weighs by its number of points (the joint least-squares fit).
  void Merge(const FitMoments& o) {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const double total = static_cast<double>(n) + static_cast<double>(o.n);
    const double dx = o.mean_x - mean_x, dy = o.mean_y - mean_y;
    const double w = static_cast<double>(n) * static_cast<double>(o.n) / total;
    sxx += o.sxx + dx * dx * w;
    syy += o.syy + dy * dy * w;
    sxy += o.sxy + dx * dy * w;
    mean_x += dx * static_cast<double>(o.n) / total;
    mean_y += dy * static_cast<double>(o.n) / total;
    n += o.n;
  }

  [[nodiscard]] LineMoments ToLineMoments() const {
    return LineMoments::FromShiftedSums(n, {mean_x, mean_y}, 0.0, 0.0, sxx, syy, sxy);
  }
  [[nodiscard]] bool finite() const {
    return std::isfinite(mean_x) && std::isfinite(mean_y) && std::isfinite(sxx) &&
           std::isfinite(syy) && std::isfinite(sxy);
  }
};

}  // namespace navmap::map_detail
