#pragma once
/// @file
/// Iterative End Point Fit with merge (split-and-merge; paper section 4, Figs. 6-7).
/// The segmenter works on the points (the valid beams): a dropout is not a point, so a chord,
/// a split or a merge looks across it as if it were not there.
/// 1. Runs: the scan is cut at gaps beyond the adaptive breakpoint bound; invalid beams cut it
///    only where the gap across them exceeds the bound (taken over the whole angular gap).
/// 2. Split: the chord P_i P_j of a range; the point P_k farthest from it relative to its
///    range-adaptive threshold splits the range into [i, k] and [k, j] until every point is
///    within its threshold. An explicit stack replaces recursion.
/// 3. Merge: neighbours whose joint total-least-squares line fits them become one.
///
/// Statistical tests (IepfParams::noise_alpha > 0, the default). The threshold
/// T(r) = max(base + per_range r, k sigma) (RangeThreshold, k = noise_sigmas = 3) is read as the
/// 3-sigma bound of one point at range r: the point's noise is sigma_i = T(r_i) / k, the scan's
/// range noise where that dominates, the paper's range growth where the noise grows faster.
/// - Split: the largest of n Gaussian deviations is itself about z(n) sigma, not 3 sigma
///   (z(100) = 3.9 at alpha 0.01), so a fixed 3-sigma threshold splits every long noisy line.
///   Bonferroni: P(max_i |e_i| / sigma_i > z) <= n P(|e| / sigma > z) = alpha for
///   z(n) = the two-sided normal quantile at 1 - alpha / n. A range of n points is split where
///   a point is beyond T(r_i) max(1, z(n) / k), so one line is split with probability <= alpha.
/// - Merge: a bend is a small systematic offset over many points, which the largest residual
///   hides under the noise but the sum of squares sees. For one line, the total-least-squares
///   residuals give sum_i (d_i / sigma_i)^2 ~ chi-square with n - 2 degrees of freedom (two line
///   parameters fitted); the neighbours merge when it is within its 1 - alpha quantile
///   (Wilson-Hilferty). sigma_i bounds the residual's noise from above (range noise projects on
///   the line's normal by the cosine of the incidence angle), so the test errs towards merging.
/// noise_alpha = 0, or a threshold without noise floor (noise_sigmas = 0, e.g. set by
/// SegmenterParams::set_main_threshold_m), gives the paper's fixed tests: every point within T.
/// 4. Split points are shared by two ranges; the boundary is moved to where the two lines fit
///    best, so no point is lost, none is in two segments, and corner points go to their wall.
/// 5. Refit (shared post-processing): mixed-pixel trimming, least squares, filters.

#include <algorithm>
#include <cmath>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/segmentation/refit.hpp"
#include "navmap/segmentation/successive.hpp"

namespace navmap {

class IepfSegmenter {
 public:
  using Params = IepfParams;

  explicit IepfSegmenter(const IepfParams& params = {}) : params_(params) {
    ThrowIfInvalid(params.Validate());
  }

  [[nodiscard]] const IepfParams& params() const { return params_; }

  [[nodiscard]] SegmentationResult Run(const Scan& scan) {
    SegmentationResult out;
    Run(scan, out);
    return out;
  }
  void Run(const Scan& scan, SegmentationResult& out) {
    const ScanPoints& pts = Preprocess(scan);
    FindRanges(pts, ranges_);
    RefitAll(pts, candidates_, nullptr, params_.post, params_.distance, out);  // = Refit(ranges_)
  }
  /// Phase 1 (t_pre).
  const ScanPoints& Preprocess(const Scan& scan) { return pre_.Run(scan); }

  /// Phase 2 (t_seg): runs, split, merge, shared split points resolved.
  void FindRanges(const ScanPoints& pts, std::vector<BeamRange>& ranges) {
    candidates_.clear();
    PrepareThresholds(pts);
    FindRuns(pts, runs_);
    for (const PointRange& run : runs_) {
      if (run.size() < 3) {  // nothing to split, merge or share: the run is the candidate
        candidates_.push_back(run);
        continue;
      }
      leaves_.clear();
      Split(pts, run, leaves_);
      if (params_.merge) Merge(pts, leaves_);
      ResolveSharedPoints(pts, leaves_);
      candidates_.insert(candidates_.end(), leaves_.begin(), leaves_.end());
    }
    ranges.resize(candidates_.size());
    for (std::size_t k = 0; k < ranges.size(); ++k) ranges[k] = pts.BeamsOf(candidates_[k]);
  }

  /// Phase 3 (t_post).
  void Refit(const ScanPoints& pts, const std::vector<BeamRange>& ranges,
             SegmentationResult& out) const {
    RefitAll(pts, ranges, params_.post, params_.distance, out);
  }

