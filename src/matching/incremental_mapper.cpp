#include "navmap/matching/incremental_mapper.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <string>

namespace navmap {

namespace {

/// Adds the milliseconds of its lifetime to a StepResult field: one timer per timed phase.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total_ms) : total_ms_(total_ms), start_(Clock::now()) {}
  ~ScopedTimer() {
    total_ms_ += std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  using Clock = std::chrono::steady_clock;
  double& total_ms_;
  Clock::time_point start_;
};

bool FromOdometry(Prediction p) {
  return p == Prediction::kOdometry || p == Prediction::kOdometryStep;
}

/// Segments whose beams index `scan` (first_beam <= last_beam < scan.size()).
[[maybe_unused]] bool BeamsIndexScan(const std::vector<Segment>& segments, const Scan& scan) {
  return std::all_of(segments.begin(), segments.end(), [&scan](const Segment& s) {
    return s.first_beam >= 0 && s.first_beam <= s.last_beam &&
           static_cast<std::size_t>(s.last_beam) < scan.size();
  });
}

/// Throws InvalidArgument naming the first caller-provided segment whose beams do not index
/// `scan`.
void CheckSegmentBeams(const std::vector<Segment>& segments, const Scan& scan) {
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const Segment& s = segments[k];
    if (s.first_beam >= 0 && s.first_beam <= s.last_beam &&
        static_cast<std::size_t>(s.last_beam) < scan.size()) {
      continue;
    }
    throw InvalidArgument("IncrementalMapper::Process: segment " + std::to_string(k) +
                          " has beams " + std::to_string(s.first_beam) + ".." +
                          std::to_string(s.last_beam) + ", not a range of the scan's " +
                          std::to_string(scan.size()) + " beams (0 <= first_beam <= last_beam < " +
                          std::to_string(scan.size()) + ")");
  }
}

/// RMS range of the scan's valid beams [m] (0 without one).
double RmsRange(const Scan& scan) {
  double sum2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!scan.valid(i)) continue;
    sum2 += scan.ranges_m[i] * scan.ranges_m[i];
    ++n;
  }
  return n > 0 ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0;
}

/// The search window: window_sigmas of the prediction in x, y (the larger) and theta, within
/// the window bounds (the largest for a covariance that is not finite).
SearchWindow WindowOf(const Eigen::Matrix3d& covariance, const CorrelativeSearchParams& p) {
  const double s_xy = std::sqrt(std::max(covariance(0, 0), covariance(1, 1)));
  const double s_theta = std::sqrt(covariance(2, 2));
  if (!std::isfinite(s_xy) || !std::isfinite(s_theta)) return {p.max_window_m, p.max_window_rad};
  return {std::clamp(p.window_sigmas * s_xy, p.min_window_m, p.max_window_m),
          std::clamp(p.window_sigmas * s_theta, p.min_window_rad, p.max_window_rad)};
}

/// The valid beams' points, sensor frame.
std::vector<Eigen::Vector2d> ValidPoints(const Scan& scan) {
  std::vector<Eigen::Vector2d> points;
  points.reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.valid(i)) points.push_back(scan.Point(i));
  }
  return points;
}

/// The map's invariant: segment ids are indices (nav_map.hpp).
[[maybe_unused]] bool IdsAreIndices(const NavMap& map) {
  const std::vector<MapSegment>& segments = map.segments();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].id != static_cast<int>(i)) return false;
  }
  return true;
}

}  // namespace

const char* ToString(Prediction p) {
  switch (p) {
    case Prediction::kFirstScan: return "first-scan";
    case Prediction::kOdometry: return "odometry";
    case Prediction::kOdometryStep: return "odometry-step";
    case Prediction::kConstantVelocity: return "constant-velocity";
    case Prediction::kOdometryJump: return "odometry-jump";
  }
  return "?";
}

std::vector<Violation> MapperParams::Validate() const {
  std::vector<Violation> out;
  auto add = [&out](std::vector<Violation> v) { out.insert(out.end(), v.begin(), v.end()); };
  add(segmenter.Validate());
  add(correlator.Validate());
  add(map.Validate());
  add(motion.Validate());
  add(search.Validate());
  add(params::ValidateFields(*this));
  return out;
}

static const MapperParams& Checked(const MapperParams& p) {
  ThrowIfInvalid(p.Validate());
  return p;
}

