#pragma once
/// @file
/// Post-processing shared by all segmenters (the paper's t_post): mixed-pixel trimming of the
/// end points, the total-least-squares refit (paper eqs. 4-6 in normal form), residuals,
/// covariance, and the minimum points / length filters. Nothing is dropped silently: every
/// removed point is counted in SegmentationDiagnostics. A candidate's points are the valid
/// beams of its beam range: invalid beams inside it (bridged dropouts) are not points of it.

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
  BeamCounts invalid_beams;       ///< invalid beams (never points of a segment)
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
inline LineMoments MomentsOf(const ScanPoints& pts, PointRange range) {
  if (range.size() <= 0) return LineMoments();
  return LineMoments::Of(pts.xy.data() + range.first, range.size());
}

/// Mean and max distance of the points of `range` from segment `s` (clamped to its ends).
inline void Residuals(const ScanPoints& pts, PointRange range, Segment& s) {
  const Eigen::Vector2d d = s.end - s.start;
  const double len2 = d.squaredNorm();
  const Eigen::Vector2d start = s.start;
  const Line line = s.line;
  const auto inside = [&](const Eigen::Vector2d& p) {
    const double t = (p - start).dot(d);
    return t >= 0.0 && t <= len2;
  };
  // Inside the ends the distance is the line's (no square root); beyond, the end point's.
  const auto distance = [&](const Eigen::Vector2d& p) {
    return inside(p) ? std::abs(line.SignedDistance(p)) : s.DistanceTo(p);
  };
  const Eigen::Vector2d* xy = pts.xy.data();
  double sum = 0.0, worst = 0.0;
  for (int i = range.first; i <= range.last; ++i) {
    const double di = distance(xy[i]);
    sum += di;
    worst = std::max(worst, di);
  }
  s.mean_residual_m = sum / range.size();
  s.max_residual_m = worst;
}

