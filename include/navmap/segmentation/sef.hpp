#pragma once
/// @file
/// Successive Edge Following (paper section 4, Fig. 4). SEF works on the ranges: a segment is
/// completed where the difference between a range and the next exceeds a threshold that grows
/// with the range (section 5), or, with JumpRule::kBorgesAldon, where the gap between the two
/// points exceeds the adaptive breakpoint bound. Invalid beams between two points end the
/// segment only if the gap across them exceeds the breakpoint bound (GapBound); otherwise the
/// rule compares the two points as if the invalid beams were not there. Each run is then
/// refitted by least squares.
///
///   navmap::SefSegmenter sef;                      // batch
///   navmap::SegmentationResult r = sef.Run(scan);
///   sef.Begin(scan.sensor);                        // successive: push beams as they arrive
///   if (auto seg = sef.Push(range_m, angle_rad)) { ... }
///   while (auto seg = sef.End()) { ... }           // at the end of the scan

#include <algorithm>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "navmap/segmentation/successive.hpp"

namespace navmap {

class SefRule {
 public:
  using Params = SefParams;
  static constexpr bool kStateless = true;  // Accept(j) looks at points j-1 and j alone
  explicit SefRule(const SefParams& p) : p_(p) {}

  void Prepare(const ScanPoints& pts) {
    borges_aldon_ = p_.rule == JumpRule::kBorgesAldon;
    // The range-difference rule joins neighbouring beams by range alone; a dropout is bridged
    // only within the breakpoint bound, and then the range rule applies across it.
    gap_.Update(p_.breakpoint, pts.dphi_rad, pts.range_noise_m, borges_aldon_);
    jump_ = ScanThreshold::For(p_.jump, pts.range_noise_m);
  }
  void Start(const ScanPoints& /*pts*/, int /*j*/) {}
  [[nodiscard]] bool Accept(const ScanPoints& pts, int j) const {
    return gap_.Links(pts, j) && (borges_aldon_ || SmallJump(jump_, pts.range_m.data(), j));
  }
  /// link[j] = Accept(j) for every j in [1, size) at once (a loop that vectorises): SEF looks
  /// at points j-1 and j alone.
  void LinkAll(const ScanPoints& pts, unsigned char* link) const {
    gap_.LinkAll(pts, link);
    if (borges_aldon_) return;
    // And the range-difference rule, for every pair (across dropouts too).
    const int m = pts.size();
    const double* range_m = pts.range_m.data();
    const ScanThreshold jump = jump_;  // a copy: the link bytes could alias the members
    int j = 1;
#if defined(__SSE2__)
    // Two pairs at a time: the operations of SmallJump(), lane by lane.
    const __m128d base = _mm_set1_pd(jump.base_m), per = _mm_set1_pd(jump.per_range);
    const __m128d floor = _mm_set1_pd(jump.floor_m);
    const __m128d magnitude = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    for (; j + 1 < m; j += 2) {
      const __m128d r0 = _mm_loadu_pd(range_m + j - 1), r1 = _mm_loadu_pd(range_m + j);
      const __m128d diff = _mm_and_pd(magnitude, _mm_sub_pd(r1, r0));
      // min and max of finite, positive values: std::min and std::max exactly.
      const __m128d linear = _mm_add_pd(base, _mm_mul_pd(per, _mm_min_pd(r0, r1)));
      const __m128d t = _mm_max_pd(linear, floor);
      const int small = _mm_movemask_pd(_mm_cmple_pd(diff, t));
      link[j] = static_cast<unsigned char>(link[j] & (small & 1));
      link[j + 1] = static_cast<unsigned char>(link[j + 1] & ((small >> 1) & 1));
    }
#endif
    for (; j < m; ++j) link[j] = static_cast<unsigned char>(link[j] & SmallJump(jump, range_m, j));
  }
  /// The largest beam gap a segment can span (see GapBound).
  [[nodiscard]] int max_gap() const { return gap_.max_gap(); }
  [[nodiscard]] const PostParams& post() const { return p_.post; }
  /// SEF has no line threshold: mixed pixels are judged by the noise bound alone.
  [[nodiscard]] const RangeThreshold& trim_threshold() const { return kNoThreshold; }

 private:
  // The range-difference rule between points j-1 and j.
  static bool SmallJump(const ScanThreshold& jump, const double* range_m, int j) {
    const double r0 = range_m[j - 1], r1 = range_m[j];
    return std::abs(r1 - r0) <= jump.At(std::min(r0, r1));
  }

  static inline const RangeThreshold kNoThreshold{1e-9, 0.0, 0.0};
  SefParams p_;
  GapBound gap_;
  ScanThreshold jump_;
  bool borges_aldon_ = false;
};

using SefSegmenter = SuccessiveSegmenter<SefRule>;

}  // namespace navmap
