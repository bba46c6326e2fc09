#pragma once
/// @file
/// Whether a scan's beams lie on surfaces at all. A laser sees walls, furniture, trunks and
/// people as runs of beams whose points continue each other within Borges & Aldon's adaptive
/// breakpoint bound (params.hpp, BreakpointParams::MaxGap). Ranges that do not (a scanner
/// glitch, a corrupt record decoded as ranges, a scan of rain) break that bound between almost
/// every pair of neighbouring beams: for ranges drawn at random over [0.5, 20] m at 1 degree
/// spacing and lambda = 10 degrees, a point continues a given neighbour about 1 time in 9.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/params.hpp"
#include "navmap/segmentation/scan_points.hpp"

namespace navmap {

struct SurfaceBeams {
  long tested = 0;      ///< valid beams with a valid neighbouring beam closer than lambda
  long continuing = 0;  ///< of them, beams whose point continues a neighbour's within the bound

  /// The fraction of tested beams that continue a neighbour; 1 when none was tested (a scan
  /// of isolated returns says nothing against itself).
  [[nodiscard]] double fraction() const {
    return tested > 0 ? static_cast<double>(continuing) / static_cast<double>(tested) : 1.0;
  }
};

/// Counts, over the valid beams of `scan`, those whose point continues the point of the valid
/// beam before or after it (adjacent beams only, closer in angle than bound.lambda_rad) within
/// bound.MaxGap at the nearer of the two ranges, with the range noise the scan is segmented
/// with (RangeNoiseOf; `scratch` is for its estimate when the scan states none). The bound is
/// used even when `bound.enabled` is false (that flag is the segmenters' dropout rule).
inline SurfaceBeams CountSurfaceBeams(const Scan& scan, const BreakpointParams& bound,
                                      std::vector<double>& scratch) {
  SurfaceBeams out;
  const std::size_t n = std::min(scan.ranges_m.size(), std::min(scan.angles_rad.size(),
                                                                scan.status.size()));
  // Whether beams i and i + 1 are both valid and close enough in angle to be tested, and
  // whether the second continues the first.
  // The bound's factor and cos(dphi) are worked out again only when the spacing changes by
  // more than its rounding (evenly spaced angles differ in their last bits from pair to pair).
  double dphi_last = -1.0, factor = 0.0, cos_dphi = 1.0;
  const double noise_m = RangeNoiseOf(scan, scratch);
  const double offset_m = bound.MaxGap(0.0, 0.0, noise_m);
  auto pair = [&](std::size_t i, bool& tested) {
    tested = false;
    if (i + 1 >= n || !scan.valid(i) || !scan.valid(i + 1)) return false;
    const double dphi = std::abs(scan.angles_rad[i + 1] - scan.angles_rad[i]);
    if (!(dphi > 0.0) || dphi >= bound.lambda_rad) return false;
    tested = true;
    if (std::abs(dphi - dphi_last) > 1e-9 * dphi) {
      dphi_last = dphi;
      factor = bound.MaxGap(1.0, dphi, noise_m) - offset_m;
      cos_dphi = std::cos(dphi);
    }
    const double ra = scan.ranges_m[i], rb = scan.ranges_m[i + 1];
    const double gap = factor * std::min(ra, rb) + offset_m;
    // The squared distance of the two points (law of cosines).
    return ra * ra + rb * rb - 2.0 * ra * rb * cos_dphi <= gap * gap;
  };
  bool tested_before = false;
  bool continues_before = false;  // beam i continues beam i - 1
  for (std::size_t i = 0; i < n; ++i) {
    bool tested_after = false;
    const bool continues_after = pair(i, tested_after);
    if (scan.valid(i) && (tested_before || tested_after)) {
      ++out.tested;
      if (continues_before || continues_after) ++out.continuing;
    }
    tested_before = tested_after;
    continues_before = continues_after;
  }
  return out;
}
/// The same with a scratch buffer of its own.
inline SurfaceBeams CountSurfaceBeams(const Scan& scan, const BreakpointParams& bound) {
  std::vector<double> scratch;
  return CountSurfaceBeams(scan, bound, scratch);
}

}  // namespace navmap