namespace detail {

/// One candidate on its way through the refit: the stages below are the steps of RefitSegment.
/// RefitAll runs each stage over a block of candidates before the next one, so that the long
/// dependency chains of neighbouring fits (square roots, divisions) overlap instead of adding up.
struct RefitWork {
  PointRange range;
  LineMoments moments;
  bool has_moments = false;  ///< `moments` are those of `range` already
  Line line;
  bool trim_more = true;  ///< the last trimming pass removed a point (or none ran yet)
};

/// The limits of the mixed-pixel test of one scan.
struct TrimLimits {
  double noise_m = 0.0;  ///< post.trim_sigmas * sigma
  ScanThreshold threshold;
  static TrimLimits For(const PostParams& post, const RangeThreshold& t, const ScanPoints& pts) {
    return {post.trim_sigmas * pts.range_noise_m,
            ScanThreshold::For(t, pts.range_noise_m, pts.range_noise_per_m)};
  }
  /// The limit for point p (sensor frame) off `line`: the noise bound, or the segmenter's
  /// threshold with its growth taken over the part of the range across the beam, |p . d| for
  /// the line's direction d (r sin of the incidence angle). A range error lies along the beam
  /// and moves a point off a line it meets head-on by itself, not by its range times a growth:
  /// a far wall seen head-on keeps the noise bound, and the points beside it on the walls that
  /// meet it at its corners are dropped instead of pulling it towards the robot.
  [[nodiscard]] double At(const Eigen::Vector2d& p, const Line& line) const {
    return std::max(noise_m, threshold.At(std::abs(p.dot(line.direction()))));
  }
};

/// Stage 1: moments and least-squares line of the candidate.
inline void FitStage(const ScanPoints& pts, RefitWork& w) {
  if (!w.has_moments) w.moments = LineMoments::Of(pts.xy.data() + w.range.first, w.range.size());
  w.line = w.moments.count() >= 2 ? w.moments.Fit() : Line();
}

/// Stage 2, one pass of at most two: mixed pixels sit between two surfaces, at the end of the
/// segment, and so do the points of the next walls at a far wall's corners; end points farther
/// off the line than both the noise bound and the segmenter's threshold (its growth taken across
/// the beam, TrimLimits::At) are dropped and the line refitted.
inline void TrimPass(const ScanPoints& pts, const TrimLimits& limits, RefitWork& w,
                     SegmentationDiagnostics& diag) {
  PointRange& r = w.range;
  if (!w.trim_more || r.size() <= 2) {
    w.trim_more = false;
    return;
  }
  const Eigen::Vector2d* xy = pts.xy.data();
  const bool trim_first = w.line.Distance(xy[r.first]) > limits.At(xy[r.first], w.line);
  const bool trim_last = w.line.Distance(xy[r.last]) > limits.At(xy[r.last], w.line);
  w.trim_more = trim_first || trim_last;
  if (!w.trim_more) return;
  if (trim_first) w.moments.Remove(xy[r.first++]);
  if (trim_last) w.moments.Remove(xy[r.last--]);
  diag.points_trimmed += (trim_first ? 1 : 0) + (trim_last ? 1 : 0);
  w.line = w.moments.Fit();
}

/// Stage 3: the filters, then the segment with its residuals and covariance.
inline bool FinishStage(const ScanPoints& pts, const PostParams& post, const RefitWork& w,
                        SegmentationDiagnostics& diag, Segment& s) {
  const PointRange& range = w.range;
  if (range.size() < post.min_points) {
    ++diag.dropped_few_points;
    diag.points_dropped += std::max(0, range.size());
    return false;
  }
  const Eigen::Vector2d* xy = pts.xy.data();
  s.line = w.line;
  s.start = w.line.Project(xy[range.first]);
  s.end = w.line.Project(xy[range.last]);
  if (s.length() < post.min_length_m) {
    ++diag.dropped_short;
    diag.points_dropped += range.size();
    return false;
  }
  s.num_points = range.size();
  s.first_beam = pts.beam[static_cast<std::size_t>(range.first)];
  s.last_beam = pts.beam[static_cast<std::size_t>(range.last)];
  Residuals(pts, range, s);
  // Point noise: the sensor's, or the residual scatter if that is larger (model misfit).
  const double dof = std::max(1, s.num_points - 2);
  const double sigma2 =
      std::max(pts.range_noise_m * pts.range_noise_m, w.moments.SquaredResidualSum(w.line) / dof);
  s.covariance = w.moments.Covariance(w.line, sigma2);
  ++diag.segments;
  diag.points_in_segments += s.num_points;
  return true;
}

}  // namespace detail

/// Refits the candidate of points `range` into `s`, or returns false (counted in `diag`) if
/// it does not pass the filters. `threshold` is the segmenter's point-to-line threshold, used
/// as the floor of the mixed-pixel test. `moments`, if not null, are those of `range`'s points
/// (then not worked out again).
inline bool RefitSegmentInto(const ScanPoints& pts, PointRange range, const PostParams& post,
                             const RangeThreshold& threshold, SegmentationDiagnostics& diag,
                             Segment& s, const LineMoments* moments = nullptr) {
  ++diag.candidates;
  // Trimming only removes points: a candidate already too small is dropped before any fit.
  if (range.size() < post.min_points) {
    ++diag.dropped_few_points;
    diag.points_dropped += std::max(0, range.size());
    return false;
  }
  detail::RefitWork w;
  w.range = range;
  w.has_moments = moments != nullptr;
  if (moments != nullptr) w.moments = *moments;
  detail::FitStage(pts, w);
  if (post.trim_mixed_pixels) {
    const auto limits = detail::TrimLimits::For(post, threshold, pts);
    for (int pass = 0; pass < 2; ++pass) detail::TrimPass(pts, limits, w, diag);
  }
  return detail::FinishStage(pts, post, w, diag, s);
}

