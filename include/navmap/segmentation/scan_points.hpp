#pragma once
/// @file
/// Pre-processing shared by the segmenters: the scan's valid beams as Cartesian points in the
/// sensor frame (the paper's t_pre). The cos/sin table is cached and reused while successive
/// scans share their beam angles, as scans of one scanner do.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "navmap/scan/scan.hpp"

namespace navmap {

/// Inclusive range of beam indices [first, last].
struct BeamRange {
  int first = 0;
  int last = -1;
  [[nodiscard]] int size() const { return last - first + 1; }
};

struct ScanPoints {
  std::vector<Eigen::Vector2d> xy;  ///< Cartesian point of each beam (meaningless if invalid)
  std::vector<double> range_m;      ///< range of each beam
  std::vector<unsigned char> valid; ///< 1 where the beam is valid
  double dphi_rad = 0.0;            ///< beam spacing
  double sigma_m = 0.05;            ///< range noise of the sensor
  BeamCounts invalid;               ///< invalid beams, by reason

  [[nodiscard]] int size() const { return static_cast<int>(xy.size()); }
};

/// Converts scans to ScanPoints, keeping the trigonometric table of the last beam layout.
class ScanPreprocessor {
 public:
  const ScanPoints& Run(const Scan& scan) {
    const std::size_t n = scan.size();
    points_.xy.resize(n);
    points_.range_m.resize(n);
    points_.valid.resize(n);
    // The table is checked against the scan's angles while it is used (one pass over the
    // scan's memory instead of two); if they differ it is rebuilt and the points redone.
    const bool same_size = scan.angles_rad.size() == angles_.size() && angles_.size() == n;
    if (!same_size || !Convert(scan, same_size)) {
      BuildTable(scan.angles_rad);
      Convert(scan, false);
    }
    points_.dphi_rad = scan.sensor.angular_resolution_rad;
    if (points_.dphi_rad <= 0.0 && n > 1) points_.dphi_rad = std::abs(angles_[1] - angles_[0]);
    points_.sigma_m = scan.sensor.range_noise_m;
    CountInvalid(scan.status.data(), n);
    return points_;
  }

  [[nodiscard]] const ScanPoints& points() const { return points_; }

 private:
  // The points (r cos, r sin), as Scan::Point, two beams a step (the ranges move in pairs).
  // With `check`, also whether the scan's angles have the table's bits (equal bits give an
  // equal table); returns false if they do not.
  bool Convert(const Scan& scan, bool check) {
    const std::size_t n = scan.size();
    const double* r = scan.ranges_m.data();
    const Eigen::Vector2d* cs = cos_sin_.data();
    Eigen::Vector2d* xy = points_.xy.data();
    double* range = points_.range_m.data();
    const double* angles = check ? scan.angles_rad.data() : nullptr;
    const double* cached = angles_.data();
    std::uint64_t differ = 0;
    std::size_t i = 0;
    for (; i + 1 < n; i += 2) {
      const double r0 = r[i], r1 = r[i + 1];
      xy[i] = r0 * cs[i];
      xy[i + 1] = r1 * cs[i + 1];
      range[i] = r0;
      range[i + 1] = r1;
      if (check) {
        differ |= (Bits(angles[i]) ^ Bits(cached[i])) | (Bits(angles[i + 1]) ^ Bits(cached[i + 1]));
      }
    }
    for (; i < n; ++i) {
      range[i] = r[i];
      xy[i] = r[i] * cs[i];
      if (check) differ |= Bits(angles[i]) ^ Bits(cached[i]);
    }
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
  // The valid flags and the invalid beams by reason, without a branch per beam: blocks of up to
  // 255 beams are counted in byte counters, so that the loop vectorises (BeamStatus is a byte).
  void CountInvalid(const BeamStatus* status, std::size_t n) {
    using Byte = unsigned char;
    const auto* s = reinterpret_cast<const Byte*>(status);
    Byte* valid = points_.valid.data();
    constexpr auto kValid = static_cast<Byte>(BeamStatus::kValid);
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
        valid[i] = static_cast<Byte>(v == kValid);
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
    points_.invalid = counts;
  }

  std::vector<double> angles_;
  std::vector<Eigen::Vector2d> cos_sin_;  ///< (cos, sin) of each beam angle
  ScanPoints points_;
};

}  // namespace navmap