IncrementalMapper::IncrementalMapper(const MapperParams& params)
    : params_(Checked(params)),
      segmenter_(params.segmenter),
      correlator_(params.correlator),
      map_(params.map) {}

// The last motion again. Before any motion was seen (the scan after the first), nothing is
// known of the velocity: the uncertainty is then the largest step the motion model allows in the
// time since the last scan (max_jump plus max speed and turn rate times that time).
IncrementalMapper::Predicted IncrementalMapper::ConstantVelocity(const Scan& scan) const {
  const MotionModelParams& m = params_.motion;
  if (scans_ >= 2) {
    return {T_map_robot_ * velocity_,
            RotateCovariance(T_map_robot_, m.IncrementCovariance(velocity_, m.constant_velocity_scale)),
            Prediction::kConstantVelocity};
  }
  const double dt_s = scan.stamp_s - stamp_prev_s_;
  const double t_s = std::isfinite(dt_s) && dt_s > 0.0 ? dt_s : 0.0;
  const double s_xy = m.max_jump_m + m.max_speed_mps * t_s;
  const double s_theta = m.max_jump_rad + m.max_turn_rate_radps * t_s;
  return {T_map_robot_, Eigen::Vector3d(s_xy * s_xy, s_xy * s_xy, s_theta * s_theta).asDiagonal(),
          Prediction::kConstantVelocity};
}

// Dead reckoning: the odometry increment since the last scan, or the last motion again.
IncrementalMapper::Predicted IncrementalMapper::Predict(const Scan& scan) const {
  const MotionModelParams& m = params_.motion;
  if (params_.use_odometry && scan.T_odom_robot && T_odom_robot_prev_) {
    const Pose2 u = T_odom_robot_prev_->Between(*scan.T_odom_robot);
    const double dt_s = scan.stamp_s - stamp_prev_s_;
    const bool timed = std::isfinite(dt_s) && dt_s > 0.0;
    if (timed ? !m.IsJump(u, dt_s) : !recent_steps_.IsJump(u, m)) {
      return {T_map_robot_ * u, RotateCovariance(T_map_robot_, m.IncrementCovariance(u)),
              timed ? Prediction::kOdometry : Prediction::kOdometryStep};
    }
    Predicted p = ConstantVelocity(scan);
    p.kind = Prediction::kOdometryJump;
    return p;
  }
  return ConstantVelocity(scan);
}

PosePrior IncrementalMapper::SensorPrior(const Scan& scan, const Predicted& pred) const {
  const Pose2& T_robot_sensor = scan.T_robot_sensor;
  return {pred.T_map_robot * T_robot_sensor,
          SensorCovariance(pred.T_map_robot, T_robot_sensor, pred.covariance)};
}

MatchResult IncrementalMapper::MatchFrom(const Scan& scan, const Predicted& pred) const {
  return correlator_.Match(map_, scan, segmentation_.segments, SensorPrior(scan, pred),
                           params_.use_prior);
}

// Whether the prediction needs the wide search: not from the odometry (constant velocity, a
// jump), after an unusable match, with a match from it that is unusable or weak, or with an
// uncertainty whose window_sigmas at the scan's RMS range exceed the first gate (a large step).
bool IncrementalMapper::Uncertain(const Scan& scan, const Predicted& pred,
                                  const MatchResult& match) const {
  if (!FromOdometry(pred.kind) || !last_usable_ || !match.usable() ||
      match.inlier_fraction() < params_.retry_below_fraction) {
    return true;
  }
  const Eigen::Matrix3d cov = SensorPrior(scan, pred).covariance;
  const double r = RmsRange(scan);
  const double displacement_sigma_m = std::sqrt(std::max(cov(0, 0), cov(1, 1)) + cov(2, 2) * r * r);
  return !(params_.search.window_sigmas * displacement_sigma_m <= params_.correlator.initial_gate_m);
}

