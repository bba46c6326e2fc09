#pragma once
/// @file
/// Runs of a scan: the Borges-Aldon breakpoint bound between successive points (over the whole
/// angular gap when invalid beams lie between them), and the maximal runs of points joined by
/// links, read off without a branch per point.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "navmap/segmentation/params.hpp"
#include "navmap/segmentation/scan_points.hpp"

namespace navmap {

namespace detail {
/// For each byte mask: its number of set bits and their positions (then zeros).
struct BitTable {
  unsigned char count[256] = {};
  int offset[256][8] = {};
  constexpr BitTable() {
    for (int m = 0; m < 256; ++m) {
      int c = 0;
      for (int b = 0; b < 8; ++b) {
        if ((m >> b) & 1) offset[m][c++] = b;
      }
      count[m] = static_cast<unsigned char>(c);
    }
  }
};
inline constexpr BitTable kBitTable{};

/// Eight bytes, byte j in bits 8j..
inline std::uint64_t Load8(const unsigned char* p) {
  std::uint64_t w = 0;
  std::memcpy(&w, p, sizeof w);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  w = __builtin_bswap64(w);
#endif
  return w;
}
/// Bit j set where byte p[j] has bit 0 set, for j < 8 (0/1 flags to a mask).
inline unsigned ByteFlags8(const unsigned char* p) {
  return static_cast<unsigned>(((Load8(p) & 0x0101010101010101ULL) * 0x0102040810204080ULL) >> 56);
}
}  // namespace detail

/// Borges & Aldon's adaptive breakpoint bound between successive points a and b of a scan, k
/// beams apart (k - 1 invalid beams between them, dphi = k * the beam spacing): b continues a
/// only if |p_b - p_a| <= r_a sin(dphi) / sin(lambda - dphi) + 3 sigma, and never when
/// dphi >= lambda. So a dropout does not cut a wall in two, but a depth gap still breaks.
/// With the rule disabled (or no beam spacing known), invalid beams always end a segment and
/// neighbouring beams (k = 1) are not tested, as when the spacing is lambda or more.
class GapBound {
 public:
  /// Sets the bound for a scan. `test_neighbours`: whether points of neighbouring beams are
  /// tested too (SEF's range-difference rule joins them by range alone, but bridges a dropout
  /// only within the bound). The factors are worked out again only when the beam spacing or
  /// lambda change (the noise may change from scan to scan).
  void Update(const BreakpointParams& p, double dphi_rad, double sensor_range_noise_m,
              bool test_neighbours = true) {
    // may change every scan
    offset_m_ = 3.0 * (p.sigma_m > 0.0 ? p.sigma_m : sensor_range_noise_m);
    const bool on = p.enabled && dphi_rad > 0.0;
    if (ready_ && on == on_ && p.lambda_rad == lambda_rad_ && dphi_rad == dphi_rad_ &&
        test_neighbours == test_neighbours_) {
      return;
    }
    ready_ = true;
    on_ = on;
    lambda_rad_ = p.lambda_rad;
    dphi_rad_ = dphi_rad;
    test_neighbours_ = test_neighbours;
    max_gap_ = 1;
    neighbour_factor_ = std::numeric_limits<double>::infinity();  // not tested
    if (!on) return;
    // The largest k with k * dphi < lambda; its factors (only k < kCached are kept).
    const double beams = std::ceil(lambda_rad_ / dphi_rad_);
    max_gap_ = beams > 1e6 ? 1000000 : std::max(1, static_cast<int>(beams));
    while (max_gap_ > 1 && !(static_cast<double>(max_gap_) * dphi_rad_ < lambda_rad_)) --max_gap_;
    for (int k = 1; k <= std::min(max_gap_, kCached - 1); ++k) factor_[k] = Factor(k);
    if (test_neighbours_ && dphi_rad_ < lambda_rad_) neighbour_factor_ = factor_[1];
  }

  /// The largest beam gap k that a link can span (1: invalid beams always end a segment).
  [[nodiscard]] int max_gap() const { return max_gap_; }

  /// True if point j may continue point j - 1 (j >= 1).
  [[nodiscard]] bool Links(const ScanPoints& pts, int j) const {
    const auto b = static_cast<std::size_t>(j), a = b - 1;
    const int k = pts.beam[b] - pts.beam[a];
    if (k == 1) return Within(pts, neighbour_factor_, j);
    if (k > max_gap_) return false;
    return Within(pts, k < kCached ? factor_[k] : Factor(k), j);
  }

