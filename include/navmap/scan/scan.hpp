#pragma once
/// @file
/// One 2D laser scan in the sensor frame: ranges, beam angles, the validity of each beam, its
/// timestamp, the robot's odometry pose if the log has one, and the sensor model.
/// Frames: the sensor frame has x forward, y to the left, angles counter-clockwise from x.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "navmap/error.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/limits.hpp"

namespace navmap {

/// What the scanner can measure.
struct SensorModel {
  double angular_resolution_rad = 0.0;  ///< angle between successive beams, > 0
  double min_range_m = 0.0;             ///< readings below are invalid
  double max_range_m = 80.0;            ///< readings at or above are "no return"
  double range_noise_m = 0.05;          ///< 1-sigma range noise, > 0
  /// How the range noise grows with range [m/m]: the least g for which
  /// sqrt(range_noise_m² + (g r)²) reaches the noise of every range band (RangeNoiseGrowth).
  /// IEPF's and LT's thresholds then grow by at most 3 g per metre (ScanThreshold). < 0: not
  /// known; they grow as their parameters say (RangeThreshold::per_range, the paper's).
  double range_noise_per_m = -1.0;
};

/// Why a beam is unusable.
enum class BeamStatus : std::uint8_t {
  kValid = 0,
  kNotFinite,   ///< NaN or infinity
  kNonPositive, ///< 0 or negative: no return on many scanners
  kBelowMin,    ///< below SensorModel::min_range_m
  kMaxRange,    ///< at or beyond SensorModel::max_range_m, or limits::kMaxRangeM: no return
};

/// The status of a reading. One beyond limits::kMaxRangeM is "no return" whatever the sensor
/// model says: no 2D scanner measures that far, so it is a code or an overflow, not an echo.
inline BeamStatus ClassifyBeam(double range_m, const SensorModel& sensor) {
  if (!std::isfinite(range_m)) return BeamStatus::kNotFinite;
  if (range_m <= 0.0) return BeamStatus::kNonPositive;
  if (range_m < sensor.min_range_m) return BeamStatus::kBelowMin;
  if (range_m >= sensor.max_range_m || range_m > limits::kMaxRangeM) return BeamStatus::kMaxRange;
  return BeamStatus::kValid;
}

/// Counts of unusable beams, by reason.
struct BeamCounts {
  long not_finite = 0;
  long non_positive = 0;
  long below_min = 0;
  long max_range = 0;

  void Count(BeamStatus s) {
    switch (s) {
      case BeamStatus::kNotFinite: ++not_finite; break;
      case BeamStatus::kNonPositive: ++non_positive; break;
      case BeamStatus::kBelowMin: ++below_min; break;
      case BeamStatus::kMaxRange: ++max_range; break;
      case BeamStatus::kValid: break;
    }
  }
  [[nodiscard]] long total() const { return not_finite + non_positive + below_min + max_range; }
  BeamCounts& operator+=(const BeamCounts& o) {
    not_finite += o.not_finite;
    non_positive += o.non_positive;
    below_min += o.below_min;
    max_range += o.max_range;
    return *this;
  }
};

struct Scan {
  std::vector<double> ranges_m;       ///< one per beam
  std::vector<double> angles_rad;     ///< beam angles in the sensor frame, increasing
  std::vector<BeamStatus> status;     ///< validity of each beam, see ClassifyBeam
  double stamp_s = 0.0;               ///< acquisition time (log time, seconds)
  std::optional<Pose2> T_odom_robot;  ///< odometry pose of the robot, if the log has one
  Pose2 T_robot_sensor;               ///< mounting of the sensor on the robot
  SensorModel sensor;
  std::string source;                 ///< e.g. "FLASER", "CObservation2DRangeScan"

  [[nodiscard]] std::size_t size() const { return ranges_m.size(); }
  [[nodiscard]] bool valid(std::size_t i) const { return status[i] == BeamStatus::kValid; }
  /// The Cartesian point of beam i in the sensor frame.
  [[nodiscard]] Eigen::Vector2d Point(std::size_t i) const {
    return {ranges_m[i] * std::cos(angles_rad[i]), ranges_m[i] * std::sin(angles_rad[i])};
  }

  /// Builds a scan with evenly spaced beams, classifying every range with `sensor`.
  /// If sensor.angular_resolution_rad is 0 it is set to `increment_rad`.
  static Scan FromUniform(double start_angle_rad, double increment_rad,
                          std::vector<double> ranges_m, SensorModel sensor) {
    Scan scan;
    if (sensor.angular_resolution_rad <= 0.0) sensor.angular_resolution_rad = std::abs(increment_rad);
    scan.sensor = sensor;
    scan.ranges_m = std::move(ranges_m);
    scan.angles_rad.resize(scan.ranges_m.size());
    scan.status.resize(scan.ranges_m.size());
    for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
      scan.angles_rad[i] = start_angle_rad + static_cast<double>(i) * increment_rad;
      scan.status[i] = ClassifyBeam(scan.ranges_m[i], sensor);
    }
    return scan;
  }

