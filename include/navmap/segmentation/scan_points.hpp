#pragma once
/// @file
/// Pre-processing shared by the segmenters: the scan's valid beams as Cartesian points in the
/// sensor frame (the paper's t_pre). The segmenters work on these points only, so a dropout
/// (an invalid beam between two valid ones) is simply absent from their view; each point keeps
/// its beam index, so that the rules can see how many beams lie between two points. The cos/sin
/// table is cached and reused while successive scans share their beam angles, as scans of one
/// scanner do.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "navmap/scan/range_noise.hpp"
#include "navmap/scan/scan.hpp"

namespace navmap {

/// Inclusive range of beam indices [first, last]. The candidates of the segmenters start and end
/// at valid beams; invalid beams between (bridged dropouts) are not points of them.
struct BeamRange {
  int first = 0;
  int last = -1;
  [[nodiscard]] int size() const { return last - first + 1; }
};

/// Inclusive range of point indices [first, last] (ScanPoints order: the valid beams).
struct PointRange {
  int first = 0;
  int last = -1;
  [[nodiscard]] int size() const { return last - first + 1; }
};

/// The valid beams of a scan as points, in beam order.
struct ScanPoints {
  std::vector<Eigen::Vector2d> xy;  ///< Cartesian point of each valid beam, sensor frame [m]
  std::vector<double> range_m;      ///< its range [m]
  std::vector<int> beam;            ///< its beam index (increasing)
  std::vector<int> dropouts;        ///< the points j >= 1 with invalid beams between j-1 and j
  int num_beams = 0;                ///< beams of the scan, valid or not
  double dphi_rad = 0.0;            ///< beam spacing
  double range_noise_m = 0.05;      ///< range noise of the sensor [m]
  double range_noise_per_m = -1.0;  ///< its growth with range [m/m]; < 0: not known
  BeamCounts invalid;               ///< invalid beams, by reason

  /// The number of points (valid beams).
  [[nodiscard]] int size() const { return static_cast<int>(xy.size()); }
  /// The points of the valid beams among beams [r.first, r.last] (empty if there are none).
  [[nodiscard]] PointRange PointsOf(BeamRange r) const {
    const auto first = std::lower_bound(beam.begin(), beam.end(), r.first);
    const auto end = std::upper_bound(first, beam.end(), r.last);
    return {static_cast<int>(first - beam.begin()), static_cast<int>(end - beam.begin()) - 1};
  }
  /// The beams from the first to the last point of a non-empty r.
  [[nodiscard]] BeamRange BeamsOf(PointRange r) const {
    return {beam[static_cast<std::size_t>(r.first)], beam[static_cast<std::size_t>(r.last)]};
  }
};

/// The range noise used when neither the scan states it nor its data give an estimate [m].
inline constexpr double kFallbackRangeNoiseM = 0.01;

/// The range noise a scan is segmented with [m]: the one its sensor model states; when it states
/// none, an estimate from this scan's data (range_noise.hpp); for a scan too small or too
/// cluttered for an estimate, kFallbackRangeNoiseM.
inline double RangeNoiseOf(const Scan& scan, std::vector<double>& scratch) {
  if (scan.sensor.range_noise_m > 0.0) return scan.sensor.range_noise_m;
  const double estimate = EstimateRangeNoise(scan, scratch);
  return estimate > 0.0 ? estimate : kFallbackRangeNoiseM;
}

/// The growth of the range noise a scan is segmented with [m/m]: the sensor model's when it
/// states its noise, else not known (< 0): one scan holds too few far triples to estimate it.
inline double RangeNoiseGrowthOf(const SensorModel& sensor) {
  return sensor.range_noise_m > 0.0 ? sensor.range_noise_per_m : -1.0;
}

/// Converts scans to ScanPoints, keeping the trigonometric table of the last beam layout.
class ScanPreprocessor {
 public:
  const ScanPoints& Run(const Scan& scan) {
    const std::size_t n = scan.size();
    points_.xy.resize(n);  // room for every beam; cut to the valid ones below
    points_.range_m.resize(n);
    points_.beam.resize(n);
    points_.dropouts.resize(n + 1);
    // The table is checked against the scan's angles while it is used (one pass over the
    // scan's memory instead of two); if they differ it is rebuilt and the points redone.
    const bool same_size = scan.angles_rad.size() == angles_.size() && angles_.size() == n;
    if (!same_size || !Convert(scan, same_size)) {
      BuildTable(scan.angles_rad);
      Convert(scan, false);
    }
    points_.num_beams = static_cast<int>(n);
    points_.dphi_rad = scan.sensor.angular_resolution_rad;
    if (points_.dphi_rad <= 0.0 && n > 1) points_.dphi_rad = std::abs(angles_[1] - angles_[0]);
    points_.range_noise_m = RangeNoiseOf(scan, scratch_);
    points_.range_noise_per_m = RangeNoiseGrowthOf(scan.sensor);
    points_.invalid = CountInvalid(scan.status.data(), n);
    return points_;
  }

  [[nodiscard]] const ScanPoints& points() const { return points_; }