/// Refits the candidate of points `range` into a segment, or returns nothing (counted in
/// `diag`) if it does not pass the filters. `threshold` is the segmenter's point-to-line
/// threshold, used as the floor of the mixed-pixel test.
inline std::optional<Segment> RefitSegment(const ScanPoints& pts, PointRange range,
                                           const PostParams& post, const RangeThreshold& threshold,
                                           SegmentationDiagnostics& diag) {
  Segment s;
  if (!RefitSegmentInto(pts, range, post, threshold, diag, s)) return std::nullopt;
  return s;
}
/// The same for the valid beams of a beam range.
inline std::optional<Segment> RefitSegment(const ScanPoints& pts, BeamRange range,
                                           const PostParams& post, const RangeThreshold& threshold,
                                           SegmentationDiagnostics& diag) {
  return RefitSegment(pts, pts.PointsOf(range), post, threshold, diag);
}

/// Phase 3 (t_post) of a whole scan: RefitSegment for every candidate, the points
/// range_of(k) for k < count, in order, into `out`. `moments`, if not null, holds each
/// candidate's moments (LineMoments::Of of its points; then they are not worked out again).
/// Candidates too small for a fit are counted without a branch each; the others go through
/// the stages a block at a time (same arithmetic, same results).
template <class ToPoints>
void RefitEach(const ScanPoints& pts, std::size_t count, ToPoints&& range_of,
               const LineMoments* moments, const PostParams& post,
               const RangeThreshold& threshold, SegmentationResult& out) {
  out.segments.clear();
  out.diagnostics = SegmentationDiagnostics{};
  SegmentationDiagnostics& diag = out.diagnostics;
  diag.beams = pts.num_beams;
  diag.invalid_beams = pts.invalid;
  diag.candidates = static_cast<long>(count);
  const auto limits = detail::TrimLimits::For(post, threshold, pts);
  constexpr int kBlock = 16;
  detail::RefitWork block[kBlock];
  std::size_t next = 0;
  while (next < count) {
    // Gather up to kBlock candidates that can be fitted; count the others.
    int size = 0;
    long few = 0, few_points = 0;
    for (; next < count && size < kBlock; ++next) {
      const PointRange r = range_of(next);
      const bool fit = r.size() >= post.min_points;
      block[size].range = r;
      block[size].trim_more = true;
      block[size].has_moments = moments != nullptr;
      if (moments != nullptr) block[size].moments = moments[next];
      size += fit ? 1 : 0;
      few += fit ? 0 : 1;
      few_points += fit ? 0 : std::max(0, r.size());
    }
    diag.dropped_few_points += few;
    diag.points_dropped += few_points;
    for (int k = 0; k < size; ++k) detail::FitStage(pts, block[k]);
    if (post.trim_mixed_pixels) {
      for (int pass = 0; pass < 2; ++pass) {
        for (int k = 0; k < size; ++k) detail::TrimPass(pts, limits, block[k], diag);
      }
    }
    Segment s;
    for (int k = 0; k < size; ++k) {
      if (detail::FinishStage(pts, post, block[k], diag, s)) out.segments.push_back(s);
    }
  }
}

/// RefitEach over candidates given by their beams (the points of their valid beams).
inline void RefitAll(const ScanPoints& pts, const std::vector<BeamRange>& ranges,
                     const PostParams& post, const RangeThreshold& threshold,
                     SegmentationResult& out) {
  RefitEach(pts, ranges.size(), [&](std::size_t k) { return pts.PointsOf(ranges[k]); }, nullptr,
            post, threshold, out);
}
/// RefitEach over candidates given by their points (and their moments, if not null).
inline void RefitAll(const ScanPoints& pts, const std::vector<PointRange>& ranges,
                     const LineMoments* moments, const PostParams& post,
                     const RangeThreshold& threshold, SegmentationResult& out) {
  RefitEach(pts, ranges.size(), [&](std::size_t k) { return ranges[k]; }, moments, post,
            threshold, out);
}

}  // namespace navmap
