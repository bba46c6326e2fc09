#pragma once
/// @file
/// Parameters of the three segmenters. Every field has a default, a unit and a valid range;
/// Validate() lists every violation and the segmenters' constructors throw InvalidArgument.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/params/table.hpp"

namespace navmap {

namespace detail {
/// z with P(|X| > z) = p for X ~ N(0, 1), p in (0, 1): the root of erfc(z / sqrt 2) = p, found
/// by bisection (erfc is monotone; 100 halvings of [0, 40] reach double precision).
inline double TwoSidedNormalQuantile(double p) {
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid * 0.70710678118654752) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
/// The upper 1 - alpha quantile of the chi-square distribution with k >= 1 degrees of freedom,
/// by the Wilson-Hilferty cube-root approximation (relative error < 1 % from k = 3 on, a few %
/// at k = 1, 2): k (1 - 2 / (9k) + z sqrt(2 / (9k)))^3, z the one-sided normal quantile at alpha.
inline double ChiSquareQuantile(double k, double alpha) {
  const double z = TwoSidedNormalQuantile(2.0 * alpha), c = 2.0 / (9.0 * k);
  const double w = 1.0 - c + z * std::sqrt(c);
  return k * w * w * w;
}
}  // namespace detail

/// A threshold that grows linearly with the range of the point (the paper's improvement),
/// never below a multiple of the sensor's range noise sigma:
/// T(r) = max(base_m + per_range * r, noise_sigmas * sigma).
/// Where the sensor's noise is known to grow less with range (SensorModel::range_noise_per_m,
/// measured from the data by the readers), the growth is lowered to it: see ScanThreshold.
struct RangeThreshold {
  double base_m = 0.05;       ///< threshold at range 0 [m], > 0
  double per_range = 0.0;     ///< growth per metre of range [m/m], >= 0 (IEPF's and LT's
                              ///< distance: the most assumed, see ScanThreshold)
  double noise_sigmas = 3.0;  ///< floor, in range-noise sigmas of the scan's sensor [1], >= 0

  [[nodiscard]] double At(double range_m, double range_noise_m) const {
    return std::max(base_m + per_range * range_m, noise_sigmas * range_noise_m);
  }

  /// Appends every broken rule, the fields named `prefix.<field>`.
  void Validate(const std::string& prefix, std::vector<Violation>& out) const;
};

template <>
struct params::Table<RangeThreshold> {
  static constexpr const char* kName = nullptr;
  using R = params::Range<RangeThreshold>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("base_m", &RangeThreshold::base_m, "m", R::Gt(0), "threshold at range 0"),
      params::Number("per_range", &RangeThreshold::per_range, "m/m", R::Ge(0),
                     "growth per metre of range"),
      params::Number("noise_sigmas", &RangeThreshold::noise_sigmas, "1", R::Ge(0),
                     "floor, in range-noise sigmas of the scan's sensor"));
};

inline void RangeThreshold::Validate(const std::string& prefix, std::vector<Violation>& out) const {
  params::ValidateFields(*this, prefix, out);
}

/// A RangeThreshold with the noise floor of one scan's sensor worked out once, for the per-beam
/// loops. Read as a 3-sigma bound (iepf.hpp), the paper's growth per_range stands for range
/// noise that grows with range. Where the sensor model knows how its noise grows
/// (SensorModel::range_noise_per_m = g >= 0, measured from the data by the readers), the
/// threshold grows by at most noise_sigmas * g: T(r) = max(base_m + min(per_range,
/// noise_sigmas g) r, noise_sigmas sigma). per_range stays the most growth assumed: the
/// measured g includes the geometry of far, sparsely sampled surfaces, so it can only lower it.
/// Without a known growth, or without a noise floor (noise_sigmas = 0, the paper's fixed
/// tests), At(r) equals RangeThreshold::At(r, sigma) exactly.
struct ScanThreshold {
  double base_m = 0.05;
  double per_range = 0.0;
  double floor_m = 0.0;  ///< noise_sigmas * sigma

