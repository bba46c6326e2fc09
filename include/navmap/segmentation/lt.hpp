#pragma once
/// @file
/// Line Tracking (paper section 4, Fig. 5). A least-squares line is tracked point by point in
/// O(1); the segment ends at n-1 when point n is farther than the range-adaptive threshold from
/// the line fitted to the points so far, and a new segment starts at n. A gap beyond the
/// adaptive breakpoint bound also ends it; invalid beams between two points end it only then
/// (the bound taken over the whole angular gap), and otherwise the next valid point is tested as
/// if they were not there. The first `seed_points` (valid) points of a segment are taken without
/// the test, since a line through two noisy points has no direction.
///
/// Statistical test (LtParams::noise_alpha > 0, the default): T(r) is read as the 3-sigma bound
/// of one point, as in IEPF, and its noise floor is raised by LtParams::TestScale(n): the
/// Bonferroni level z(n + 1) times the spread of the line's own prediction one spacing beyond
/// n points, so that a long noisy wall is not cut by its largest deviation and a short line's
/// uncertain direction does not cut it either. noise_alpha = 0 gives the paper's fixed test.
///
/// Boundary: LT takes a point while it is within the threshold of the line so far, so the first
/// points past a corner join the wall before it. When the test ends a segment, the boundary is
/// moved back, by at most seed_points points, to where the points around it fit the segment's
/// line and the next segment's seed line best (the next segment then starts there). The
/// successive API therefore holds a segment until the next has its seed.
///
/// The moments of the points so far are their sums relative to the segment's first point, the
/// refit's arithmetic (LineMoments::Of): point n's test needs the sums of the points before it,
/// which take one addition per point, not the line fitted to them. The successive API adds one
/// point at a time; the batch API works out the sums for a block of points, then tests the
/// whole block at once, two points per vector operation, and goes back to the first point that
/// fails. Both make the same decisions with the same numbers.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// Four points at a time with AVX where the CPU has it (chosen at run time: the library is
// built for plain x86-64). The same IEEE operations as the SSE2 and scalar paths, and no
// fused multiply-add (target "avx" has none), so the same bits.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(NAVMAP_NO_AVX)
#define NAVMAP_LT_AVX 1
#include <immintrin.h>
#else
#define NAVMAP_LT_AVX 0
#endif

#include "navmap/geometry/line_fit.hpp"
#include "navmap/segmentation/successive.hpp"

namespace navmap {

/// The sums of points relative to the first of them (shifted data; see LineMoments::Of).
struct ShiftedSums {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  long n = 0;
  Eigen::Vector2d s = Eigen::Vector2d::Zero();   ///< sum of (x - ox, y - oy)
  Eigen::Vector2d ss = Eigen::Vector2d::Zero();  ///< sum of their squares
  double sxy = 0.0;                              ///< sum of their products

  void Start(const Eigen::Vector2d& p) {
    origin = p;
    n = 1;  // p - origin is 0: its terms are zero
    s.setZero();
    ss.setZero();
    sxy = 0.0;
  }
  void Add(const Eigen::Vector2d& p) {
    const Eigen::Vector2d d = p - origin;
    s += d;
    ss += d.cwiseProduct(d);
    sxy += d.x() * d.y();
    ++n;
  }
  [[nodiscard]] LineMoments Moments() const {
    return LineMoments::FromShiftedSums(n, origin, s.x(), s.y(), ss.x(), ss.y(), sxy);
  }
};

class LtRule {
 public:
  using Params = LtParams;
  static constexpr bool kStateless = false;  // Accept updates the sums of the run
  static constexpr bool kResolvesBoundary = true;  // see Resolve
  explicit LtRule(const LtParams& p) : p_(p) {}

