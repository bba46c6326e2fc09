#pragma once
/// @file
/// The line-extraction metric of Nguyen et al., "A comparison of line extraction algorithms
/// using 2D laser rangefinder for indoor mobile robotics" (IROS 2005): a detected segment is a
/// true positive when its polar line parameters (alpha, rho) match those of a ground-truth
/// visible wall portion within thresholds. To keep a segment from matching a collinear but
/// different wall, the two must also overlap along the line. Assignment is one-to-one and
/// greedy, best match first. Precision = TP / (TP + FP), recall (true-positive rate) =
/// TP / (TP + FN).
///
/// Which portions are expected (a miss is a false negative; a detection mostly on a portion
/// not expected is ignored, not a false positive) is LineMatchParams::expectation: kFixed, the
/// portions with enough valid beams and length; or kNoiseAware, those of them that an ideal
/// least-squares fit of their own valid beams would find within the gates: predicted standard
/// errors (fit_precision.hpp) within half the gates, so the ideal fit lands inside at about
/// 2 sigma. Under kFixed even a perfect segmentation misses the portions the range noise hides.

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/segmentation/segment.hpp"
#include "navmap/sim/fit_precision.hpp"
#include "navmap/sim/simulator.hpp"

namespace navmap::sim {

/// Which ground-truth portions a segmentation is expected to find (see the file comment).
enum class Expectation {
  kFixed,       ///< enough valid beams (min_points) and length (min_length_m)
  kNoiseAware,  ///< kFixed, and the ideal fit's predicted errors within half the gates
};

/// When a detection matches a ground-truth portion, and which portions are expected.
struct LineMatchParams {
  double max_angle_error_rad = 2.0 * kPi / 180.0;  ///< |alpha_d - alpha_t| limit [rad], > 0
  double max_rho_error_m = 0.05;                   ///< |rho_d - rho_t| limit [m], > 0
  /// Least overlap along the true line, as a fraction of the shorter of the two, in (0, 1].
  double min_overlap_fraction = 0.5;
  /// Portions with fewer valid beams (VisibleWall::num_valid_beams) are not expected, >= 0.
  int min_points = 8;
  /// Portions shorter than this are not expected [m], >= 0.
  double min_length_m = 0.3;
  /// kNoiseAware needs the scan and the sensor: MatchLines with the expected flags of
  /// ExpectedPortions; the MatchLines that takes only the portions rejects it.
  Expectation expectation = Expectation::kFixed;

  [[nodiscard]] std::vector<Violation> Validate() const {
    std::vector<Violation> out;
    const auto check = [&out](bool ok, const char* field, double value, const char* rule) {
      if (ok) return;
      out.push_back({"LineMatchParams." + std::string(field), detail::ToText(value), rule});
    };
    check(max_angle_error_rad > 0.0, "max_angle_error_rad", max_angle_error_rad, "must be > 0");
    check(max_rho_error_m > 0.0, "max_rho_error_m", max_rho_error_m, "must be > 0");
    check(min_overlap_fraction > 0.0 && min_overlap_fraction <= 1.0, "min_overlap_fraction",
          min_overlap_fraction, "must be in (0, 1]");
    check(min_points >= 0, "min_points", min_points, "must be >= 0");
    check(min_length_m >= 0.0, "min_length_m", min_length_m, "must be >= 0");
    return out;
  }

  /// Whether a ground-truth portion counts as expected under kFixed (a miss of it is a false
  /// negative).
  [[nodiscard]] bool Expected(const VisibleWall& truth) const {
    return truth.num_valid_beams >= min_points && truth.length() >= min_length_m;
  }
  /// Whether it counts as expected under `expectation`, given its ideal fit's precision.
  [[nodiscard]] bool Expected(const VisibleWall& truth, const FitPrecision& fit) const {
    if (!Expected(truth)) return false;
    if (expectation == Expectation::kFixed) return true;
    return fit.sigma_alpha_rad <= 0.5 * max_angle_error_rad &&
           fit.sigma_rho_m <= 0.5 * max_rho_error_m;
  }
};

/// One accepted detection/ground-truth pair.
struct LineMatch {
  int scan_index = 0;  ///< which scan, when results are accumulated (0 for a single scan)
  int detection = -1;  ///< index into the detections
  int truth = -1;      ///< index into the visible walls
  bool expected = true;  ///< false: the portion is below the limits, the pair is ignored
  double angle_error_rad = 0.0;  ///< |alpha_d - alpha_t|, wrapped
  double rho_error_m = 0.0;      ///< |rho_d - rho_t|
  double overlap_fraction = 0.0;
};

/// The outcome over one or many scans.
struct LineMatchResult {
  long true_positives = 0;
  long false_positives = 0;
  long false_negatives = 0;
  long ignored = 0;  ///< detections matched to, or mostly on, portions below the limits
  double sum_angle_error_rad = 0.0;  ///< over the true positives
  double sum_rho_error_m = 0.0;      ///< over the true positives
  std::vector<LineMatch> matches;    ///< true positives and ignored pairs

