#pragma once
/// @file
/// Pre-processing shared by the segmenters: the scan's valid beams as Cartesian points in the
/// sensor frame (the paper's t_pre). The cos/sin table is cached and reused while successive
/// scans share their beam angles, as scans of one scanner do.

#include <Eigen/Core>
#include <cmath>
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
    if (scan.angles_rad != angles_) {
      angles_ = scan.angles_rad;
      cos_.resize(n);
      sin_.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        cos_[i] = std::cos(angles_[i]);
        sin_[i] = std::sin(angles_[i]);
      }
    }
    points_.xy.resize(n);
    points_.range_m.assign(scan.ranges_m.begin(), scan.ranges_m.end());
    points_.valid.resize(n);
    points_.invalid = BeamCounts{};
    points_.dphi_rad = scan.sensor.angular_resolution_rad;
    if (points_.dphi_rad <= 0.0 && n > 1) points_.dphi_rad = std::abs(angles_[1] - angles_[0]);
    points_.sigma_m = scan.sensor.range_noise_m;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = scan.ranges_m[i];
      points_.xy[i] = {r * cos_[i], r * sin_[i]};
      const bool ok = scan.status[i] == BeamStatus::kValid;
      points_.valid[i] = ok ? 1 : 0;
      if (!ok) points_.invalid.Count(scan.status[i]);
    }
    return points_;
  }

  [[nodiscard]] const ScanPoints& points() const { return points_; }

 private:
  std::vector<double> angles_, cos_, sin_;
  ScanPoints points_;
};

}  // namespace navmap
