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
  static constexpr bool kStateless = true;  // Accept(i) looks at beams i-1 and i alone
  explicit SefRule(const SefParams& p) : p_(p) {}

  void Prepare(const ScanPoints& pts) {
    gap_ = GapBound::For(p_.breakpoint, pts.dphi_rad, pts.sigma_m);
    jump_ = ScanThreshold::For(p_.jump, pts.sigma_m);
    borges_aldon_ = p_.rule == JumpRule::kBorgesAldon;
  }
  void Start(const ScanPoints& /*pts*/, int /*i*/) {}
  [[nodiscard]] bool Accept(const ScanPoints& pts, int i) const {
    if (borges_aldon_) return !gap_.Breaks(pts, i);
    return SmallJump(pts.range_m.data(), i);
  }
  /// link[i] = valid[i-1] && valid[i] && Accept(i) for every i in [1, size) at once (a loop
  /// that vectorises): SEF looks at beams i-1 and i alone.
  void LinkAll(const ScanPoints& pts, unsigned char* link) const {
    const unsigned char* valid = pts.valid.data();
    const int n = pts.size();
    if (borges_aldon_) {
      GapLinks(pts, gap_, link);
      return;
    }
    const double* range_m = pts.range_m.data();
    for (int i = 1; i < n; ++i) {
      const bool both = (valid[i - 1] != 0) & (valid[i] != 0);
      link[i] = static_cast<unsigned char>(both & SmallJump(range_m, i));
    }
  }
  [[nodiscard]] const PostParams& post() const { return p_.post; }
  /// SEF has no line threshold: mixed pixels are judged by the noise bound alone.
  [[nodiscard]] const RangeThreshold& trim_threshold() const { return kNoThreshold; }

 private:
  // The range-difference rule between beams i-1 and i.
  [[nodiscard]] bool SmallJump(const double* range_m, int i) const {
    const double r0 = range_m[i - 1], r1 = range_m[i];
    return std::abs(r1 - r0) <= jump_.At(std::min(r0, r1));
  }

  static inline const RangeThreshold kNoThreshold{1e-9, 0.0, 0.0};
  SefParams p_;
  GapBound gap_;
  ScanThreshold jump_;
  bool borges_aldon_ = false;
};

using SefSegmenter = SuccessiveSegmenter<SefRule>;

}  // namespace navmap