  static ScanThreshold For(const RangeThreshold& t, double range_noise_m,
                           double range_noise_per_m = -1.0) {
    const double per = range_noise_per_m >= 0.0 && t.noise_sigmas > 0.0
                           ? std::min(t.per_range, t.noise_sigmas * range_noise_per_m)
                           : t.per_range;
    return {t.base_m, per, t.noise_sigmas * range_noise_m};
  }
  /// The threshold at range_m, its noise floor raised by `floor_scale` (the statistical tests).
  [[nodiscard]] double At(double range_m, double floor_scale = 1.0) const {
    return std::max(base_m + per_range * range_m, floor_m * floor_scale);
  }
};

/// Borges & Aldon's adaptive breakpoint detector: successive points p_a, p_b belong to
/// different segments when |p_b - p_a| > r_a sin(dphi) / sin(lambda - dphi) + 3 sigma_r, with
/// dphi the angle between their beams, and always when dphi >= lambda. Between neighbouring
/// beams dphi is the beam spacing; across invalid beams (a dropout, no return) it is the whole
/// angular gap, so a dropout ends a segment only where the gap is too wide (GapBound).
struct BreakpointParams {
  bool enabled = true;  ///< apply the rule at all; off: invalid beams always end a segment
  double lambda_rad = 10.0 * kPi / 180.0;  ///< worst incidence angle, (dphi, pi/2]
  double sigma_m = 0.0;              ///< range noise [m]; 0 takes the scan's SensorModel::range_noise_m

  /// The largest gap allowed after a point at range r, for beams dphi apart (dphi < lambda).
  [[nodiscard]] double MaxGap(double range_m, double dphi_rad, double sensor_range_noise_m) const {
    const double sigma = sigma_m > 0.0 ? sigma_m : sensor_range_noise_m;
    return range_m * std::sin(dphi_rad) / std::sin(lambda_rad - dphi_rad) + 3.0 * sigma;
  }

  void Validate(const std::string& prefix, std::vector<Violation>& out) const;
};

template <>
struct params::Table<BreakpointParams> {
  static constexpr const char* kName = nullptr;
  using R = params::Range<BreakpointParams>;
  static constexpr auto kFields = std::make_tuple(
      params::Flag("enabled", &BreakpointParams::enabled,
                   "apply the Borges-Aldon rule; off: invalid beams always end a segment"),
      params::Number("lambda_rad", &BreakpointParams::lambda_rad, "rad",
                     R::Gt(0).Le(1.5707963267948966, "pi/2"), "worst incidence angle"),
      params::Number("sigma_m", &BreakpointParams::sigma_m, "m", R::Ge(0),
                     "range noise; 0 takes the scan's sensor model"));
};

inline void BreakpointParams::Validate(const std::string& prefix,
                                       std::vector<Violation>& out) const {
  params::ValidateFields(*this, prefix, out);
}

/// Shared post-processing of every candidate segment.
struct PostParams {
  int min_points = 5;              ///< fewer points: dropped (counted) [count], >= 2
  double min_length_m = 0.1;       ///< shorter segments: dropped (counted) [m], >= 0
  bool trim_mixed_pixels = true;   ///< drop end points far off the line fitted to all the points
  double trim_sigmas = 3.0;        ///< an end point is a mixed pixel beyond this many range sigmas
                                   ///< (and beyond the segmenter's threshold) [1], > 0

  void Validate(const std::string& prefix, std::vector<Violation>& out) const;
};

template <>
struct params::Table<PostParams> {
  static constexpr const char* kName = nullptr;
  using R = params::Range<PostParams>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("min_points", &PostParams::min_points, "count", R::Ge(2),
                     "segments of fewer points are dropped (counted)"),
      params::Number("min_length_m", &PostParams::min_length_m, "m", R::Ge(0),
                     "shorter segments are dropped (counted)"),
      params::Flag("trim_mixed_pixels", &PostParams::trim_mixed_pixels,
                   "drop end points far off the line fitted to all the points"),
      params::Number("trim_sigmas", &PostParams::trim_sigmas, "1", R::Gt(0),
                     "an end point is a mixed pixel beyond this many range sigmas"));
};