  /// TP / (TP + FP); 1 when nothing was detected.
  [[nodiscard]] double precision() const {
    const long n = true_positives + false_positives;
    return n > 0 ? static_cast<double>(true_positives) / static_cast<double>(n) : 1.0;
  }
  /// TP / (TP + FN), the true-positive rate; 1 when nothing was expected.
  [[nodiscard]] double recall() const {
    const long n = true_positives + false_negatives;
    return n > 0 ? static_cast<double>(true_positives) / static_cast<double>(n) : 1.0;
  }
  [[nodiscard]] double mean_angle_error_rad() const {
    return true_positives > 0 ? sum_angle_error_rad / static_cast<double>(true_positives) : 0.0;
  }
  [[nodiscard]] double mean_rho_error_m() const {
    return true_positives > 0 ? sum_rho_error_m / static_cast<double>(true_positives) : 0.0;
  }

  /// Adds the counts and errors of `scan` (one scan's result), tagging its matches with
  /// `scan_index`.
  void Accumulate(const LineMatchResult& scan, int scan_index) {
    true_positives += scan.true_positives;
    false_positives += scan.false_positives;
    false_negatives += scan.false_negatives;
    ignored += scan.ignored;
    sum_angle_error_rad += scan.sum_angle_error_rad;
    sum_rho_error_m += scan.sum_rho_error_m;
    for (LineMatch m : scan.matches) {
      m.scan_index = scan_index;
      matches.push_back(m);
    }
  }
};

/// The totals of per-scan results; matches are tagged with their position in `per_scan`.
inline LineMatchResult AccumulateLineMatches(const std::vector<LineMatchResult>& per_scan) {
  LineMatchResult total;
  for (std::size_t i = 0; i < per_scan.size(); ++i) {
    total.Accumulate(per_scan[i], static_cast<int>(i));
  }
  return total;
}

namespace detail {
/// The errors of `detection` against `truth`, or false if they do not match. A detection whose
/// normal points the other way (a line through the sensor) is compared flipped.
inline bool MatchPair(const Segment& detection, const VisibleWall& truth,
                      const LineMatchParams& params, LineMatch& m) {
  Line line = detection.line;
  double angle_error_rad = std::abs(WrapAngle(line.alpha() - truth.line.alpha()));
  if (angle_error_rad > 0.5 * kPi) {
    line = line.Flipped();
    angle_error_rad = std::abs(WrapAngle(line.alpha() - truth.line.alpha()));
  }
  m.angle_error_rad = angle_error_rad;
  m.rho_error_m = std::abs(line.rho() - truth.line.rho());
  if (m.angle_error_rad > params.max_angle_error_rad || m.rho_error_m > params.max_rho_error_m) {
    return false;
  }
  // Overlap of the two intervals projected on the true line's direction.
  const Eigen::Vector2d dir = truth.line.direction();
  const auto interval = [&dir](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return std::make_pair(std::min(dir.dot(a), dir.dot(b)), std::max(dir.dot(a), dir.dot(b)));
  };
  const auto [d_lo, d_hi] = interval(detection.start, detection.end);
  const auto [t_lo, t_hi] = interval(truth.start, truth.end);
  const double shorter_m = std::min(d_hi - d_lo, t_hi - t_lo);
  const double overlap_m = std::min(d_hi, t_hi) - std::max(d_lo, t_lo);
  if (shorter_m > 0.0) {
    m.overlap_fraction = std::max(0.0, overlap_m) / shorter_m;
  } else {  // a one-point segment or portion: inside the other or not
    m.overlap_fraction = overlap_m >= 0.0 ? 1.0 : 0.0;
  }
  return m.overlap_fraction >= params.min_overlap_fraction;
}
/// True when over half of the detection's beams lie on one portion that is not expected.
inline bool MostlyOnSmallPortion(const Segment& detection, const std::vector<VisibleWall>& truth,
                                 const std::vector<bool>& expected) {
  const int beams = detection.last_beam - detection.first_beam + 1;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (expected[k]) continue;
    const VisibleWall& t = truth[k];
    const int overlap = std::min(t.last_beam, detection.last_beam) -
                        std::max(t.first_beam, detection.first_beam) + 1;
    if (2 * overlap > beams) return true;
  }
  return false;
}

}  // namespace detail

