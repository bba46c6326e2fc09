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
#include <cstdint>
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
/// comment), appended to `out`; with `ranges`, r_i of each is appended to it.
inline void RangeNoiseResiduals(const Scan& scan, std::vector<double>& out,
                                std::vector<double>* ranges = nullptr) {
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
    if (!std::isfinite(predicted)) continue;
    out.push_back(r1 - predicted);
    if (ranges != nullptr) ranges->push_back(r1);
  }
}

namespace detail {
/// σ from prediction residuals e (reordered, squared in place): the trimmed mean of squares of
/// the file comment.
inline double TrimmedSigma(std::vector<double>& e) {
  for (double& x : e) x = x * x;
  // E[x^2 | |x| < z] for x ~ N(0, 1) and z its 75 % quantile of |x| (1.1503):
  // 1 - 2 z phi(z) / 0.75.
  constexpr double kTrimmedShare = 0.75, kTrimmedMeanSquare = 0.3684;
  const auto kept = static_cast<std::ptrdiff_t>(kTrimmedShare * static_cast<double>(e.size()));
  if (kept < 1) return 0.0;
  std::nth_element(e.begin(), e.begin() + kept, e.end());
  double sum = 0.0;
  for (auto it = e.begin(); it != e.begin() + kept; ++it) sum += *it;
  return std::sqrt(sum / static_cast<double>(kept) / kTrimmedMeanSquare / 1.5);
}
}  // namespace detail

/// The range noise σ of one scan from its smooth triples, or 0 when it has fewer than
/// `min_triples` of them (no estimate).
inline double EstimateRangeNoise(const Scan& scan, std::vector<double>& scratch,
                                 std::size_t min_triples = 20) {
  scratch.clear();
  RangeNoiseResiduals(scan, scratch);
  if (scratch.size() < min_triples) return 0.0;
  return std::clamp(detail::TrimmedSigma(scratch), kMinRangeNoiseM, kMaxRangeNoiseM);
}

/// Range bands for the noise's growth: [0, 2), [2, 4), [4, 8), [8, 16), [16, 32), [32, inf) m.
inline constexpr int kRangeNoiseBands = 6;
inline int RangeNoiseBand(double range_m) {
  int b = 0;
  for (double edge = 2.0; b + 1 < kRangeNoiseBands && range_m >= edge; edge *= 2.0) ++b;
  return b;
}

/// The noise of one range band of a scan (or of a log).
struct RangeNoiseBandStats {
  double sigma_m = 0.0;     ///< trimmed σ of the band's triples; 0: too few
  double mean_range_m = 0.0;
  long triples = 0;
};

/// The least growth g of σ(r)² = σ² + (g r)² that reaches, at its mean range r_b, every band
/// whose noise exceeds σ beyond its estimate's sampling error: g = max over those bands of
/// sqrt(σ_b² - σ²) / r_b. The trimmed mean of squares of N normal residuals has a relative
/// standard error of about 1.5 sqrt(2 / N); a band counts when
/// σ_b² > σ² (1 + 3 · 1.5 sqrt(2 / N_b)). Noise that does not grow with range then gives 0; a
/// step in the noise gives a growth that reaches the noise of the band it falls in (a mixture of
/// both sides) at that band's mean range.
inline double RangeNoiseGrowth(double sigma_m, const RangeNoiseBandStats* bands) {
  double growth = 0.0;
  for (int b = 0; b < kRangeNoiseBands; ++b) {
    const RangeNoiseBandStats& s = bands[b];
    if (s.sigma_m <= 0.0 || s.triples < 2 || s.mean_range_m <= 0.0) continue;
    const double excess = s.sigma_m * s.sigma_m - sigma_m * sigma_m;
    const double error = 4.5 * std::sqrt(2.0 / static_cast<double>(s.triples));
    if (excess > error * sigma_m * sigma_m) {
      growth = std::max(growth, std::sqrt(excess) / s.mean_range_m);
    }
  }
  return growth;
}

inline double EstimateRangeNoise(const Scan& scan) {
  std::vector<double> scratch;
  return EstimateRangeNoise(scan, scratch);
}