  void Prepare(const ScanPoints& pts) {
    gap_.Update(p_.breakpoint, pts.dphi_rad, pts.range_noise_m);
    distance_ = ScanThreshold::For(p_.distance, pts.range_noise_m, pts.range_noise_per_m);
    GrowScale(static_cast<long>(pts.size()) + 1);
  }
  void Start(const ScanPoints& pts, int j) { sums_.Start(pts.xy[static_cast<std::size_t>(j)]); }
  bool Accept(const ScanPoints& pts, int j) {
    ended_by_test_ = false;
    if (!gap_.Links(pts, j)) return false;
    const auto k = static_cast<std::size_t>(j);
    if (sums_.n >= p_.seed_points &&
        sums_.Moments().FartherThan(pts.xy[k], distance_.At(pts.range_m[k], Scale(sums_.n)))) {
      ended_by_test_ = true;
      return false;
    }
    sums_.Add(pts.xy[k]);
    return true;
  }
  /// The batch form of Start/Accept over all points (after Prepare): the same ranges, and
  /// their moments (LineMoments::Of of their points, the very same bits).
  void FindAll(const ScanPoints& pts, RunFinder& runs, std::vector<PointRange>& out,
               std::vector<LineMoments>& moments);

  /// Boundary resolution (kResolvesBoundary): whether the last Accept that failed was the point
  /// test (not a gap), the moments of the run so far, and the number of its points.
  [[nodiscard]] bool ended_by_test() const { return ended_by_test_; }
  [[nodiscard]] LineMoments RunMoments() const { return sums_.Moments(); }
  [[nodiscard]] long run_points() const { return sums_.n; }
  [[nodiscard]] long seed_points() const { return p_.seed_points; }
  /// The boundary step between run a (moments ma), which the test ended, and the run [s, last]
  /// so far: a and ma lose the points that move, and the run restarts at the returned start.
  int Resolve(const ScanPoints& pts, PointRange& a, LineMoments& ma, int s, int last) {
    return ResolveBoundary(pts, a, ma, s, last, sums_);
  }

  /// The largest beam gap a segment can span (see GapBound).
  [[nodiscard]] int max_gap() const { return gap_.max_gap(); }
  [[nodiscard]] const PostParams& post() const { return p_.post; }
  [[nodiscard]] const RangeThreshold& trim_threshold() const { return p_.distance; }

 private:
  static constexpr int kBlock = 8;  ///< points tested at once

  // The sums before each point of a block (one entry per point).
  struct Block {
    Eigen::Vector2d s[kBlock], ss[kBlock];
    Eigen::Vector2d sxy_n[kBlock];  ///< (sxy, 1 / n): written and read a pair at a time
    long n[kBlock];  ///< n[i] = n[0] + i
  };
  // Which points of a block are surely farther than their threshold (bit i: point j + i), and
  // which are within rounding of it, where FartherThan decides.
  struct Verdicts {
    unsigned far = 0, unsure = 0;
  };
  Verdicts Test(const ScanPoints& pts, int j, int size, const Eigen::Vector2d& origin,
                const Block& b) const;
#if NAVMAP_LT_AVX
  Verdicts TestAvx(const ScanPoints& pts, int j, int size, const Eigen::Vector2d& origin,
                   const Block& b) const;
#endif
#if defined(__SSE2__)
  Verdicts TestSse2(const ScanPoints& pts, int j, int size, const Eigen::Vector2d& origin,
                    const Block& b) const;
#else
  Verdicts TestScalar(const ScanPoints& pts, int j, int size, const Eigen::Vector2d& origin,
                      const Block& b) const;
#endif
  int Boundary(const ScanPoints& pts, PointRange a, const LineMoments& ma, const LineMoments& mb,
               int s) const;
  int ResolveBoundary(const ScanPoints& pts, PointRange& a, LineMoments& ma, int s, int last,
                      ShiftedSums& sums) const;
  // TestScale(n) of each lane of b: n[i] = n[0] + i, read from the table (not from the block
  // just written, which a wide load would have to wait for).
  [[nodiscard]] const double* LaneScales(const Block& b) const { return scale_.data() + b.n[0]; }
  static bool TestOne(const Eigen::Vector2d& origin, const Eigen::Vector2d& s,
                      const Eigen::Vector2d& ss, double sxy, double inv_n, const Eigen::Vector2d& p,
                      double t, bool& unsure);

  // LtParams::TestScale(n), worked out once per count: the successive API grows it as a line
  // grows, the batch API to the scan's size in Prepare.
  void GrowScale(long n) {
    for (auto k = static_cast<long>(scale_.size()); k <= n; ++k) scale_.push_back(p_.TestScale(k));
  }
  double Scale(long n) {
    if (n >= static_cast<long>(scale_.size())) GrowScale(n);
    return scale_[static_cast<std::size_t>(n)];
  }