  /// Re-classifies every beam against the current sensor model.
  void Classify() {
    status.resize(ranges_m.size());
    for (std::size_t i = 0; i < ranges_m.size(); ++i) status[i] = ClassifyBeam(ranges_m[i], sensor);
  }

  /// True when the scan is safe to process as it is: an angle and a status for every range,
  /// every valid beam with an angle within two turns and a range in (0, limits::kMaxRangeM], the
  /// angles of the valid beams increasing strictly with the beam index, poses within
  /// limits::kMaxCoordinateM and kMaxHeadingRad. The readers only return such scans.
  [[nodiscard]] bool Consistent() const {
    if (!PoseWithinLimits(T_robot_sensor) || (T_odom_robot && !PoseWithinLimits(*T_odom_robot))) {
      return false;
    }
    return CommonCase() || Inconsistency().empty();
  }

  /// What makes the scan not Consistent() (the first rule broken, naming the beam or the pose and
  /// its values), or "" when it is.
  [[nodiscard]] std::string Inconsistency() const {
    const std::size_t n = ranges_m.size();
    if (angles_rad.size() != n || status.size() != n) {
      return "Scan: " + std::to_string(angles_rad.size()) + " angles and " +
             std::to_string(status.size()) + " statuses for " + std::to_string(n) +
             " ranges (one of each per beam)";
    }
    if (!PoseWithinLimits(T_robot_sensor)) {
      return "Scan: " + PoseProblem("T_robot_sensor", T_robot_sensor);
    }
    if (T_odom_robot && !PoseWithinLimits(*T_odom_robot)) {
      return "Scan: " + PoseProblem("T_odom_robot", *T_odom_robot);
    }
    const std::size_t none = n;  // no valid beam yet
    std::size_t previous = none;
    for (std::size_t i = 0; i < n; ++i) {
      if (status[i] != BeamStatus::kValid) continue;
      if (!BeamWithinLimits(i)) {
        return "Scan: valid beam " + std::to_string(i) + " (angle " + Number(angles_rad[i]) +
               " rad, range " + Number(ranges_m[i]) +
               " m) needs an angle within two turns (|angle| <= 2 limits::kMaxFieldOfViewRad) "
               "and a range in (0, limits::kMaxRangeM]";
      }
      if (previous != none && !(angles_rad[i] > angles_rad[previous])) {
        return "Scan: the angle of valid beam " + std::to_string(i) + " (" + Number(angles_rad[i]) +
               " rad) is not above that of valid beam " + std::to_string(previous) + " (" +
               Number(angles_rad[previous]) + " rad): beam angles must increase with the index";
      }
      previous = i;
    }
    return {};
  }

