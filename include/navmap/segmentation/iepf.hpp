#pragma once
/// @file
/// Iterative End Point Fit with merge (split-and-merge; paper section 4, Figs. 6-7).
/// 1. Runs: the scan is cut at invalid beams and at gaps beyond the adaptive breakpoint bound.
/// 2. Split: the chord P_i P_j of a range; the point P_k farthest from it relative to its
///    range-adaptive threshold splits the range into [i, k] and [k, j] until every point is
///    within its threshold. An explicit stack replaces recursion.
/// 3. Merge: neighbours whose joint total-least-squares line keeps every point within the merge
///    threshold become one.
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
    Refit(pts, ranges_, out);
  }
  /// Phase 1 (t_pre).
  const ScanPoints& Preprocess(const Scan& scan) { return pre_.Run(scan); }

  /// Phase 2 (t_seg): runs, split, merge, shared split points resolved.
  void FindRanges(const ScanPoints& pts, std::vector<BeamRange>& ranges) {
    ranges.clear();
    PrepareThresholds(pts);
    FindRuns(pts, runs_);
    for (const BeamRange& run : runs_) {
      leaves_.clear();
      Split(pts, run, leaves_);
      if (params_.merge) Merge(pts, leaves_);
      ResolveSharedPoints(pts, leaves_);
      ranges.insert(ranges.end(), leaves_.begin(), leaves_.end());
    }
  }

  /// Phase 3 (t_post).
  void Refit(const ScanPoints& pts, const std::vector<BeamRange>& ranges,
             SegmentationResult& out) const {
    out.segments.clear();
    out.diagnostics = SegmentationDiagnostics{};
    out.diagnostics.beams = pts.size();
    out.diagnostics.invalid_beams = pts.invalid;
    for (const BeamRange& r : ranges) {
      if (auto s = RefitSegment(pts, r, params_.post, params_.distance, out.diagnostics)) {
        out.segments.push_back(*s);
      }
    }
  }

 private:
  const Eigen::Vector2d& P(const ScanPoints& pts, int i) const {
    return pts.xy[static_cast<std::size_t>(i)];
  }

  void PrepareThresholds(const ScanPoints& pts) {
    inv_split_.resize(pts.range_m.size());
    merge_.resize(pts.range_m.size());
    for (std::size_t i = 0; i < pts.range_m.size(); ++i) {
      inv_split_[i] = 1.0 / params_.distance.At(pts.range_m[i], pts.sigma_m);
      merge_[i] = params_.merge_distance.At(pts.range_m[i], pts.sigma_m);
    }
  }

  void FindRuns(const ScanPoints& pts, std::vector<BeamRange>& runs) const {
    runs.clear();
    const GapBound gap = GapBound::For(params_.breakpoint, pts.dphi_rad, pts.sigma_m);
    int first = -1;
    for (int i = 0; i < pts.size(); ++i) {
      const bool valid = pts.valid[static_cast<std::size_t>(i)] != 0;
      const bool breaks = first >= 0 && (!valid || gap.Breaks(pts, i));
      if (breaks) {
        runs.push_back({first, i - 1});
        first = -1;
      }
      if (valid && first < 0) first = i;
    }
    if (first >= 0) runs.push_back({first, pts.size() - 1});
  }

  // Splits `run` at the point of largest distance / threshold from the chord until all points
  // are within their threshold. Leaves come out in beam order, sharing their split points.
  void Split(const ScanPoints& pts, BeamRange run, std::vector<BeamRange>& leaves) {
    stack_.clear();
    stack_.push_back(run);
    while (!stack_.empty()) {
      const BeamRange r = stack_.back();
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
  int FarthestBeyondThreshold(const ScanPoints& pts, BeamRange r) const {
    const Eigen::Vector2d a = P(pts, r.first);
    const Eigen::Vector2d d = P(pts, r.last) - a;
    const double len = d.norm();
    if (len <= 0.0) return -1;
    const double inv_len = 1.0 / len;
    double worst = 1.0;
    int k = -1;
    for (int i = r.first + 1; i < r.last; ++i) {
      const Eigen::Vector2d& p = P(pts, i);
      const double cross = d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x());
      const double ratio = std::abs(cross) * inv_len * inv_split_[static_cast<std::size_t>(i)];
      if (ratio > worst) {
        worst = ratio;
        k = i;
      }
    }
    return k;
  }

  // True if the total-least-squares line of `r` keeps every point within the merge threshold.
  bool Collinear(const ScanPoints& pts, BeamRange r) const {
    const LineMoments m = MomentsOf(pts, r);
    const Line line = m.Fit();
    for (int i = r.first; i <= r.last; ++i) {
      if (line.Distance(P(pts, i)) > merge_[static_cast<std::size_t>(i)]) return false;
    }
    return true;
  }

  void Merge(const ScanPoints& pts, std::vector<BeamRange>& leaves) const {
    if (leaves.size() < 2) return;
    std::size_t out = 0;
    for (std::size_t i = 1; i < leaves.size(); ++i) {
      const BeamRange joined{leaves[out].first, leaves[i].last};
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
  void ResolveSharedPoints(const ScanPoints& pts, std::vector<BeamRange>& leaves) const {
    constexpr int kWindow = 3;
    for (std::size_t i = 0; i + 1 < leaves.size(); ++i) {
      BeamRange& left = leaves[i];
      BeamRange& right = leaves[i + 1];
      if (left.last != right.first) continue;
      const int k = left.last;
      const Line l_left = CoreLine(pts, {left.first, k - 1}, {left.first, k - kWindow - 1});
      const Line l_right = CoreLine(pts, {k + 1, right.last}, {k + kWindow + 1, right.last});
      const int lo = std::max(left.first + 1, k - kWindow);
      const int hi = std::min(right.last, k + kWindow);
      int best_split = k + 1;
      double best_cost = 1e300;
      for (int split = lo; split <= hi; ++split) {  // left = [.., split - 1], right = [split, ..]
        double cost = 0.0;
        for (int j = lo - 1; j <= hi; ++j) {
          const double d = (j < split ? l_left : l_right).SignedDistance(P(pts, j));
          cost += d * d;
        }
        if (cost < best_cost) {
          best_cost = cost;
          best_split = split;
        }
      }
      left.last = best_split - 1;
      right.first = best_split;
    }
    leaves.erase(std::remove_if(leaves.begin(), leaves.end(),
                                [](const BeamRange& r) { return r.size() <= 0; }),
                 leaves.end());
  }

  // The line of `core` if it has enough points, else of `fallback`, else the chord of it.
  Line CoreLine(const ScanPoints& pts, BeamRange fallback, BeamRange core) const {
    const BeamRange r = core.size() >= 3 ? core : fallback;
    if (r.size() >= 2) return MomentsOf(pts, r).Fit();
    return Line::Through(P(pts, fallback.first), P(pts, fallback.first) + Eigen::Vector2d(1e-3, 0));
  }

  IepfParams params_;
  ScanPreprocessor pre_;
  std::vector<BeamRange> ranges_, runs_, leaves_, stack_;
  std::vector<double> inv_split_, merge_;
};

}  // namespace navmap