 private:
  const Eigen::Vector2d& P(const ScanPoints& pts, int i) const {
    return pts.xy[static_cast<std::size_t>(i)];
  }

  void PrepareThresholds(const ScanPoints& pts) {
    const std::size_t n = pts.range_m.size();
    inv_split_.resize(n);
    merge_.resize(n);
    const ScanThreshold split =
        ScanThreshold::For(params_.distance, pts.range_noise_m, pts.range_noise_per_m);
    const ScanThreshold merge =
        ScanThreshold::For(params_.merge_distance, pts.range_noise_m, pts.range_noise_per_m);
    const double* r = pts.range_m.data();
    double* inv_split = inv_split_.data();
    double* merge_m = merge_.data();
    // Merge test: merge_ is 1 / sigma_i = noise_sigmas / T(r_i), or T(r_i) for the fixed test.
    const bool chi_square = params_.Statistical(params_.merge_distance);
    const double k_sigma = params_.merge_distance.noise_sigmas;
    for (std::size_t i = 0; i < n; ++i) {  // (a loop that vectorises)
      inv_split[i] = 1.0 / split.At(r[i]);
      merge_m[i] = chi_square ? k_sigma / merge.At(r[i]) : merge.At(r[i]);
    }
    GrowTables(n);
  }

  // The tables by number of points n, each entry worked out once: the split scale
  // 1 / NoiseScale(n) and the chi-square bound of the merge test (n - 2 degrees of freedom).
  void GrowTables(std::size_t n) {
    for (std::size_t k = inv_split_scale_.size(); k <= n; ++k) {
      const int points = static_cast<int>(k);
      inv_split_scale_.push_back(1.0 / params_.NoiseScale(params_.distance, points));
      chi_square_.push_back(points > 2 ? detail::ChiSquareQuantile(points - 2, params_.noise_alpha)
                                       : 1e300);
    }
  }

  // Runs: cut at gaps beyond the breakpoint bound (across dropouts too).
  void FindRuns(const ScanPoints& pts, std::vector<PointRange>& runs) {
    runs.clear();
    gap_.Update(params_.breakpoint, pts.dphi_rad, pts.range_noise_m);
    gap_.LinkAll(pts, run_finder_.Links(pts.size()));
    run_finder_.AppendRuns(runs);
  }

  // Splits `run` at the point of largest distance / threshold from the chord until all points
  // are within their threshold. Leaves come out in beam order, sharing their split points.
  void Split(const ScanPoints& pts, PointRange run, std::vector<PointRange>& leaves) {
    stack_.clear();
    stack_.push_back(run);
    while (!stack_.empty()) {
      const PointRange r = stack_.back();
      stack_.pop_back();
      int k = -1;
      if (r.size() >= 3) k = FarthestBeyondThreshold(pts, r);
      if (k < 0) {
        leaves.push_back(r);
        continue;
      }
      stack_.push_back({k, r.last});  // right half popped after the left one
      stack_.push_back({r.first, k});
    }
  }

  // The interior beam with the largest normalised chord distance, or -1 if all are within.
  // Two interleaved searches (even and odd beams) keep each other's branches and chains out of
  // the way; the larger ratio wins, the lower beam on a tie: the first maximum, as one finds.
  int FarthestBeyondThreshold(const ScanPoints& pts, PointRange r) const {
    const Eigen::Vector2d a = P(pts, r.first);
    const Eigen::Vector2d d = P(pts, r.last) - a;
    const double len = d.norm();
    if (len <= 0.0) return -1;
    const double inv_len_scale = inv_split_scale_[static_cast<std::size_t>(r.size())] / len;
    const Eigen::Vector2d* xy = pts.xy.data();
    const double* inv_split = inv_split_.data();
    const auto ratio = [&](int i) {  // distance / (T(r_i) NoiseScale(n))
      const double cross = d.x() * (xy[i].y() - a.y()) - d.y() * (xy[i].x() - a.x());
      return std::abs(cross) * inv_len_scale * inv_split[i];
    };
    double worst0 = 1.0, worst1 = 1.0;
    int k0 = -1, k1 = -1;
    int i = r.first + 1;
    for (; i + 1 < r.last; i += 2) {
      const double q0 = ratio(i), q1 = ratio(i + 1);
      const bool up0 = q0 > worst0, up1 = q1 > worst1;
      worst0 = up0 ? q0 : worst0;
      k0 = up0 ? i : k0;
      worst1 = up1 ? q1 : worst1;
      k1 = up1 ? i + 1 : k1;
    }
    if (i < r.last) {
      const double q0 = ratio(i);
      const bool up0 = q0 > worst0;
      worst0 = up0 ? q0 : worst0;
      k0 = up0 ? i : k0;
    }
    if (worst1 > worst0) return k1;
    if (worst0 > worst1 || k0 < 0 || k1 < 0) return k0;
    return std::min(k0, k1);
  }

