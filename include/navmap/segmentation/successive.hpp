#pragma once
/// @file
/// The machinery shared by the successive segmenters (SEF and LT): a rule decides, point by
/// point (valid beam by valid beam), whether the next point continues the current run. The
/// same rule serves the batch API and the successive API (push beams as they arrive; a segment
/// is emitted once complete): the batch loops make the rule's calls that Step() makes,
/// in the same order (or, for a rule that looks at two neighbours only, decide every pair with
/// the same test), and both refit with the same code, so both produce identical segments.
/// An invalid beam closes the open run only once no later point could bridge the gap (the
/// rule's max_gap()); until then the run waits for the next valid beam.

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <type_traits>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/segmentation/refit.hpp"
#include "navmap/segmentation/runs.hpp"
#include "navmap/segmentation/scan_points.hpp"

namespace navmap {

namespace detail {
/// Rule::kResolvesBoundary if the rule declares it, else false.
template <class Rule, class = void>
struct ResolvesBoundary : std::false_type {};
template <class Rule>
struct ResolvesBoundary<Rule, std::void_t<decltype(Rule::kResolvesBoundary)>>
    : std::bool_constant<Rule::kResolvesBoundary> {};
}  // namespace detail

/// Runs a Rule over the points (the valid beams). Rule provides: Params; explicit
/// Rule(const Params&); void Prepare(const ScanPoints&); void Start(const ScanPoints&, int j);
/// bool Accept(const ScanPoints&, int j) (j-1 is the run's last point; updates the state);
/// int max_gap() (the largest beam gap a run can span: a dropout of more beams closes it at
/// once); const PostParams& post(); const RangeThreshold& trim_threshold(); and
/// static constexpr bool kStateless: true when Accept(j) depends on points j-1 and j alone.
/// A rule with static constexpr bool kResolvesBoundary = true (LT) moves the boundary between a
/// run its test ended and the next one once that one has its seed (seed_points()): then
/// ended_by_test(), RunMoments(), run_points() and Resolve(pts, a, a_moments, s, last). The
/// successive API holds such a run until the next one has its seed, so a segment can come a
/// few beams after the beam that closed it, and one beam can complete two segments: Push
/// returns one and keeps the other for the next call, and End() is called until it returns
/// nothing.
/// A stateless rule also provides void LinkAll(const ScanPoints&, unsigned char* link), which
/// sets link[j] = Accept(j) for every j in [1, size); a stateful one
/// void FindAll(const ScanPoints&, RunFinder&, std::vector<PointRange>&,
/// std::vector<LineMoments>&), the ranges that Start and Accept, called point by point, give,
/// with the moments of their points (exactly LineMoments::Of of them).
template <class Rule>
class SuccessiveSegmenter {
 public:
  using Params = typename Rule::Params;

  explicit SuccessiveSegmenter(const Params& params = {})
      : params_(Checked(params)), rule_(params), batch_rule_(params) {}

  [[nodiscard]] const Params& params() const { return params_; }

  // ---- Batch API ------------------------------------------------------------------------
  /// Segments a whole scan.
  [[nodiscard]] SegmentationResult Run(const Scan& scan) {
    SegmentationResult out;
    Run(scan, out);
    return out;
  }
  /// Segments a whole scan into `out`, reusing its storage.
  void Run(const Scan& scan, SegmentationResult& out) {
    const ScanPoints& pts = Preprocess(scan);
    FindRanges(pts, ranges_);
    // = Refit(pts, ranges_, out), with the moments the rule worked out on the way, if any
    RefitAll(pts, point_ranges_, point_moments_.empty() ? nullptr : point_moments_.data(),
             rule_.post(), rule_.trim_threshold(), out);
  }
  /// Phase 1 (t_pre): the Cartesian points.
  const ScanPoints& Preprocess(const Scan& scan) { return pre_.Run(scan); }
  /// Phase 2 (t_seg): the candidate beam ranges. Each point gets the decision that Step() gives
  /// it, so batch and successive runs are identical.
  void FindRanges(const ScanPoints& pts, std::vector<BeamRange>& ranges) {
    point_ranges_.clear();
    point_moments_.clear();
    batch_rule_.Prepare(pts);  // its own copy: a scan may be streamed meanwhile
    if constexpr (Rule::kStateless) {
      // Every link is decided in one pass, then the runs are read off: no branch per point.
      batch_rule_.LinkAll(pts, runs_.Links(pts.size()));
      runs_.AppendRuns(point_ranges_);
    } else {
      batch_rule_.FindAll(pts, runs_, point_ranges_, point_moments_);
    }
    ranges.resize(point_ranges_.size());
    for (std::size_t k = 0; k < ranges.size(); ++k) ranges[k] = pts.BeamsOf(point_ranges_[k]);
  }
  /// Phase 3 (t_post): refit and filter every candidate.
  void Refit(const ScanPoints& pts, const std::vector<BeamRange>& ranges, SegmentationResult& out) const {
    RefitAll(pts, ranges, rule_.post(), rule_.trim_threshold(), out);
  }