  LtParams p_;
  GapBound gap_;
  ScanThreshold distance_;
  ShiftedSums sums_;
  std::vector<double> scale_;
  bool ended_by_test_ = false;
};

// Point j + i of a block gets the sums of the points before it, and is tested as
// LineMoments::FromShiftedSums(...).FartherThan(p, t) would test it: the same operations in the
// same order, so the same bits, two points at a time with SSE2. A point within rounding of its
// threshold is `unsure`, and FartherThan decides it.
inline bool LtRule::TestOne(const Eigen::Vector2d& origin, const Eigen::Vector2d& s,
                            const Eigen::Vector2d& ss, double sxy_raw, double inv_n,
                            const Eigen::Vector2d& p, double t, bool& unsure) {
  const double sx = s.x(), sy = s.y();
  const double mean_x = origin.x() + sx * inv_n, mean_y = origin.y() + sy * inv_n;
  const double sxx = std::max(0.0, ss.x() - sx * sx * inv_n);
  const double syy = std::max(0.0, ss.y() - sy * sy * inv_n);
  const double sxy = sxy_raw - sx * sy * inv_n;
  const double half_diff = 0.5 * (sxx - syy);
  const double lambda = 0.5 * (sxx + syy) - std::sqrt(half_diff * half_diff + sxy * sxy);
  const double v1x = sxy, v1y = lambda - sxx, v2x = lambda - syy, v2y = sxy;
  const double qx = p.x() - mean_x, qy = p.y() - mean_y;
  const double norm1 = v1x * v1x + v1y * v1y, norm2 = v2x * v2x + v2y * v2y;
  const double d1 = v1x * qx + v1y * qy, d2 = v2x * qx + v2y * qy;
  const bool first = norm1 >= norm2;
  const double norm = first ? norm1 : norm2;
  const bool axis = norm > 0.0;
  const double d = axis ? (first ? d1 : d2) : 0.0 * qx + 1.0 * qy;
  const double nn = axis ? norm : 1.0;
  const double dd = d * d, tt = t * t;
  const double bound = tt * nn;
  const bool sure = bound >= 1e-300 && bound < std::numeric_limits<double>::infinity();
  const bool far = dd > bound * (1.0 + 1e-12), near = dd < bound * (1.0 - 1e-12);
  unsure = !sure || !(far || near);
  return far;
}

inline LtRule::Verdicts LtRule::Test(const ScanPoints& pts, int j, int size,
                                     const Eigen::Vector2d& origin, const Block& b) const {
#if NAVMAP_LT_AVX
  static const bool avx = __builtin_cpu_supports("avx");
  if (avx && size % 4 == 0) return TestAvx(pts, j, size, origin, b);
#endif
#if defined(__SSE2__)
  return TestSse2(pts, j, size, origin, b);
#else
  return TestScalar(pts, j, size, origin, b);
#endif
}

#if defined(__SSE2__)
inline LtRule::Verdicts LtRule::TestSse2(const ScanPoints& pts, int j, int size,
                                         const Eigen::Vector2d& origin, const Block& b) const {
  Verdicts v;
  const Eigen::Vector2d* xy = pts.xy.data() + j;
  const double* range_m = pts.range_m.data() + j;
  const double* scale = LaneScales(b);
  // A lane whose minor axis is degenerate (FartherThan's (0, 1) fallback) is unsure too.
  const __m128d zero = _mm_setzero_pd(), half = _mm_set1_pd(0.5);
  const __m128d ox = _mm_set1_pd(origin.x()), oy = _mm_set1_pd(origin.y());
  const __m128d base = _mm_set1_pd(distance_.base_m), per = _mm_set1_pd(distance_.per_range);
  const __m128d floor = _mm_set1_pd(distance_.floor_m);
  const __m128d tiny = _mm_set1_pd(1e-300);
  const __m128d inf = _mm_set1_pd(std::numeric_limits<double>::infinity());
  const __m128d up = _mm_set1_pd(1.0 + 1e-12), down = _mm_set1_pd(1.0 - 1e-12);
  const auto select = [](__m128d mask, __m128d a, __m128d b2) {  // mask ? a : b2
    return _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b2));
  };
  for (int i = 0; i < size; i += 2) {
    const __m128d s0 = _mm_loadu_pd(b.s[i].data()), s1 = _mm_loadu_pd(b.s[i + 1].data());
    const __m128d ss0 = _mm_loadu_pd(b.ss[i].data()), ss1 = _mm_loadu_pd(b.ss[i + 1].data());
    const __m128d p0 = _mm_loadu_pd(xy[i].data()), p1 = _mm_loadu_pd(xy[i + 1].data());
    const __m128d sx = _mm_unpacklo_pd(s0, s1), sy = _mm_unpackhi_pd(s0, s1);
    const __m128d sxx_raw = _mm_unpacklo_pd(ss0, ss1), syy_raw = _mm_unpackhi_pd(ss0, ss1);
    const __m128d px = _mm_unpacklo_pd(p0, p1), py = _mm_unpackhi_pd(p0, p1);
    const __m128d sxy_n0 = _mm_loadu_pd(b.sxy_n[i].data()), sxy_n1 = _mm_loadu_pd(b.sxy_n[i + 1].data());
    const __m128d sxy_raw = _mm_unpacklo_pd(sxy_n0, sxy_n1), inv_n = _mm_unpackhi_pd(sxy_n0, sxy_n1);
    // LineMoments::FromShiftedSums (std::max(0.0, x) is _mm_max_pd(x, 0): NaN and -0 too)
    const __m128d mean_x = _mm_add_pd(ox, _mm_mul_pd(sx, inv_n));
    const __m128d mean_y = _mm_add_pd(oy, _mm_mul_pd(sy, inv_n));
    const __m128d sxx = _mm_max_pd(_mm_sub_pd(sxx_raw, _mm_mul_pd(_mm_mul_pd(sx, sx), inv_n)), zero);
    const __m128d syy = _mm_max_pd(_mm_sub_pd(syy_raw, _mm_mul_pd(_mm_mul_pd(sy, sy), inv_n)), zero);
    const __m128d sxy = _mm_sub_pd(sxy_raw, _mm_mul_pd(_mm_mul_pd(sx, sy), inv_n));
    // LineMoments::FartherThan
    const __m128d half_diff = _mm_mul_pd(half, _mm_sub_pd(sxx, syy));
    const __m128d root = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(half_diff, half_diff), _mm_mul_pd(sxy, sxy)));
    const __m128d lambda = _mm_sub_pd(_mm_mul_pd(half, _mm_add_pd(sxx, syy)), root);
    const __m128d v1y = _mm_sub_pd(lambda, sxx), v2x = _mm_sub_pd(lambda, syy);
    const __m128d qx = _mm_sub_pd(px, mean_x), qy = _mm_sub_pd(py, mean_y);
    const __m128d sxy2 = _mm_mul_pd(sxy, sxy);
    const __m128d norm1 = _mm_add_pd(sxy2, _mm_mul_pd(v1y, v1y));
    const __m128d norm2 = _mm_add_pd(_mm_mul_pd(v2x, v2x), sxy2);
    const __m128d d1 = _mm_add_pd(_mm_mul_pd(sxy, qx), _mm_mul_pd(v1y, qy));
    const __m128d d2 = _mm_add_pd(_mm_mul_pd(v2x, qx), _mm_mul_pd(sxy, qy));
    const __m128d first = _mm_cmpge_pd(norm1, norm2);
    const __m128d nn = select(first, norm1, norm2);
    const __m128d d = select(first, d1, d2);
    // ScanThreshold::At: std::max(base + per * r, floor), of finite positive values
    const __m128d t = _mm_max_pd(_mm_add_pd(base, _mm_mul_pd(per, _mm_loadu_pd(range_m + i))),
                                 _mm_mul_pd(floor, _mm_loadu_pd(scale + i)));
    const __m128d dd = _mm_mul_pd(d, d), bound = _mm_mul_pd(_mm_mul_pd(t, t), nn);
    // sure: nn > 0 (else the (0, 1) axis), and bound in [1e-300, inf)
    const __m128d sure = _mm_and_pd(_mm_and_pd(_mm_cmpgt_pd(nn, zero), _mm_cmpge_pd(bound, tiny)),
                                    _mm_cmplt_pd(bound, inf));
    const __m128d far = _mm_cmpgt_pd(dd, _mm_mul_pd(bound, up));
    const __m128d near = _mm_cmplt_pd(dd, _mm_mul_pd(bound, down));
    const int sure_bits = _mm_movemask_pd(_mm_and_pd(sure, _mm_or_pd(far, near)));
    v.far |= static_cast<unsigned>(_mm_movemask_pd(_mm_and_pd(sure, far))) << i;
    v.unsure |= static_cast<unsigned>(~sure_bits & 3) << i;
  }
  return v;
}
#else
inline LtRule::Verdicts LtRule::TestScalar(const ScanPoints& pts, int j, int size,
                                           const Eigen::Vector2d& origin, const Block& b) const {
  Verdicts v;
  const Eigen::Vector2d* xy = pts.xy.data() + j;
  const double* range_m = pts.range_m.data() + j;
  const double* scale = LaneScales(b);
  for (int i = 0; i < size; ++i) {
    bool unsure = false;
    const bool far = TestOne(origin, b.s[i], b.ss[i], b.sxy_n[i].x(), b.sxy_n[i].y(), xy[i],
                             distance_.At(range_m[i], scale[i]), unsure);
    v.far |= (far ? 1u : 0u) << i;
    v.unsure |= (unsure ? 1u : 0u) << i;
  }
  return v;
}
#endif