  // True if the total-least-squares line of `r` fits: its residuals pass the chi-square test
  // (statistical), or every point is within the merge threshold (fixed).
  bool Collinear(const ScanPoints& pts, PointRange r) const {
    const LineMoments m = MomentsOf(pts, r);
    const Line line = m.Fit();
    if (!params_.Statistical(params_.merge_distance)) {
      for (int i = r.first; i <= r.last; ++i) {
        if (line.Distance(P(pts, i)) > merge_[static_cast<std::size_t>(i)]) return false;
      }
      return true;
    }
    double chi2 = 0.0;  // sum of (residual / sigma_i)^2
    for (int i = r.first; i <= r.last; ++i) {
      const double z = line.Distance(P(pts, i)) * merge_[static_cast<std::size_t>(i)];
      chi2 += z * z;
    }
    return chi2 <= chi_square_[static_cast<std::size_t>(r.size())];
  }

  void Merge(const ScanPoints& pts, std::vector<PointRange>& leaves) const {
    if (leaves.size() < 2) return;
    std::size_t out = 0;
    for (std::size_t i = 1; i < leaves.size(); ++i) {
      const PointRange joined{leaves[out].first, leaves[i].last};
      if (Collinear(pts, joined)) {
        leaves[out] = joined;
      } else {
        leaves[++out] = leaves[i];
      }
    }
    leaves.resize(out + 1);
  }

  // Neighbours share their split point. The boundary is placed where it best fits the two
  // lines: each line is fitted away from the corner, then the split index within a few points
  // of the shared point that minimises the squared distances of the points around it is taken.
  // The shared point thus goes to one side, and corner points of the other wall come back.
  void ResolveSharedPoints(const ScanPoints& pts, std::vector<PointRange>& leaves) const {
    constexpr int kWindow = 3;
    for (std::size_t i = 0; i + 1 < leaves.size(); ++i) {
      PointRange& left = leaves[i];
      PointRange& right = leaves[i + 1];
      if (left.last != right.first) continue;
      const int k = left.last;
      const Line l_left = CoreLine(pts, {left.first, k - 1}, {left.first, k - kWindow - 1});
      const Line l_right = CoreLine(pts, {k + 1, right.last}, {k + kWindow + 1, right.last});
      const int lo = std::max(left.first + 1, k - kWindow);
      const int hi = std::min(right.last, k + kWindow);
      // Squared distances of the window's points from both lines, each worked out once.
      const int j0 = lo - 1;
      double d2_left[2 * kWindow + 2], d2_right[2 * kWindow + 2];
      for (int j = j0; j <= hi; ++j) {
        const double dl = l_left.SignedDistance(P(pts, j)), dr = l_right.SignedDistance(P(pts, j));
        d2_left[j - j0] = dl * dl;
        d2_right[j - j0] = dr * dr;
      }
      int best_split = k + 1;
      double best_cost = 1e300;
      for (int split = lo; split <= hi; ++split) {  // left = [.., split - 1], right = [split, ..]
        double cost = 0.0;
        for (int j = j0; j <= hi; ++j) cost += j < split ? d2_left[j - j0] : d2_right[j - j0];
        best_split = cost < best_cost ? split : best_split;
        best_cost = cost < best_cost ? cost : best_cost;
      }
      left.last = best_split - 1;
      right.first = best_split;
    }
    leaves.erase(std::remove_if(leaves.begin(), leaves.end(),
                                [](const PointRange& r) { return r.size() <= 0; }),
                 leaves.end());
  }

  // The line of `core` if it has enough points, else of `fallback`, else the chord of it.
  Line CoreLine(const ScanPoints& pts, PointRange fallback, PointRange core) const {
    const PointRange r = core.size() >= 3 ? core : fallback;
    if (r.size() >= 2) return MomentsOf(pts, r).Fit();
    return Line::Through(P(pts, fallback.first), P(pts, fallback.first) + Eigen::Vector2d(1e-3, 0));
  }

  IepfParams params_;
  ScanPreprocessor pre_;
  RunFinder run_finder_;
  GapBound gap_;
  std::vector<BeamRange> ranges_;
  std::vector<PointRange> candidates_, runs_, leaves_, stack_;
  std::vector<double> inv_split_, merge_;
  std::vector<double> inv_split_scale_, chi_square_;  ///< by number of points (GrowTables)
};

}  // namespace navmap
