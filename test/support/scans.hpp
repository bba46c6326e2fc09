#pragma once
// Hand-built scans for segmenter tests: a sensor at the origin looking at straight walls.

#include <cmath>
#include <limits>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/scan/scan.hpp"

namespace navmap::test {

/// A SICK-like 361-beam scan over 180 deg of the inside of an axis-aligned box:
/// x = `ahead_m` in front, y = +/-`side_m` to the sides. Corners at beams 113 and 247 for the
/// default box.
inline Scan BoxScan(double ahead_m = 3.0, double side_m = 2.0, double sigma_m = 0.01) {
  std::vector<double> r(361);
  for (int i = 0; i < 361; ++i) {
    const double a = -kPi / 2 + i * kPi / 360;
    const double c = std::cos(a), s = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    if (c > 1e-12) best = std::min(best, ahead_m / c);
    if (s > 1e-12) best = std::min(best, side_m / s);
    if (s < -1e-12) best = std::min(best, -side_m / s);
    r[static_cast<std::size_t>(i)] = best;
  }
  SensorModel sm;
  sm.max_range_m = 50.0;
  sm.range_noise_m = sigma_m;
  return Scan::FromUniform(-kPi / 2, kPi / 360, r, sm);
}

}  // namespace navmap::test