#if NAVMAP_LT_AVX
namespace detail {
/// Four (x, y) pairs p[0..3] to x0 x1 x2 x3 and y0 y1 y2 y3, one pair per load.
__attribute__((target("avx"))) inline void SplitPairs(const Eigen::Vector2d* p, __m256d& x,
                                                      __m256d& y) {
  const __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[0].data())),
                                          _mm_loadu_pd(p[2].data()), 1);  // p0 | p2
  const __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[1].data())),
                                          _mm_loadu_pd(p[3].data()), 1);  // p1 | p3
  x = _mm256_unpacklo_pd(lo, hi);
  y = _mm256_unpackhi_pd(lo, hi);
}
}  // namespace detail

__attribute__((target("avx"))) inline LtRule::Verdicts LtRule::TestAvx(
    const ScanPoints& pts, int j, int size, const Eigen::Vector2d& origin, const Block& b) const {
  Verdicts v;
  const Eigen::Vector2d* xy = pts.xy.data() + j;
  const double* range_m = pts.range_m.data() + j;
  const double* scale = LaneScales(b);
  const __m256d zero = _mm256_setzero_pd(), half = _mm256_set1_pd(0.5);
  const __m256d ox = _mm256_set1_pd(origin.x()), oy = _mm256_set1_pd(origin.y());
  const __m256d base = _mm256_set1_pd(distance_.base_m), per = _mm256_set1_pd(distance_.per_range);
  const __m256d floor = _mm256_set1_pd(distance_.floor_m);
  const __m256d tiny = _mm256_set1_pd(1e-300);
  const __m256d inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256d up = _mm256_set1_pd(1.0 + 1e-12), down = _mm256_set1_pd(1.0 - 1e-12);
  for (int i = 0; i < size; i += 4) {
    __m256d sx, sy, sxx_raw, syy_raw, px, py;
    // The block was just written a pair or a double at a time: it is read back the same way (a
    // wider load would wait for the stores instead of taking their values).
    __m256d sxy_raw, inv_n;
    detail::SplitPairs(b.s + i, sx, sy);
    detail::SplitPairs(b.ss + i, sxx_raw, syy_raw);
    detail::SplitPairs(b.sxy_n + i, sxy_raw, inv_n);
    detail::SplitPairs(xy + i, px, py);
    // LineMoments::FromShiftedSums
    const __m256d mean_x = _mm256_add_pd(ox, _mm256_mul_pd(sx, inv_n));
    const __m256d mean_y = _mm256_add_pd(oy, _mm256_mul_pd(sy, inv_n));
    const __m256d sxx = _mm256_max_pd(_mm256_sub_pd(sxx_raw, _mm256_mul_pd(_mm256_mul_pd(sx, sx), inv_n)), zero);
    const __m256d syy = _mm256_max_pd(_mm256_sub_pd(syy_raw, _mm256_mul_pd(_mm256_mul_pd(sy, sy), inv_n)), zero);
    const __m256d sxy = _mm256_sub_pd(sxy_raw, _mm256_mul_pd(_mm256_mul_pd(sx, sy), inv_n));
    // LineMoments::FartherThan
    const __m256d half_diff = _mm256_mul_pd(half, _mm256_sub_pd(sxx, syy));
    const __m256d root = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(half_diff, half_diff), _mm256_mul_pd(sxy, sxy)));
    const __m256d lambda = _mm256_sub_pd(_mm256_mul_pd(half, _mm256_add_pd(sxx, syy)), root);
    const __m256d v1y = _mm256_sub_pd(lambda, sxx), v2x = _mm256_sub_pd(lambda, syy);
    const __m256d qx = _mm256_sub_pd(px, mean_x), qy = _mm256_sub_pd(py, mean_y);
    const __m256d sxy2 = _mm256_mul_pd(sxy, sxy);
    const __m256d norm1 = _mm256_add_pd(sxy2, _mm256_mul_pd(v1y, v1y));
    const __m256d norm2 = _mm256_add_pd(_mm256_mul_pd(v2x, v2x), sxy2);
    const __m256d d1 = _mm256_add_pd(_mm256_mul_pd(sxy, qx), _mm256_mul_pd(v1y, qy));
    const __m256d d2 = _mm256_add_pd(_mm256_mul_pd(v2x, qx), _mm256_mul_pd(sxy, qy));
    const __m256d first = _mm256_cmp_pd(norm1, norm2, _CMP_GE_OQ);
    // first ? norm1 : norm2 and first ? d1 : d2, bitwise
    const __m256d nn = _mm256_or_pd(_mm256_and_pd(first, norm1), _mm256_andnot_pd(first, norm2));
    const __m256d d = _mm256_or_pd(_mm256_and_pd(first, d1), _mm256_andnot_pd(first, d2));
    const __m256d t =
        _mm256_max_pd(_mm256_add_pd(base, _mm256_mul_pd(per, _mm256_loadu_pd(range_m + i))),
                      _mm256_mul_pd(floor, _mm256_loadu_pd(scale + i)));
    const __m256d dd = _mm256_mul_pd(d, d), bound = _mm256_mul_pd(_mm256_mul_pd(t, t), nn);
    const __m256d sure = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(nn, zero, _CMP_GT_OQ), _mm256_cmp_pd(bound, tiny, _CMP_GE_OQ)),
        _mm256_cmp_pd(bound, inf, _CMP_LT_OQ));
    const __m256d far = _mm256_cmp_pd(dd, _mm256_mul_pd(bound, up), _CMP_GT_OQ);
    const __m256d near = _mm256_cmp_pd(dd, _mm256_mul_pd(bound, down), _CMP_LT_OQ);
    const int sure_bits = _mm256_movemask_pd(_mm256_and_pd(sure, _mm256_or_pd(far, near)));
    v.far |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_and_pd(sure, far))) << i;
    v.unsure |= static_cast<unsigned>(~sure_bits & 15) << i;
  }
  return v;
}
#endif