  // ---- Successive API -------------------------------------------------------------------
  /// Starts a new scan from `sensor`.
  void Begin(const SensorModel& sensor) {
    sensor_ = sensor;
    // Emptied, not freed: the next scan reuses the storage.
    stream_.xy.clear();
    stream_.range_m.clear();
    stream_.beam.clear();
    stream_.dropouts.clear();
    stream_.num_beams = 0;
    stream_.invalid = BeamCounts{};
    stream_.dphi_rad = sensor.angular_resolution_rad;
    // Not stated: no scan to estimate it from yet, so the fallback of ScanPreprocessor.
    stream_.range_noise_m =
        sensor.range_noise_m > 0.0 ? sensor.range_noise_m : kFallbackRangeNoiseM;
    stream_.range_noise_per_m = RangeNoiseGrowthOf(sensor);
    stream_diag_ = SegmentationDiagnostics{};
    open_ = false;
    prepared_ = false;
    last_angle_rad_ = 0.0;
    pending_.reset();
    ready_.clear();
    ended_ = false;
  }
  /// Feeds the next beam (in increasing angle); returns a segment it completed, if any (the
  /// oldest one not yet returned).
  std::optional<Segment> Push(double range_m, double angle_rad) {
    PushBeam(range_m, angle_rad);
    return PopReady();
  }
  /// Ends the scan; returns the next segment not yet returned, if any. Called until it returns
  /// nothing (with boundary resolution, two segments can still be due).
  std::optional<Segment> End() {
    if (!ended_) {
      ended_ = true;
      ClosePending();
      Emit(Close(stream_.size() - 1));
    }
    return PopReady();
  }
  /// Diagnostics of the scan being streamed.
  [[nodiscard]] const SegmentationDiagnostics& stream_diagnostics() const { return stream_diag_; }

 private:
  static const Params& Checked(const Params& p) {
    ThrowIfInvalid(p.Validate());
    return p;
  }

  void PushBeam(double range_m, double angle_rad) {
    const int i = stream_.num_beams;
    if (stream_.dphi_rad <= 0.0 && i == 1) stream_.dphi_rad = std::abs(angle_rad - last_angle_rad_);
    last_angle_rad_ = angle_rad;
    const BeamStatus status = ClassifyBeam(range_m, sensor_);
    const bool valid = status == BeamStatus::kValid;
    const int j = stream_.size();  // the index this beam's point gets, if valid
    if (valid) {
      if (j > 0 && stream_.beam.back() != i - 1) stream_.dropouts.push_back(j);
      // The beam angles of a scanner repeat from scan to scan: their cosines and sines are kept.
      const Eigen::Vector2d& cs = CosSin(i, angle_rad);
      stream_.xy.emplace_back(range_m * cs.x(), range_m * cs.y());
      stream_.range_m.push_back(range_m);
      stream_.beam.push_back(i);
    }
    ++stream_.num_beams;
    stream_.invalid.Count(status);
    ++stream_diag_.beams;
    stream_diag_.invalid_beams.Count(status);
    if (!prepared_ && (i >= 1 || stream_.dphi_rad > 0.0)) {
      rule_.Prepare(stream_);
      prepared_ = true;
    }
    if (valid) {
      Step(stream_, j);
      return;
    }
    // An invalid beam: the run stays open while a later point could still bridge the gap.
    if (open_ && (!prepared_ || i + 1 - stream_.beam.back() > rule_.max_gap())) {
      ClosePending();
      Emit(Close(j - 1));
    }
  }

