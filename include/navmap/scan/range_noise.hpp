#pragma once
/// @file
/// The range noise of a scanner, estimated from its scans when the log does not state it.
///
/// Along a smooth surface, the range of beam i is predicted from its two neighbours: the chord
/// p_{i-1} p_{i+1} meets ray i at range r̂_i. The residual e_i = r_i - r̂_i is, to first order,
/// δr_i - (δr_{i-1} + δr_{i+1}) / 2, of variance 1.5 σ² whatever the wall's distance and
/// incidence, and zero without noise on any straight wall. Corners, edges, mixed pixels and
/// curved objects give large residuals at a few beams; a trimmed mean of squares ignores them
/// while they are less than a quarter of the triples: the smallest 75 % of the |e| of a normal
/// variable have a mean square of 0.3684 times its variance, so
/// σ̂ = sqrt(mean of the smallest 75 % of e² / 0.3684 / 1.5). Unlike the median absolute
/// residual, this does not stick to multiples of the quantum of ranges written in whole
/// centimetres (or 5 cm, as some logs are).
///
/// Triples across a depth jump (a neighbour gap beyond `max_gap_sigmas` · the gap of a wall
/// seen head-on, and 3 σ) or at grazing incidence, where a residual is dominated by the
/// geometry, are left out. Over a log, RangeNoiseEstimator keeps the median of the per-scan
/// estimates, which converges within a few scans and ignores scans of odd scenes.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "navmap/scan/scan.hpp"

namespace navmap {

/// Range noise values outside this band are not a scanner's: an estimate is clamped to it.
inline constexpr double kMinRangeNoiseM = 1e-4;
inline constexpr double kMaxRangeNoiseM = 1.0;

namespace detail {

/// The median of v (v is reordered); 0 for an empty vector.
inline double MedianOf(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The range at which the ray of unit direction `u` meets the line through points a and b, or
/// NaN when it is (near) parallel to it.
inline double RayChordRange(const Eigen::Vector2d& u, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double den = u.x() * d.y() - u.y() * d.x();
  if (std::abs(den) < 1e-12 * d.norm()) return std::nan("");
  return (a.x() * d.y() - a.y() * d.x()) / den;
}

}  // namespace detail

/// Prediction residuals r_i - r̂_i of the valid, smooth triples of one scan (see the file
/// comment), appended to `out`.
inline void RangeNoiseResiduals(const Scan& scan, std::vector<double>& out) {
  const std::size_t n = scan.size();
  if (n < 3) return;
  constexpr double kMaxGapFactor = 4.0;  // gaps beyond 4 beam spacings of a head-on wall
  constexpr double kMinSine = 0.26;      // incidence within 75 deg of the normal
  // The unit ray of each beam is worked out once, as the window of three slides along.
  const auto ray = [&scan](std::size_t i) {
    return Eigen::Vector2d(std::cos(scan.angles_rad[i]), std::sin(scan.angles_rad[i]));
  };
  Eigen::Vector2d previous = ray(0), current = ray(1);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector2d u_a = previous, u = current, u_b = ray(i + 1);
    previous = current;
    current = u_b;
    if (!scan.valid(i - 1) || !scan.valid(i) || !scan.valid(i + 1)) continue;
    const double r0 = scan.ranges_m[i - 1], r1 = scan.ranges_m[i], r2 = scan.ranges_m[i + 1];
    const double dphi = std::abs(scan.angles_rad[i + 1] - scan.angles_rad[i - 1]) / 2.0;
    const Eigen::Vector2d a = r0 * u_a, b = r2 * u_b;  // Scan::Point(i - 1), Point(i + 1)
    const double chord = (b - a).norm();
    // A wall seen head-on at range r has neighbours r * dphi apart; at 75 deg incidence about
    // four times that. Farther apart, the triple spans a depth jump.
    if (!(chord <= kMaxGapFactor * 2.0 * dphi * std::max(r0, r2))) continue;
    const Eigen::Vector2d d = (b - a) / chord;
    if (std::abs(u.x() * d.y() - u.y() * d.x()) < kMinSine) continue;  // grazing
    const double predicted = detail::RayChordRange(u, a, b);
    if (std::isfinite(predicted)) out.push_back(r1 - predicted);
  }
}

/// The range noise σ of one scan from its smooth triples, or 0 when it has fewer than
/// `min_triples` of them (no estimate).
inline double EstimateRangeNoise(const Scan& scan, std::vector<double>& scratch,
                                 std::size_t min_triples = 20) {
  scratch.clear();
  RangeNoiseResiduals(scan, scratch);
  if (scratch.size() < min_triples) return 0.0;
  for (double& e : scratch) e = e * e;
  // E[x^2 | |x| < z] for x ~ N(0, 1) and z its 75 % quantile of |x| (1.1503): 1 - 2 z phi(z) / 0.75.
  constexpr double kTrimmedShare = 0.75, kTrimmedMeanSquare = 0.3684;
  const auto kept = static_cast<std::ptrdiff_t>(kTrimmedShare * static_cast<double>(scratch.size()));
  std::nth_element(scratch.begin(), scratch.begin() + kept, scratch.end());
  double sum = 0.0;
  for (auto it = scratch.begin(); it != scratch.begin() + kept; ++it) sum += *it;
  const double mean_square = sum / static_cast<double>(kept);
  const double sigma = std::sqrt(mean_square / kTrimmedMeanSquare / 1.5);
  return std::clamp(sigma, kMinRangeNoiseM, kMaxRangeNoiseM);
}

inline double EstimateRangeNoise(const Scan& scan) {
  std::vector<double> scratch;
  return EstimateRangeNoise(scan, scratch);
}

/// The range noise of a log, refined scan by scan: the median of the per-scan estimates so far
/// (the last `window` of them). Add() takes a scan; estimate() is 0 until one scan gave one.
class RangeNoiseEstimator {
 public:
  explicit RangeNoiseEstimator(std::size_t window = 500) : window_(std::max<std::size_t>(1, window)) {}

  /// Adds the scan's own estimate (if it has one); returns it, or 0.
  double Add(const Scan& scan) {
    const double s = EstimateRangeNoise(scan, scratch_);
    if (s <= 0.0) return 0.0;
    if (per_scan_.size() == window_) per_scan_.erase(per_scan_.begin());
    per_scan_.push_back(s);
    sorted_ = per_scan_;
    estimate_ = detail::MedianOf(sorted_);
    return s;
  }
  /// The current estimate [m], 0 before any scan gave one.
  [[nodiscard]] double estimate() const { return estimate_; }
  /// Scans that gave an estimate (at most the window).
  [[nodiscard]] std::size_t scans() const { return per_scan_.size(); }

 private:
  std::size_t window_;
  std::vector<double> per_scan_, sorted_, scratch_;
  double estimate_ = 0.0;
};

}  // namespace navmap