inline void LtRule::FindAll(const ScanPoints& pts, RunFinder& runs, std::vector<PointRange>& out,
                            std::vector<LineMoments>& moments) {
  const int m = pts.size();
  unsigned char* link = runs.Links(m);  // link[m] = 0: the scan end ends the last segment
  gap_.LinkAll(pts, link);
  const Eigen::Vector2d* xy = pts.xy.data();
  const double* range_m = pts.range_m.data();
  const long seed = p_.seed_points;
  Block b;
  bool after_test = false;
  for (int s = 0; s < m;) {
    ShiftedSums sums;
    sums.Start(xy[s]);
    int j = s + 1;  // the next point to decide
    // The seed: taken while linked, without the test.
    while (j < m && sums.n < seed && link[j]) sums.Add(xy[j++]);
    // The segment before, if the test ended it at s: its boundary with this one (Resolve).
    if (after_test && sums.n >= seed) {
      s = ResolveBoundary(pts, out.back(), moments.back(), s, j - 1, sums);
    }
    // Then blocks of 4, 8, 8, ... points: a segment that ends soon costs little.
    int size = 4;
    LineMoments closing;  // the moments of the segment, once it is closed in a block
    bool closed = false;
    while (!closed && j < m && link[j]) {
      if (j + size > m) {  // the scan's last few points: one by one, as Accept does
        bool unsure = false;
        const double t = distance_.At(range_m[j], Scale(sums.n));
        const bool far = TestOne(sums.origin, sums.s, sums.ss, sums.sxy,
                                 detail::InverseCount(sums.n), xy[j], t, unsure);
        if (unsure ? sums.Moments().FartherThan(xy[j], t) : far) break;
        sums.Add(xy[j++]);
        continue;
      }
      // The sums before each point of the block (one addition each), then all the tests.
      for (int i = 0; i < size; ++i) {
        b.s[i] = sums.s;
        b.ss[i] = sums.ss;
        b.sxy_n[i] = {sums.sxy, detail::InverseCount(sums.n)};
        b.n[i] = sums.n;
        sums.Add(xy[j + i]);
      }
      const Verdicts v = Test(pts, j, size, sums.origin, b);
      const unsigned lanes = (1u << size) - 1u;
      const unsigned linked = detail::ByteFlags8(link + j) & lanes;  // bit i: link[j + i]
      unsigned events = (~linked | v.far | v.unsure) & lanes;
      while (events != 0) {
        const int i = __builtin_ctz(events);
        events &= events - 1;
        const LineMoments before = LineMoments::FromShiftedSums(
            b.n[i], sums.origin, b.s[i].x(), b.s[i].y(), b.ss[i].x(), b.ss[i].y(), b.sxy_n[i].x());
        const bool decided = !((linked >> i) & 1u) || ((v.far >> i) & 1u);
        if (decided ||
            before.FartherThan(xy[j + i], distance_.At(range_m[j + i], Scale(b.n[i])))) {
          j += i;  // back to the first point that failed
          closing = before;
          closed = true;
          break;
        }
      }
      if (!closed) j += size;
      size = std::min(kBlock, 2 * size);
    }
    out.push_back({s, j - 1});
    moments.push_back(closed ? closing : sums.Moments());
    after_test = j < m && link[j];  // the test ended it, not a gap or the scan's end
    s = j;
  }
}

