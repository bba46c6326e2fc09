#pragma once
/// @file
/// Post-processing shared by all segmenters (the paper's t_post): mixed-pixel trimming of the
/// end points, the total-least-squares refit (paper eqs. 4-6 in normal form), residuals,
/// covariance, and the minimum points / length filters. Nothing is dropped silently: every
/// removed point is counted in SegmentationDiagnostics.

#include <algorithm>
#include <optional>
#include <vector>

#include "navmap/geometry/line_fit.hpp"
#include "navmap/segmentation/params.hpp"
#include "navmap/segmentation/scan_points.hpp"
#include "navmap/segmentation/segment.hpp"

namespace navmap {

/// What a segmentation met and dropped, with the reason.
struct SegmentationDiagnostics {
  long beams = 0;                 ///< beams seen
  BeamCounts invalid_beams;       ///< invalid beams (they always end a segment)
  long candidates = 0;            ///< candidate segments before the filters
  long segments = 0;              ///< segments kept
  long points_in_segments = 0;    ///< points of the kept segments
  long dropped_few_points = 0;    ///< candidates with fewer than min_points
  long dropped_short = 0;         ///< candidates shorter than min_length_m
  long points_dropped = 0;        ///< valid points of dropped candidates
  long points_trimmed = 0;        ///< mixed-pixel end points removed

  SegmentationDiagnostics& operator+=(const SegmentationDiagnostics& o) {
    beams += o.beams;
    invalid_beams += o.invalid_beams;
    candidates += o.candidates;
    segments += o.segments;
    points_in_segments += o.points_in_segments;
    dropped_few_points += o.dropped_few_points;
    dropped_short += o.dropped_short;
    points_dropped += o.points_dropped;
    points_trimmed += o.points_trimmed;
    return *this;
  }
};

struct SegmentationResult {
  std::vector<Segment> segments;  ///< in beam order, in the sensor frame
  SegmentationDiagnostics diagnostics;
};

/// The total-least-squares moments of the points in `range`.
inline LineMoments MomentsOf(const ScanPoints& pts, BeamRange range) {
  if (range.size() <= 0) return LineMoments();
  return LineMoments::Of(pts.xy.data() + range.first, range.size());
}

/// Mean and max distance of the points of `range` from segment `s` (clamped to its ends).
inline void Residuals(const ScanPoints& pts, BeamRange range, Segment& s) {
  const Eigen::Vector2d d = s.end - s.start;
  const double len2 = d.squaredNorm();
  double sum = 0.0, worst = 0.0;
  for (int i = range.first; i <= range.last; ++i) {
    const Eigen::Vector2d& p = pts.xy[static_cast<std::size_t>(i)];
    const double t = (p - s.start).dot(d);
    // Inside the ends the distance is the line's (no square root); beyond, the end point's.
    const double dist = t >= 0.0 && t <= len2 ? std::abs(s.line.SignedDistance(p)) : s.DistanceTo(p);
    sum += dist;
    worst = std::max(worst, dist);
  }
  s.mean_residual_m = sum / range.size();
  s.max_residual_m = worst;
}

/// Refits one candidate range of valid beams into a segment, or returns nothing (counted in
/// `diag`) if it does not pass the filters. `threshold` is the segmenter's point-to-line
/// threshold, used as the floor of the mixed-pixel test.
inline std::optional<Segment> RefitSegment(const ScanPoints& pts, BeamRange range,
                                           const PostParams& post, const RangeThreshold& threshold,
                                           SegmentationDiagnostics& diag) {
  ++diag.candidates;
  // Trimming only removes points: a candidate already too small is dropped before any fit.
  if (range.size() < post.min_points) {
    ++diag.dropped_few_points;
    diag.points_dropped += std::max(0, range.size());
    return std::nullopt;
  }
  auto at = [&](int i) -> const Eigen::Vector2d& { return pts.xy[static_cast<std::size_t>(i)]; };
  LineMoments m = MomentsOf(pts, range);
  Line line = m.count() >= 2 ? m.Fit() : Line();
  // Mixed pixels sit between two surfaces, at the end of the segment: drop end points that are
  // farther off the line than both the noise bound and the segmenter's threshold.
  if (post.trim_mixed_pixels) {
    for (int pass = 0; pass < 2 && range.size() > 2; ++pass) {
      const auto limit = [&](int i) {
        return std::max(post.trim_sigmas * pts.sigma_m,
                        threshold.At(pts.range_m[static_cast<std::size_t>(i)], pts.sigma_m));
      };
      const bool trim_first = line.Distance(at(range.first)) > limit(range.first);
      const bool trim_last = line.Distance(at(range.last)) > limit(range.last);
      if (!trim_first && !trim_last) break;
      if (trim_first) m.Remove(at(range.first++));
      if (trim_last) m.Remove(at(range.last--));
      diag.points_trimmed += (trim_first ? 1 : 0) + (trim_last ? 1 : 0);
      line = m.Fit();
    }
  }
  if (range.size() < post.min_points) {
    ++diag.dropped_few_points;
    diag.points_dropped += std::max(0, range.size());
    return std::nullopt;
  }
  Segment s;
  s.line = line;
  s.start = line.Project(at(range.first));
  s.end = line.Project(at(range.last));
  if (s.length() < post.min_length_m) {
    ++diag.dropped_short;
    diag.points_dropped += range.size();
    return std::nullopt;
  }
  s.num_points = range.size();
  s.first_beam = range.first;
  s.last_beam = range.last;
  Residuals(pts, range, s);
  // Point noise: the sensor's, or the residual scatter if that is larger (model misfit).
  const double dof = std::max(1, s.num_points - 2);
  const double sigma2 = std::max(pts.sigma_m * pts.sigma_m, m.SquaredResidualSum(line) / dof);
  s.covariance = m.Covariance(line, sigma2);
  ++diag.segments;
  diag.points_in_segments += s.num_points;
  return s;
}

}  // namespace navmap