  /// link[j] = Links(pts, j) for every j in [1, pts.size()).
  void LinkAll(const ScanPoints& pts, unsigned char* link) const {
    const int m = pts.size();
    const double* range_m = pts.range_m.data();
    const Eigen::Vector2d* xy = pts.xy.data();
    const double factor = neighbour_factor_, offset = offset_m_;
    int j = 1;
    // As if every point were its predecessor's neighbour (the dropouts follow).
    if (factor == std::numeric_limits<double>::infinity()) {  // neighbours are not tested
      if (m > 1) std::memset(link + 1, 1, static_cast<std::size_t>(m - 1));
      j = m;
    }
#if defined(__SSE2__)
    // Two points at a time: the operations of Within(), lane by lane.
    const __m128d f = _mm_set1_pd(factor), o = _mm_set1_pd(offset);
    for (; j + 1 < m; j += 2) {
      const __m128d bound = _mm_add_pd(_mm_mul_pd(f, _mm_loadu_pd(range_m + j - 1)), o);
      const __m128d a = _mm_loadu_pd(xy[j - 1].data()), b = _mm_loadu_pd(xy[j].data());
      const __m128d c = _mm_loadu_pd(xy[j + 1].data());
      const __m128d d0 = _mm_sub_pd(b, a), d1 = _mm_sub_pd(c, b);
      const __m128d dx = _mm_unpacklo_pd(d0, d1), dy = _mm_unpackhi_pd(d0, d1);
      const __m128d d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
      const int far = _mm_movemask_pd(_mm_cmpgt_pd(d2, _mm_mul_pd(bound, bound)));
      link[j] = static_cast<unsigned char>((far & 1) == 0);
      link[j + 1] = static_cast<unsigned char>((far & 2) == 0);
    }
#endif
    for (; j < m; ++j) link[j] = static_cast<unsigned char>(Within(pts, factor, j));
    for (const int k : pts.dropouts) {  // then the points after a dropout
      link[k] = static_cast<unsigned char>(max_gap_ > 1 && Links(pts, k));
    }
  }

 private:
  static constexpr int kCached = 64;

  [[nodiscard]] double Factor(int k) const {
    const double dphi = static_cast<double>(k) * dphi_rad_;
    return std::sin(dphi) / std::sin(lambda_rad_ - dphi);
  }
  // |p_j - p_{j-1}| <= factor * r_{j-1} + offset (true for an infinite factor).
  [[nodiscard]] bool Within(const ScanPoints& pts, double factor, int j) const {
    const auto b = static_cast<std::size_t>(j), a = b - 1;
    const double bound = factor * pts.range_m[a] + offset_m_;
    const double dx = pts.xy[b].x() - pts.xy[a].x(), dy = pts.xy[b].y() - pts.xy[a].y();
    return !(dx * dx + dy * dy > bound * bound);
  }

  bool ready_ = false, on_ = false, test_neighbours_ = true;
  double lambda_rad_ = 0.0, dphi_rad_ = 0.0;
  double offset_m_ = 0.0;
  double neighbour_factor_ = std::numeric_limits<double>::infinity();
  int max_gap_ = 1;
  double factor_[kCached] = {};
};


/// The runs of a scan: maximal sequences of points in which each point continues the one
/// before it. link[j] = 1 says that point j continues point j-1 (the segmenter's rule
/// agrees); a run starts at a point without a link from its predecessor and ends at one
/// without a link to its successor.
class RunFinder {
 public:
  /// The link array of m points, to be filled with 0 or 1 for j in [1, m); the others
  /// (link[0], link[m] and a few more) are 0.
  unsigned char* Links(int m) {
    n_ = static_cast<std::size_t>(m > 0 ? m : 0);
    links_.assign(n_ + kWord + 1, 0);
    firsts_.resize(n_ + kWord);
    lasts_.resize(n_ + kWord);
    return links_.data();
  }


  /// Appends the runs to `runs`, in order, without a branch per point: eight points at a time,
  /// their start and end flags become a byte mask, and a table gives its set bits.
  void AppendRuns(std::vector<PointRange>& runs) {
    const unsigned char* link = links_.data();
    int* firsts = firsts_.data();
    int* lasts = lasts_.data();
    std::size_t num_first = 0, num_last = 0;
    for (std::size_t i = 0; i < n_; i += kWord) {
      const std::uint64_t in = i + kWord <= n_ ? kOnes : kOnes >> (8 * (i + kWord - n_));
      const std::uint64_t starts = in & ~Load8(link + i);    // no link from the left
      const std::uint64_t ends = in & ~Load8(link + i + 1);  // no link to the right
      num_first += Append(starts, static_cast<int>(i), firsts + num_first);
      num_last += Append(ends, static_cast<int>(i), lasts + num_last);
    }
    const std::size_t begin = runs.size();
    runs.resize(begin + num_first);
    PointRange* out = runs.data() + begin;
    for (std::size_t k = 0; k < num_first; ++k) out[k] = {firsts[k], lasts[k]};
  }

 private:
  static constexpr std::size_t kWord = 8;
  static constexpr std::uint64_t kOnes = 0x0101010101010101ULL;

  static std::uint64_t Load8(const unsigned char* p) { return detail::Load8(p); }
  // Writes base + the positions of the flags (bit 0 of each byte) of `word`; returns how many.
  static std::size_t Append(std::uint64_t word, int base, int* out) {
    const auto mask = static_cast<unsigned>(((word & kOnes) * 0x0102040810204080ULL) >> 56);
    using Int8 = Eigen::Array<int, 8, 1>;  // two vector operations
    Eigen::Map<Int8> positions(out);
    positions = Eigen::Map<const Int8>(detail::kBitTable.offset[mask]) + base;
    return detail::kBitTable.count[mask];
  }

  std::size_t n_ = 0;
  std::vector<unsigned char> links_;
  std::vector<int> firsts_, lasts_;
};

}  // namespace navmap