// Where the later of two neighbouring segments a = [.., s - 1] and b = [s, ..) starts (s or
// before it): the point k in the last seed_points points of a (a keeping seed_points points)
// that minimises the squared distances of the points in [k, s) from b's line plus those of the
// points before k from a's; s on a tie. cost(k) - cost(s) = sum over [k, s) of db^2 - da^2.
inline int LtRule::Boundary(const ScanPoints& pts, PointRange a, const LineMoments& ma,
                            const LineMoments& mb, int s) const {
  const int seed = static_cast<int>(p_.seed_points);
  const int lo = std::max(a.first + seed, s - seed);
  if (lo >= s) return s;
  const Eigen::Vector2d* xy = pts.xy.data();
  const LineMoments::FitForm la = ma.Form(), lb = mb.Form();
  int best = s;
  double cost = 0.0, best_cost = 0.0;
  for (int k = s - 1; k >= lo; --k) {
    cost += lb.SquaredDistance(xy[k]) - la.SquaredDistance(xy[k]);
    if (cost < best_cost) {
      best_cost = cost;
      best = k;
    }
  }
  return best;
}

// The boundary step itself, for both APIs (the same operations in the same order, so the same
// bits): a = [.., s - 1] loses its points from Boundary's start on, its moments ma are downdated,
// and the later run, [s, last] so far, restarts there with its sums.
inline int LtRule::ResolveBoundary(const ScanPoints& pts, PointRange& a, LineMoments& ma, int s,
                                   int last, ShiftedSums& sums) const {
  const int k = Boundary(pts, a, ma, sums.Moments(), s);
  if (k == s) return s;
  const Eigen::Vector2d* xy = pts.xy.data();
  a.last = k - 1;
  for (int i = s - 1; i >= k; --i) ma.Remove(xy[i]);
  sums.Start(xy[k]);
  for (int i = k + 1; i <= last; ++i) sums.Add(xy[i]);
  return k;
}

using LtSegmenter = SuccessiveSegmenter<LtRule>;

}  // namespace navmap