/// The range noise of a log, refined scan by scan: the median of the per-scan estimates so far
/// (the last `window` of them). Add() takes a scan; estimate() is 0 until one scan gave one.
/// The growth with range pools each band's residuals over the log (a uniform sample of
/// kPooledResiduals of them): a band's σ is the trimmed σ of its pooled residuals (a scan alone
/// holds too few far triples for an unbiased trimmed σ: ten normal residuals read about 25 %
/// high), and the growth is RangeNoiseGrowth of the bands of at least kMinPooledResiduals
/// against the log's σ (not known until two bands have that many), worked out every
/// kGrowthEvery scans.
class RangeNoiseEstimator {
 public:
  static constexpr std::size_t kPooledResiduals = 1024, kMinPooledResiduals = 200;

  explicit RangeNoiseEstimator(std::size_t window = 500) : window_(std::max<std::size_t>(1, window)) {}

  /// Adds the scan's own estimate (if it has one); returns it, or 0.
  double Add(const Scan& scan) {
    scratch_.clear();
    ranges_.clear();
    RangeNoiseResiduals(scan, scratch_, &ranges_);
    for (std::size_t i = 0; i < scratch_.size(); ++i) {
      bands_[RangeNoiseBand(ranges_[i])].Add(scratch_[i], ranges_[i]);
    }
    if (scratch_.size() < kMinTriples) return 0.0;
    const double sigma =
        std::clamp(detail::TrimmedSigma(scratch_), kMinRangeNoiseM, kMaxRangeNoiseM);
    estimate_ = Push(per_scan_, sigma);
    // The pools change slowly: their trimmed σ is worked out every kGrowthEvery scans, and on
    // every scan while the growth is not known yet.
    if (added_++ % kGrowthEvery == 0 || estimate_per_m_ < 0.0) UpdateGrowth();
    return sigma;
  }
  /// The current estimate [m], 0 before any scan gave one.
  [[nodiscard]] double estimate() const { return estimate_; }
  /// The current estimate of the noise's growth with range [m/m], < 0 while not known.
  [[nodiscard]] double estimate_per_m() const { return estimate_per_m_; }
  /// Scans that gave an estimate (at most the window).
  [[nodiscard]] std::size_t scans() const { return per_scan_.size(); }

 private:
  static constexpr std::size_t kMinTriples = 20;  // as EstimateRangeNoise
  static constexpr std::size_t kGrowthEvery = 16;

  // The growth from the bands of at least kMinPooledResiduals; not known (< 0) until two
  // bands have that many: one band alone cannot tell noise that grows from noise that does not.
  void UpdateGrowth() {
    RangeNoiseBandStats pooled[kRangeNoiseBands];
    int judged = 0;
    for (int b = 0; b < kRangeNoiseBands; ++b) {
      const Band& band = bands_[b];
      if (band.residual.size() < kMinPooledResiduals) continue;
      sorted_ = band.residual;
      const double n = static_cast<double>(band.residual.size());
      pooled[b] = {detail::TrimmedSigma(sorted_), band.range_sum / n,
                   static_cast<long>(band.residual.size())};
      ++judged;
    }
    estimate_per_m_ = judged >= 2 ? RangeNoiseGrowth(estimate_, pooled) : -1.0;
  }

  // A uniform sample of up to kPooledResiduals of a band's residuals over the whole log, and
  // their ranges (reservoir sampling, with a fixed-seed generator: the same log gives the same
  // estimate). The sensor's growth does not depend on where the robot is, so the sample is not
  // limited to recent scans.
  struct Band {
    std::vector<double> residual, range;
    std::uint64_t seen = 0, state = 0x9E3779B97F4A7C15ull;
    double range_sum = 0.0;
    void Add(double e, double r) {
      ++seen;
      if (residual.size() < kPooledResiduals) {
        residual.push_back(e);
        range.push_back(r);
        range_sum += r;
        return;
      }
      state ^= state << 13;  // xorshift64
      state ^= state >> 7;
      state ^= state << 17;
      const std::uint64_t k = state % seen;
      if (k >= kPooledResiduals) return;
      range_sum += r - range[k];
      residual[k] = e;
      range[k] = r;
    }
  };
  // Appends v to the window `values`; returns the window's median.
  double Push(std::vector<double>& values, double v) {
    if (values.size() == window_) values.erase(values.begin());
    values.push_back(v);
    sorted_ = values;
    return detail::MedianOf(sorted_);
  }

  std::size_t window_;
  std::vector<double> per_scan_, sorted_, scratch_, ranges_;
  Band bands_[kRangeNoiseBands];
  double estimate_ = 0.0, estimate_per_m_ = -1.0;
  std::size_t added_ = 0;
};

}  // namespace navmap