/// Matches `detections` (sensor frame) to the ground-truth portions `truth` of the same scan.
/// Every pair within the thresholds is a candidate; candidates are taken best first (smallest
/// (angle error / max)^2 + (rho error / max)^2, ties by index), each detection and each portion
/// at most once. A detection taken by an expected portion is a TP, by a portion below the
/// limits ignored; the detections left are FPs, the expected portions left FNs.
/// `expected[t]` tells whether portion t is expected (ExpectedPortions).
/// Throws InvalidArgument for invalid params or flags not one per portion.
inline LineMatchResult MatchLines(const std::vector<Segment>& detections,
                                  const std::vector<VisibleWall>& truth,
                                  const std::vector<bool>& expected,
                                  const LineMatchParams& params) {
  ThrowIfInvalid(params.Validate());
  if (expected.size() != truth.size()) {
    throw InvalidArgument("MatchLines: " + std::to_string(expected.size()) +
                          " expected flags for " + std::to_string(truth.size()) + " portions");
  }
  std::vector<std::pair<double, LineMatch>> candidates;
  for (std::size_t d = 0; d < detections.size(); ++d) {
    for (std::size_t t = 0; t < truth.size(); ++t) {
      LineMatch m;
      if (!detail::MatchPair(detections[d], truth[t], params, m)) continue;
      m.detection = static_cast<int>(d);
      m.truth = static_cast<int>(t);
      m.expected = expected[t];
      const double ea = m.angle_error_rad / params.max_angle_error_rad;
      const double er = m.rho_error_m / params.max_rho_error_m;
      candidates.emplace_back(ea * ea + er * er, m);
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const auto& x, const auto& y) {
    return std::tie(x.first, x.second.detection, x.second.truth) <
           std::tie(y.first, y.second.detection, y.second.truth);
  });
  LineMatchResult result;
  std::vector<bool> detection_used(detections.size(), false), truth_used(truth.size(), false);
  for (const auto& [cost, m] : candidates) {
    const auto d = static_cast<std::size_t>(m.detection), t = static_cast<std::size_t>(m.truth);
    if (detection_used[d] || truth_used[t]) continue;
    detection_used[d] = truth_used[t] = true;
    result.matches.push_back(m);
    if (!m.expected) {
      ++result.ignored;
      continue;
    }
    ++result.true_positives;
    result.sum_angle_error_rad += m.angle_error_rad;
    result.sum_rho_error_m += m.rho_error_m;
  }
  // A detection left over is an FP, unless most of its beams fall on one portion that is below
  // the limits: a short wall is not expected, so its imprecise detection is not held against
  // the segmenter either (it is counted as ignored).
  for (std::size_t d = 0; d < detections.size(); ++d) {
    if (detection_used[d]) continue;
    if (detail::MostlyOnSmallPortion(detections[d], truth, expected)) {
      ++result.ignored;
    } else {
      ++result.false_positives;
    }
  }
  for (std::size_t t = 0; t < truth.size(); ++t) {
    if (!truth_used[t] && expected[t]) ++result.false_negatives;
  }
  return result;
}

/// MatchLines with the portions expected under kFixed (params.expectation must be kFixed: the
/// noise-aware expectation needs the scan, see ExpectedPortions).
inline LineMatchResult MatchLines(const std::vector<Segment>& detections,
                                  const std::vector<VisibleWall>& truth,
                                  const LineMatchParams& params = {}) {
  if (params.expectation != Expectation::kFixed) {
    throw InvalidArgument(
        "MatchLines: LineMatchParams.expectation kNoiseAware needs the expected flags of "
        "ExpectedPortions");
  }
  std::vector<bool> expected(truth.size());
  for (std::size_t t = 0; t < truth.size(); ++t) expected[t] = params.Expected(truth[t]);
  return MatchLines(detections, truth, expected, params);
}

/// Whether each visible portion of `s` is expected under params.expectation, the ideal fit's
/// precision predicted under the range noise of `sensor` (the simulator's, the truth).
inline std::vector<bool> ExpectedPortions(const SimulatedScan& s, const SimSensorParams& sensor,
                                          const LineMatchParams& params) {
  std::vector<bool> expected(s.visible_walls.size());
  for (std::size_t t = 0; t < expected.size(); ++t) {
    const VisibleWall& v = s.visible_walls[t];
    expected[t] = params.expectation == Expectation::kFixed
                      ? params.Expected(v)
                      : params.Expected(v, PredictFitPrecision(s, v, sensor));
  }
  return expected;
}

}  // namespace navmap::sim