  /// Makes the scan Consistent(): ranges and angles cut to the shorter of the two, missing
  /// statuses classified, valid beams with an angle or a range beyond the limits made invalid
  /// (a range beyond kMaxRangeM: kMaxRange; otherwise kNotFinite), odometry beyond the limits
  /// dropped, a mounting beyond them set to identity.
  /// Returns how many beams and poses it changed. It does not reorder beams: a scan whose valid
  /// beams' angles do not increase stays not Consistent() (see ConsistentScan).
  long Sanitize() {
    long changed = 0;
    const std::size_t n = std::min(ranges_m.size(), angles_rad.size());
    changed += static_cast<long>(ranges_m.size() + angles_rad.size() - 2 * n);
    ranges_m.resize(n);
    angles_rad.resize(n);
    for (std::size_t i = status.size(); i < n; ++i) status.push_back(ClassifyBeam(ranges_m[i], sensor));
    status.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (status[i] != BeamStatus::kValid || BeamWithinLimits(i)) continue;
      const bool far = std::isfinite(ranges_m[i]) && ranges_m[i] > limits::kMaxRangeM;
      status[i] = far && std::fabs(angles_rad[i]) <= 2.0 * limits::kMaxFieldOfViewRad
                      ? BeamStatus::kMaxRange
                      : BeamStatus::kNotFinite;
      ++changed;
    }
    if (T_odom_robot && !PoseWithinLimits(*T_odom_robot)) {
      T_odom_robot.reset();
      ++changed;
    }
    if (!PoseWithinLimits(T_robot_sensor)) {
      T_robot_sensor = Pose2();
      ++changed;
    }
    return changed;
  }

  /// Whether a pose is finite, within limits::kMaxCoordinateM and kMaxHeadingRad.
  [[nodiscard]] static bool PoseWithinLimits(const Pose2& T_a_b) {
    return limits::Within(T_a_b.x(), limits::kMaxCoordinateM) &&
           limits::Within(T_a_b.y(), limits::kMaxCoordinateM) &&
           limits::Within(T_a_b.theta(), limits::kMaxHeadingRad);
  }

 private:
  /// True for the common consistent scan, without a branch per beam: an angle and a status for
  /// every range, every angle above the one before (then the valid beams' increase too), the
  /// first and the last within two turns (then all are), and the ranges of the valid beams in
  /// (0, kMaxRangeM]. False decides nothing (e.g. a NaN angle of an invalid beam): the caller
  /// then asks Inconsistency(), beam by beam. The poses are not looked at.
  [[nodiscard]] bool CommonCase() const {
    const std::size_t n = ranges_m.size();
    if (angles_rad.size() != n || status.size() != n || n == 0) return false;
    const double* a = angles_rad.data();
    const double* r = ranges_m.data();
    const double max_angle = 2.0 * limits::kMaxFieldOfViewRad;
    if (!(std::fabs(a[0]) <= max_angle && std::fabs(a[n - 1]) <= max_angle)) return false;
    // A range out of (0, kMaxRangeM] (NaN included) matters only at a valid beam.
    const auto range_bad = [&](std::size_t i) {
      return status[i] == BeamStatus::kValid && !(r[i] > 0.0 && r[i] <= limits::kMaxRangeM);
    };
    std::size_t i = 0;
    bool bad = false;
#if defined(__SSE2__)
    const __m128d zero = _mm_setzero_pd(), max_range = _mm_set1_pd(limits::kMaxRangeM);
    __m128d not_rising = _mm_setzero_pd();
    for (; i + 2 < n && !bad; i += 2) {
      // angles i + 1, i + 2 against i, i + 1; ranges i, i + 1
      const __m128d lo = _mm_loadu_pd(a + i), hi = _mm_loadu_pd(a + i + 1);
      not_rising = _mm_or_pd(not_rising, _mm_cmpngt_pd(hi, lo));
      const __m128d ri = _mm_loadu_pd(r + i);
      const int out = _mm_movemask_pd(_mm_or_pd(_mm_cmpngt_pd(ri, zero), _mm_cmpnle_pd(ri, max_range)));
      if (out != 0) bad = ((out & 1) != 0 && range_bad(i)) || ((out & 2) != 0 && range_bad(i + 1));
    }
    if (_mm_movemask_pd(not_rising) != 0) return false;
#endif
    for (; i < n && !bad; ++i) bad = range_bad(i) || (i + 1 < n && !(a[i + 1] > a[i]));
    return !bad;
  }

  static std::string Number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", v);
    return text;
  }
  static std::string PoseProblem(const char* name, const Pose2& T_a_b) {
    return std::string(name) + " (" + Number(T_a_b.x()) + ", " + Number(T_a_b.y()) + ", " +
           Number(T_a_b.theta()) +
           ") is not finite or beyond limits::kMaxCoordinateM / limits::kMaxHeadingRad";
  }
  /// A beam's angle lies within two turns of the x axis (a field of view of at most
  /// limits::kMaxFieldOfViewRad that starts within one), its range in (0, kMaxRangeM].
  [[nodiscard]] bool BeamWithinLimits(std::size_t i) const {
    return std::fabs(angles_rad[i]) <= 2.0 * limits::kMaxFieldOfViewRad && ranges_m[i] > 0.0 &&
           ranges_m[i] <= limits::kMaxRangeM;
  }
};

/// The rule at the API edge (Segmenter::Run, IncrementalMapper::Process, Correlator::Match):
/// - a Consistent() scan is processed as it is (the readers only return such scans);
/// - otherwise a copy (`copy`) is Sanitize()d and processed, and `sanitized` is what Sanitize
///   changed: what it repairs (ranges and angles of different lengths, missing statuses, valid
///   beams with a non-finite or far angle or a range beyond limits::kMaxRangeM, poses beyond the
///   limits) is bad sensor data, set aside and counted, never thrown;
/// - what it cannot repair (valid beams whose angles do not increase with the index) is a
///   caller's error: InvalidArgument naming the two beams and their angles.
/// Returns `scan` or `copy`.
inline const Scan& ConsistentScan(const Scan& scan, Scan& copy, long& sanitized) {
  sanitized = 0;
  if (scan.Consistent()) return scan;
  copy = scan;
  sanitized = copy.Sanitize();
  if (std::string why = copy.Inconsistency(); !why.empty()) throw InvalidArgument(why);
  return copy;
}

}  // namespace navmap