// The correlative search over `window` around `prior`'s mean, over the map's points within reach
// of the scan; its best pose seeds a match judged against `prior`, kept when it is usable and
// has more inliers than step.match (or that one is unusable). What it did goes into `search`.
bool IncrementalMapper::SearchAndMatch(const Scan& scan, const PosePrior& prior,
                                       const SearchWindow& window, StepSearch& search,
                                       StepResult& step) const {
  const CorrelativeSearchParams& p = params_.search;
  search.searched = true;
  search.window = window;
  std::vector<ScoredPose> best;
  {
    const ScopedTimer timer(step.t_search_ms);
    const std::vector<Eigen::Vector2d> points = SearchPoints(ValidPoints(scan), p);
    const Eigen::AlignedBox2d region = SearchRegion(points, prior.T_map_sensor, window);
    std::vector<Eigen::Vector2d> map_points;
    if (!region.isEmpty()) {
      map_.PointsNear(region.center(), 0.5 * region.diagonal().norm() + 3.0 * p.sigma_m,
                      map_points);
    }
    const LikelihoodRaster raster(map_points, region, p.resolution_m, p.sigma_m,
                                  p.max_cells_per_side, SearchLevels(window, p.resolution_m));
    best = SearchPoses(raster, points, prior.T_map_sensor, window, p, 1, &search.stats);
  }
  if (best.empty()) return false;
  search.score = best.front().score;
  MatchResult seeded = correlator_.MatchFrom(map_, scan, segmentation_.segments, prior,
                                             best.front().T_map_sensor, params_.use_prior);
  if (!seeded.usable() || (step.match.usable() && seeded.inliers <= step.match.inliers)) {
    return false;
  }
  step.match = std::move(seeded);
  search.kept = true;
  return true;
}

// The widest turn, for a step whose every match so far is unusable or weak: a heading error
// beyond the motion model (a slip in a turn). The prediction's window in x and y, the largest in
// heading, and a prediction as uncertain in heading as that window (window_sigmas of it). Its
// match is kept only when it is not weak itself and has more inliers: a usable but weak one is
// dropped even after an unusable match, so that a turn found on little evidence does not go
// into the map. step.search keeps describing the search of the uncertain prediction (if any);
// only its widened fields describe this one.
bool IncrementalMapper::WidenedSearch(const Scan& scan, const Predicted& pred,
                                      StepResult& step) const {
  const CorrelativeSearchParams& p = params_.search;
  const PosePrior narrow = SensorPrior(scan, pred);
  SearchWindow widest = step.search.searched ? step.search.window : WindowOf(narrow.covariance, p);
  // The prediction's own window was the widest in heading already: nothing new to search.
  if (!(widest.angular_rad < p.max_window_rad)) return false;
  widest.angular_rad = p.max_window_rad;
  Predicted wide = pred;
  const double s_theta = p.max_window_rad / p.window_sigmas;
  wide.covariance(2, 2) = std::max(wide.covariance(2, 2), s_theta * s_theta);
  const MatchResult before = step.match;
  StepSearch search;
  const bool seeded = SearchAndMatch(scan, SensorPrior(scan, wide), widest, search, step);
  const bool kept = seeded && !Weak(step.match);
  if (seeded && !kept) step.match = before;
  step.search.widened = true;
  step.search.widened_kept = kept;
  step.search.widened_score = search.score;
  return kept;
}

// Unusable, or fewer inliers than retry_below_fraction of the scan points.
bool IncrementalMapper::Weak(const MatchResult& m) const {
  return !m.usable() || m.inlier_fraction() < params_.retry_below_fraction;
}

StepResult IncrementalMapper::Process(const Scan& scan) {
  StepResult step;
  const Scan* safe = nullptr;
  {
    const ScopedTimer timer(step.t_segment_ms);
    safe = &ConsistentScan(scan, checked_, step.sanitized);
    segmenter_.Run(*safe, segmentation_);
  }
  assert(BeamsIndexScan(segmentation_.segments, *safe));
  Step(*safe, step);
  return step;
}

StepResult IncrementalMapper::Process(const Scan& scan, const std::vector<Segment>& segments) {
  StepResult step;
  const Scan& safe = ConsistentScan(scan, checked_, step.sanitized);
  CheckSegmentBeams(segments, safe);
  segmentation_.segments = segments;
  segmentation_.diagnostics = SegmentationDiagnostics{};
  Step(safe, step);
  return step;
}

