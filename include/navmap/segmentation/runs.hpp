#pragma once
/// @file
/// Runs of a scan: the Borges-Aldon breakpoint bound between neighbouring points, and the
/// maximal runs of valid beams joined by links, read off without a branch per beam.

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "navmap/segmentation/params.hpp"
#include "navmap/segmentation/scan_points.hpp"

namespace navmap {

/// Precomputed Borges-Aldon bound for one scan: max gap = factor * r + offset.
struct GapBound {
  double factor = 0.0;
  double offset_m = 0.0;
  bool enabled = false;

  static GapBound For(const BreakpointParams& p, double dphi_rad, double sensor_sigma_m) {
    GapBound g;
    g.enabled = p.enabled && dphi_rad > 0.0 && dphi_rad < p.lambda_rad;
    if (!g.enabled) return g;
    g.factor = std::sin(dphi_rad) / std::sin(p.lambda_rad - dphi_rad);
    g.offset_m = 3.0 * (p.sigma_m > 0.0 ? p.sigma_m : sensor_sigma_m);
    return g;
  }
  /// True when successive points i-1 and i are too far apart to share a segment.
  [[nodiscard]] bool Breaks(const ScanPoints& pts, int i) const {
    return enabled && Exceeds(pts.range_m.data(), pts.xy.data(), i);
  }
  /// The bound test itself (for an enabled bound), in plain scalar steps so that loops over
  /// all beams vectorise.
  [[nodiscard]] bool Exceeds(const double* range_m, const Eigen::Vector2d* xy, int i) const {
    const double bound = factor * range_m[i - 1] + offset_m;
    const double dx = xy[i].x() - xy[i - 1].x(), dy = xy[i].y() - xy[i - 1].y();
    return dx * dx + dy * dy > bound * bound;
  }
};

/// link[i] = valid[i-1] && valid[i] && no gap between points i-1 and i, for i in [1, size).
/// (A loop that vectorises.)
inline void GapLinks(const ScanPoints& pts, const GapBound& gap, unsigned char* link) {
  const unsigned char* valid = pts.valid.data();
  const int n = pts.size();
  if (!gap.enabled) {
    for (int i = 1; i < n; ++i) {
      link[i] = static_cast<unsigned char>((valid[i - 1] != 0) & (valid[i] != 0));
    }
    return;
  }
  const double* range_m = pts.range_m.data();
  const Eigen::Vector2d* xy = pts.xy.data();
  for (int i = 1; i < n; ++i) {
    const bool both = (valid[i - 1] != 0) & (valid[i] != 0);
    link[i] = static_cast<unsigned char>(both & !gap.Exceeds(range_m, xy, i));
  }
}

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
}  // namespace detail

/// The runs of a scan: maximal sequences of valid beams in which each beam continues the one
/// before it. link[i] = 1 says that beam i continues beam i-1 (both valid, and the segmenter's
/// rule agrees); a run starts at a valid beam without a link from its predecessor and ends at
/// one without a link to its successor.
class RunFinder {
 public:
  /// The link array of a scan of n beams, to be filled with 0 or 1 for i in [1, n); the others
  /// (link[0], link[n] and a few more) are 0.
  unsigned char* Links(int n) {
    n_ = static_cast<std::size_t>(n > 0 ? n : 0);
    links_.assign(n_ + kWord + 1, 0);
    firsts_.resize(n_ + kWord);
    lasts_.resize(n_ + kWord);
    return links_.data();
  }

  /// Appends the runs to `runs`, in beam order, without a branch per beam: eight beams at a
  /// time, their start and end flags become a byte mask, and a table gives its set bits.
  void AppendRuns(const ScanPoints& pts, std::vector<BeamRange>& runs) {
    const unsigned char* valid = pts.valid.data();
    const unsigned char* link = links_.data();
    int* firsts = firsts_.data();
    int* lasts = lasts_.data();
    std::size_t num_first = 0, num_last = 0;
    for (std::size_t i = 0; i < n_; i += kWord) {
      const std::uint64_t v = Valid8(valid, i);
      const std::uint64_t starts = v & ~Load8(link + i);    // no link from the left
      const std::uint64_t ends = v & ~Load8(link + i + 1);  // no link to the right
      num_first += Append(starts, static_cast<int>(i), firsts + num_first);
      num_last += Append(ends, static_cast<int>(i), lasts + num_last);
    }
    const std::size_t begin = runs.size();
    runs.resize(begin + num_first);
    BeamRange* out = runs.data() + begin;
    for (std::size_t k = 0; k < num_first; ++k) out[k] = {firsts[k], lasts[k]};
  }

 private:
  static constexpr std::size_t kWord = 8;
  static constexpr std::uint64_t kOnes = 0x0101010101010101ULL;

  // Eight bytes, byte j in bits 8j...
  static std::uint64_t Load8(const unsigned char* p) {
    std::uint64_t w = 0;
    std::memcpy(&w, p, sizeof w);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    w = __builtin_bswap64(w);
#endif
    return w;
  }
  // The valid flags of beams i..i+7 as 0/1 bytes (0 beyond the scan).
  std::uint64_t Valid8(const unsigned char* valid, std::size_t i) const {
    std::uint64_t w = 0;
    if (i + kWord <= n_) {
      w = Load8(valid + i);
    } else {
      for (std::size_t j = 0; i + j < n_; ++j) {
        w |= static_cast<std::uint64_t>(valid[i + j]) << (8 * j);
      }
    }
    w |= w >> 4;  // any bit of a byte into its bit 0
    w |= w >> 2;
    w |= w >> 1;
    return w & kOnes;
  }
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