 private:
  static constexpr std::size_t kBlock = 8;
  static_assert(static_cast<unsigned char>(BeamStatus::kValid) == 0 && sizeof(BeamStatus) == 1,
                "Convert reads the status bytes as zero for valid");

  // The points (r cos, r sin) of the valid beams. Eight beams at a time: when all are valid
  // (nearly always) they are copied as they are; otherwise each beam is written to the next
  // free slot, which only a valid beam keeps (no branch per beam). With `check`, also whether
  // the scan's angles have the table's bits (equal bits give an equal table); returns false if
  // they do not.
  bool Convert(const Scan& scan, bool check) {
    const std::size_t n = scan.size();
    const double* r = scan.ranges_m.data();
    const auto* status = reinterpret_cast<const unsigned char*>(scan.status.data());
    const Eigen::Vector2d* cs = cos_sin_.data();
    Eigen::Vector2d* xy = points_.xy.data();
    double* range = points_.range_m.data();
    int* beam = points_.beam.data();
    int* dropouts = points_.dropouts.data();
    const double* angles = check ? scan.angles_rad.data() : nullptr;
    const double* cached = angles_.data();
    std::uint64_t differ = 0;
    std::size_t k = 0, num_dropouts = 0;
    bool after_invalid = false;  // the beam before was invalid
    // Beam i to slot k, kept (k advanced) if valid; a point after invalid beams is a dropout's.
    const auto compact = [&](std::size_t i) {
      const bool valid = status[i] == 0;  // BeamStatus::kValid
      xy[k] = r[i] * cs[i];
      range[k] = r[i];
      beam[k] = static_cast<int>(i);
      dropouts[num_dropouts] = static_cast<int>(k);
      num_dropouts += valid && after_invalid && k > 0 ? 1 : 0;
      after_invalid = !valid;
      k += valid ? 1 : 0;
    };
    std::size_t i = 0;
    for (; i + kBlock <= n; i += kBlock) {
      std::uint64_t word;
      std::memcpy(&word, status + i, sizeof word);
      if (word == 0 && !after_invalid) {  // eight valid beams after a valid one
        std::memcpy(range + k, r + i, kBlock * sizeof(double));
        for (std::size_t b = 0; b < kBlock; ++b) {
          xy[k + b] = r[i + b] * cs[i + b];
          beam[k + b] = static_cast<int>(i + b);
        }
        k += kBlock;
      } else {
        for (std::size_t b = i; b < i + kBlock; ++b) compact(b);
      }
      if (check) {
        for (std::size_t b = i; b < i + kBlock; ++b) differ |= Bits(angles[b]) ^ Bits(cached[b]);
      }
    }
    for (; i < n; ++i) {
      compact(i);
      if (check) differ |= Bits(angles[i]) ^ Bits(cached[i]);
    }
    points_.xy.resize(k);
    points_.range_m.resize(k);
    points_.beam.resize(k);
    points_.dropouts.resize(num_dropouts);
    return differ == 0;
  }
  static std::uint64_t Bits(double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  }
  void BuildTable(const std::vector<double>& angles) {
    angles_ = angles;
    cos_sin_.resize(angles.size());
    for (std::size_t i = 0; i < angles.size(); ++i) {
      cos_sin_[i] = {std::cos(angles[i]), std::sin(angles[i])};
    }
  }
  // The invalid beams by reason, without a branch per beam: blocks of up to 255 beams are
  // counted in byte counters, so that the loop vectorises (BeamStatus is a byte).
  static BeamCounts CountInvalid(const BeamStatus* status, std::size_t n) {
    using Byte = unsigned char;
    const auto* s = reinterpret_cast<const Byte*>(status);
    constexpr auto kNotFinite = static_cast<Byte>(BeamStatus::kNotFinite);
    constexpr auto kNonPositive = static_cast<Byte>(BeamStatus::kNonPositive);
    constexpr auto kBelowMin = static_cast<Byte>(BeamStatus::kBelowMin);
    constexpr auto kMaxRange = static_cast<Byte>(BeamStatus::kMaxRange);
    BeamCounts counts;
    for (std::size_t begin = 0; begin < n; begin += 255) {
      const std::size_t end = std::min(n, begin + 255);
      Byte not_finite = 0, non_positive = 0, below_min = 0, max_range = 0;
      for (std::size_t i = begin; i < end; ++i) {
        const Byte v = s[i];
        not_finite = static_cast<Byte>(not_finite + (v == kNotFinite));
        non_positive = static_cast<Byte>(non_positive + (v == kNonPositive));
        below_min = static_cast<Byte>(below_min + (v == kBelowMin));
        max_range = static_cast<Byte>(max_range + (v == kMaxRange));
      }
      counts.not_finite += not_finite;
      counts.non_positive += non_positive;
      counts.below_min += below_min;
      counts.max_range += max_range;
    }
    return counts;
  }

  std::vector<double> angles_;
  std::vector<Eigen::Vector2d> cos_sin_;  ///< (cos, sin) of each beam angle
  std::vector<double> scratch_;           ///< for the range noise estimate
  ScanPoints points_;
};

}  // namespace navmap