// The mapping loop of the paper's section 7, one scan (segmented already) at a time.
void IncrementalMapper::Step(const Scan& scan, StepResult& step) {
  step.segments = static_cast<int>(segmentation_.segments.size());
  {
    const ScopedTimer timer(step.t_match_ms);
    if (scans_ == 0) {
      // Section 7: "The basic navigation map is the first segmented scan."
      Initialise(scan, step);
    } else {
      // Section 7: the internal localisation (dead reckoning, [Von96]) tracks the pose between
      // scans and accumulates its errors.
      const Predicted predicted = PredictPose(scan, step);
      // Section 7: the errors are corrected "by correlating the present laser image and last
      // navigation map" (segment-point correlation, eq. 9), tried again when that is weak.
      const Predicted matched_from = Match(scan, predicted, step);
      // Section 7: the correlation gives the corrected position and orientation.
      Accept(scan, matched_from, step);
    }
  }
  {
    const ScopedTimer timer(step.t_map_ms);
    // Section 7: "The new segments of laser image can be merged in the last navigation map."
    Insert(scan, step);
  }
  Remember(scan, step);
}

// Initialise: the map's frame is that of the first odometry pose (identity without one).
void IncrementalMapper::Initialise(const Scan& scan, StepResult& step) {
  const bool odom = params_.use_odometry && scan.T_odom_robot;
  T_map_robot_ = odom ? *scan.T_odom_robot : Pose2();
  step.prediction = Prediction::kFirstScan;
}

// Predict: the odometry increment (or constant velocity); odometry steps are remembered for
// judging later steps of logs without usable time.
IncrementalMapper::Predicted IncrementalMapper::PredictPose(const Scan& scan, StepResult& step) {
  const Predicted predicted = Predict(scan);
  step.prediction = predicted.kind;
  if (FromOdometry(predicted.kind)) {
    recent_steps_.Add(T_odom_robot_prev_->Between(*scan.T_odom_robot));
  }
  return predicted;
}

// Match, with its searches and retry: an uncertain prediction is searched (SearchAndMatch); a
// weak match from the odometry (an odometry spike puts the start outside the gates) is tried
// again from constant velocity, and the alternative kept when it is usable and has more inliers
// (a usable one with fewer inliers than the weak match is not better); a step whose match is
// still unusable or weak is searched over the largest heading window (WidenedSearch). Returns
// the prediction the kept match started from.
IncrementalMapper::Predicted IncrementalMapper::Match(const Scan& scan, const Predicted& predicted,
                                                      StepResult& step) const {
  step.match = MatchFrom(scan, predicted);
  if (params_.search.enabled && Uncertain(scan, predicted, step.match)) {
    const PosePrior prior = SensorPrior(scan, predicted);
    SearchAndMatch(scan, prior, WindowOf(prior.covariance, params_.search), step.search, step);
  }
  Predicted from = predicted;
  if (FromOdometry(predicted.kind) && step.match.inlier_fraction() < params_.retry_below_fraction) {
    step.retried = true;
    const Predicted cv = ConstantVelocity(scan);
    MatchResult alternative = MatchFrom(scan, cv);
    if (alternative.usable() && alternative.inliers > step.match.inliers) {
      step.match = std::move(alternative);
      step.prediction = cv.kind;
      from = cv;
    }
  }
  if (params_.search.enabled && params_.widen_heading && Weak(step.match) &&
      WidenedSearch(scan, predicted, step)) {
    step.prediction = predicted.kind;
    from = predicted;
  }
  return from;
}

// Accept: the matched pose when the match is usable, else the prediction (the scan is then not
// inserted); the increment becomes the constant-velocity motion.
void IncrementalMapper::Accept(const Scan& scan, const Predicted& matched_from,
                               const StepResult& step) {
  const Pose2 T_map_robot = step.match.usable()
                                ? step.match.T_map_sensor * scan.T_robot_sensor.Inverse()
                                : matched_from.T_map_robot;
  velocity_ = T_map_robot_.Between(T_map_robot);
  T_map_robot_ = T_map_robot;
}

// Insert: the first scan, and every scan with a usable match, into the map at the accepted pose.
void IncrementalMapper::Insert(const Scan& scan, StepResult& step) {
  if (scans_ != 0 && !step.match.usable()) return;
  map_.Insert(segmentation_.segments, scan, T_map_robot_ * scan.T_robot_sensor);
  step.inserted = true;
  assert(IdsAreIndices(map_));
}

// What the next step predicts from.
void IncrementalMapper::Remember(const Scan& scan, StepResult& step) {
  if (scan.T_odom_robot) T_odom_robot_prev_ = scan.T_odom_robot;
  stamp_prev_s_ = scan.stamp_s;
  last_usable_ = scans_ == 0 || step.match.usable();
  ++scans_;
  step.T_map_robot = T_map_robot_;
}

}  // namespace navmap
