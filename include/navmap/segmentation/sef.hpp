#pragma once
/// @file
/// Successive Edge Following (paper section 4, Fig. 4). SEF works on the ranges: a segment is
/// completed where the difference between a range and the next exceeds a threshold that grows
/// with the range (section 5), or, with JumpRule::kBorgesAldon, where the gap between the two
/// points exceeds the adaptive breakpoint bound. Each run is then refitted by least squares.
///
///   navmap::SefSegmenter sef;                      // batch
///   navmap::SegmentationResult r = sef.Run(scan);
///   sef.Begin(scan.sensor);                        // successive: push beams as they arrive
///   if (auto seg = sef.Push(range_m, angle_rad)) { ... }  // ... and sef.End() at the end

#include <algorithm>
#include <cmath>

#include "navmap/segmentation/successive.hpp"

namespace navmap {

class SefRule {
 public:
  using Params = SefParams;
  explicit SefRule(const SefParams& p) : p_(p) {}

  void Prepare(const ScanPoints& pts) { gap_ = GapBound::For(p_.breakpoint, pts.dphi_rad, pts.sigma_m); }
  void Start(const ScanPoints& /*pts*/, int /*i*/) {}
  [[nodiscard]] bool Accept(const ScanPoints& pts, int i) const {
    if (p_.rule == JumpRule::kBorgesAldon) return !gap_.Breaks(pts, i);
    const double r0 = pts.range_m[static_cast<std::size_t>(i - 1)];
    const double r1 = pts.range_m[static_cast<std::size_t>(i)];
    return std::abs(r1 - r0) <= p_.jump.At(std::min(r0, r1), pts.sigma_m);
  }
  [[nodiscard]] const PostParams& post() const { return p_.post; }
  /// SEF has no line threshold: mixed pixels are judged by the noise bound alone.
  [[nodiscard]] const RangeThreshold& trim_threshold() const { return kNoThreshold; }

 private:
  static inline const RangeThreshold kNoThreshold{1e-9, 0.0, 0.0};
  SefParams p_;
  GapBound gap_;
};

using SefSegmenter = SuccessiveSegmenter<SefRule>;

}  // namespace navmap