  const Eigen::Vector2d& CosSin(int i, double angle_rad) {
    const auto k = static_cast<std::size_t>(i);
    if (k >= trig_angle_.size()) {
      trig_angle_.resize(k + 1, std::nan(""));
      trig_.resize(k + 1);
    }
    if (!(trig_angle_[k] == angle_rad)) {
      trig_angle_[k] = angle_rad;
      trig_[k] = {std::cos(angle_rad), std::sin(angle_rad)};
    }
    return trig_[k];
  }

  // Advances the run by point j; the ranges it completes go to ready_.
  void Step(const ScanPoints& pts, int j) {
    if (open_ && rule_.Accept(pts, j)) {
      ResolvePending(pts, j);
      return;
    }
    const std::optional<PointRange> closed = Close(j - 1);
    ClosePending();  // the run after it ended before its seed: nothing to resolve
    if (!Hold(closed)) Emit(closed);
    open_ = true;
    first_ = j;
    rule_.Start(pts, j);
  }
  // A run the rule's test ended is held for the boundary step (kResolvesBoundary); true if held.
  bool Hold(const std::optional<PointRange>& closed) {
    if constexpr (kResolves) {
      if (closed && rule_.ended_by_test()) {
        pending_ = closed;
        pending_moments_ = rule_.RunMoments();
        return true;
      }
    }
    return false;
  }
  // Once the run after a held one has its seed (point j its last), their boundary is resolved
  // as the batch API resolves it, and the held one is complete.
  void ResolvePending([[maybe_unused]] const ScanPoints& pts, [[maybe_unused]] int j) {
    if constexpr (kResolves) {
      if (!pending_ || rule_.run_points() < rule_.seed_points()) return;
      first_ = rule_.Resolve(pts, *pending_, pending_moments_, first_, j);
      ClosePending();
    }
  }
  void ClosePending() {
    if (pending_) Emit(pending_, &pending_moments_);
    pending_.reset();
  }
  std::optional<PointRange> Close(int last) {
    if (!open_) return std::nullopt;
    open_ = false;
    return PointRange{first_, last};
  }
  // Refits range r (with its moments, if given) into ready_ when it passes the filters.
  void Emit(std::optional<PointRange> r, const LineMoments* moments = nullptr) {
    if (!r) return;
    Segment s;
    if (RefitSegmentInto(stream_, *r, rule_.post(), rule_.trim_threshold(), stream_diag_, s,
                         moments)) {
      ready_.push_back(s);
    }
  }
  std::optional<Segment> PopReady() {
    if (ready_.empty()) return std::nullopt;
    Segment s = ready_.front();
    ready_.pop_front();
    return s;
  }

  static constexpr bool kResolves = detail::ResolvesBoundary<Rule>::value;

  Params params_;
  Rule rule_;        // the successive API's
  Rule batch_rule_;  // the batch API's
  ScanPreprocessor pre_;
  std::vector<BeamRange> ranges_;
  std::vector<PointRange> point_ranges_;  // batch scratch
  std::vector<LineMoments> point_moments_;  // batch: their moments, if the rule has them
  RunFinder runs_;                        // batch scratch
  bool open_ = false;
  int first_ = 0;
  // Successive state.
  SensorModel sensor_;
  ScanPoints stream_;
  std::vector<double> trig_angle_;     // the angle last seen at beam i
  std::vector<Eigen::Vector2d> trig_;  // its (cos, sin)
  SegmentationDiagnostics stream_diag_;
  bool prepared_ = false;
  double last_angle_rad_ = 0.0;
  std::optional<PointRange> pending_;  // a run the test ended, held until the next has its seed
  LineMoments pending_moments_;        // its moments
  std::deque<Segment> ready_;          // completed segments not yet returned
  bool ended_ = false;                 // End() has closed the scan
};

}  // namespace navmap