inline void PostParams::Validate(const std::string& prefix, std::vector<Violation>& out) const {
  params::ValidateFields(*this, prefix, out);
}

/// Which successive-range rule ends an SEF segment.
enum class JumpRule {
  kRangeDifference,  ///< |r_n - r_{n-1}| > jump.At(min(r_n, r_{n-1})) (the paper's SEF)
  kBorgesAldon,      ///< Euclidean gap > the adaptive breakpoint bound (anchors.md)
};

/// "range-difference" or "borges-aldon".
inline const char* ToString(JumpRule r) {
  return r == JumpRule::kBorgesAldon ? "borges-aldon" : "range-difference";
}
/// The rule of that name; nothing for any other text.
inline std::optional<JumpRule> ParseJumpRule(const std::string& name) {
  if (name == "range-difference") return JumpRule::kRangeDifference;
  if (name == "borges-aldon") return JumpRule::kBorgesAldon;
  return std::nullopt;
}

/// Successive Edge Following (paper section 4): works on the ranges; a segment ends where the
/// difference of successive ranges exceeds a range-adaptive threshold.
struct SefParams {
  JumpRule rule = JumpRule::kRangeDifference;  ///< see JumpRule
  RangeThreshold jump{0.10, 0.03, 4.0};  ///< range-difference threshold (kRangeDifference)
  BreakpointParams breakpoint;      ///< the bound used by kBorgesAldon
  PostParams post;

  [[nodiscard]] std::vector<Violation> Validate() const;
};

template <>
struct params::Table<SefParams> {
  static constexpr const char* kName = "SefParams";
  static constexpr auto kFields = std::make_tuple(
      params::Choice("rule", &SefParams::rule, &ToString, &ParseJumpRule,
                     "range-difference or borges-aldon", "what ends a segment"),
      params::Nested("jump", &SefParams::jump, "range-difference threshold"),
      params::Nested("breakpoint", &SefParams::breakpoint, "the bound of the borges-aldon rule"),
      params::Nested("post", &SefParams::post, "post-processing"));
};

inline std::vector<Violation> SefParams::Validate() const { return params::ValidateFields(*this); }

/// Line Tracking (paper section 4): an incremental least-squares line; a segment ends at n-1
/// when point n is farther than the threshold from the line fitted so far.
struct LtParams {
  RangeThreshold distance{0.03, 0.005};  ///< point-to-line threshold
  int seed_points = 4;  ///< points taken before the first test (a 2-point line is noise) [count], >= 2
  /// Significance level of the statistical point test (lt.hpp): point n + 1 ends a line of n
  /// points when it lies beyond z sigma of the line's prediction there, z the two-sided normal
  /// quantile at 1 - alpha / (n + 1) and the prediction's spread the fit's own; 0: the paper's
  /// fixed test (beyond T(r)). [1], in [0, 1)
  double noise_alpha = 0.01;
  BreakpointParams breakpoint;  ///< gaps between successive points also end a segment
  PostParams post;

  /// Whether the statistical test is on: noise_alpha > 0 and the threshold has a noise floor.
  [[nodiscard]] bool Statistical() const {
    return noise_alpha > 0.0 && distance.noise_sigmas > 0.0;
  }
  /// The factor on T(r) for the test of the point after a line of n points (1 when not
  /// Statistical()). T(r) / noise_sigmas is the point's sigma (as in IEPF). The distance of the
  /// next point from the least-squares line of n evenly spaced points has the variance
  /// sigma^2 (1 + 1/n + 3 (n + 1) / (n (n - 1))): its own noise plus the fit's error extrapolated
  /// one spacing beyond the end. Over a line of N points the tests of points 2 .. N at
  /// 1 - alpha / n split it with probability about alpha (ln N + 0.6).
  [[nodiscard]] double TestScale(long n) const {
    if (!Statistical() || n < 2) return 1.0;
    const double m = static_cast<double>(n);
    const double z = detail::TwoSidedNormalQuantile(noise_alpha / (m + 1.0));
    const double spread = std::sqrt(1.0 + 1.0 / m + 3.0 * (m + 1.0) / (m * (m - 1.0)));
    return std::max(1.0, z * spread / distance.noise_sigmas);
  }

