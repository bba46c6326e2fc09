#pragma once
/// @file
/// Line Tracking (paper section 4, Fig. 5). A least-squares line is updated point by point in
/// O(1) (Welford moments); the segment ends at n-1 when point n is farther than the
/// range-adaptive threshold from the line fitted to the points so far, and a new segment starts
/// at n. A gap beyond the adaptive breakpoint bound also ends it. The first `seed_points` of a
/// segment are taken without the test, since a line through two noisy points has no direction.

#include "navmap/geometry/line_fit.hpp"
#include "navmap/segmentation/successive.hpp"

namespace navmap {

class LtRule {
 public:
  using Params = LtParams;
  static constexpr bool kStateless = false;  // Accept updates the moments of the run
  explicit LtRule(const LtParams& p) : p_(p) {}

  void Prepare(const ScanPoints& pts) {
    gap_ = GapBound::For(p_.breakpoint, pts.dphi_rad, pts.sigma_m);
    distance_ = ScanThreshold::For(p_.distance, pts.sigma_m);
  }
  void Start(const ScanPoints& pts, int i) {
    moments_.Clear();
    moments_.Add(pts.xy[static_cast<std::size_t>(i)]);
  }
  bool Accept(const ScanPoints& pts, int i) {
    if (gap_.Breaks(pts, i)) return false;
    const auto k = static_cast<std::size_t>(i);
    if (moments_.count() >= p_.seed_points &&
        moments_.FartherThan(pts.xy[k], distance_.At(pts.range_m[k]))) {
      return false;
    }
    moments_.Add(pts.xy[k]);
    return true;
  }
  [[nodiscard]] const PostParams& post() const { return p_.post; }
  [[nodiscard]] const RangeThreshold& trim_threshold() const { return p_.distance; }

 private:
  LtParams p_;
  GapBound gap_;
  ScanThreshold distance_;
  LineMoments moments_;
};

using LtSegmenter = SuccessiveSegmenter<LtRule>;

}  // namespace navmap