  [[nodiscard]] std::vector<Violation> Validate() const;
};

template <>
struct params::Table<LtParams> {
  static constexpr const char* kName = "LtParams";
  using R = params::Range<LtParams>;
  static constexpr auto kFields = std::make_tuple(
      params::Nested("distance", &LtParams::distance, "point-to-line threshold"),
      params::Number("seed_points", &LtParams::seed_points, "count", R::Ge(2),
                     "points taken before the first test"),
      params::Number("noise_alpha", &LtParams::noise_alpha, "1", R::Ge(0).Lt(1),
                     "significance of the statistical point test; 0: the fixed test"),
      params::Nested("breakpoint", &LtParams::breakpoint, "gaps between successive points"),
      params::Nested("post", &LtParams::post, "post-processing"));
};

inline std::vector<Violation> LtParams::Validate() const { return params::ValidateFields(*this); }

/// Iterative End Point Fit, split-and-merge (paper section 4, Fig. 6).
struct IepfParams {
  RangeThreshold distance{0.03, 0.005};  ///< split when a point is farther than this from the chord
  bool merge = true;                     ///< merge collinear neighbours after splitting
  RangeThreshold merge_distance{0.03, 0.005};  ///< merged fit must keep every point within this
  /// Significance level of the statistical split and merge tests (iepf.hpp): a range of n
  /// points of one line is split with probability <= noise_alpha (its thresholds are raised
  /// from noise_sigmas to z(n) sigmas, z(n) the two-sided normal quantile at 1 - alpha / n), and
  /// two neighbours of one line fail the chi-square merge test with probability noise_alpha.
  /// 0: the paper's fixed tests (every point within T(r)). [1], in [0, 1)
  double noise_alpha = 0.01;
  BreakpointParams breakpoint;           ///< gaps between successive points end a segment
  PostParams post;

  /// Whether the statistical tests are on for `t`: noise_alpha > 0 and t has a noise floor
  /// (T(r) is then read as a 3-sigma bound, see iepf.hpp).
  [[nodiscard]] bool Statistical(const RangeThreshold& t) const {
    return noise_alpha > 0.0 && t.noise_sigmas > 0.0;
  }
  /// The factor that raises the threshold `t` of a range of n points from noise_sigmas to the
  /// Bonferroni level z(n): max(1, z(n) / noise_sigmas); 1 when not Statistical(t).
  [[nodiscard]] double NoiseScale(const RangeThreshold& t, int n) const {
    if (!Statistical(t) || n < 1) return 1.0;
    return std::max(1.0, detail::TwoSidedNormalQuantile(noise_alpha / n) / t.noise_sigmas);
  }

  [[nodiscard]] std::vector<Violation> Validate() const;
};

template <>
struct params::Table<IepfParams> {
  static constexpr const char* kName = "IepfParams";
  using R = params::Range<IepfParams>;
  static constexpr auto kFields = std::make_tuple(
      params::Nested("distance", &IepfParams::distance, "split threshold (point to chord)"),
      params::Flag("merge", &IepfParams::merge, "merge collinear neighbours after splitting"),
      params::Nested("merge_distance", &IepfParams::merge_distance,
                     "a merged fit keeps every point within this"),
      params::Number("noise_alpha", &IepfParams::noise_alpha, "1", R::Ge(0).Lt(1),
                     "significance of the statistical split and merge tests; 0: fixed tests"),
      params::Nested("breakpoint", &IepfParams::breakpoint, "gaps between successive points"),
      params::Nested("post", &IepfParams::post, "post-processing"));
};

inline std::vector<Violation> IepfParams::Validate() const {
  return params::ValidateFields(*this);
}

}  // namespace navmap
