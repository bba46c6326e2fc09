#include "navmap/matching/incremental_mapper.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <string>

#include "mapper_internal.hpp"
#include "navmap/segmentation/surface_beams.hpp"

namespace navmap {

using detail::FromOdometry;
using detail::ScopedTimer;

namespace {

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
      OnSurfaces(scan, T_map_robot_, step);
    } else {
      // Section 7: the internal localisation (dead reckoning, [Von96]) tracks the pose between
      // scans and accumulates its errors.
      const Predicted predicted = PredictPose(scan, step);
      // Section 7: the errors are corrected "by correlating the present laser image and last
      // navigation map" (segment-point correlation, eq. 9), tried again when that is weak;
      // not when the scan's beams lie on no surface, nor while the map has no segment yet.
      Predicted matched_from = predicted;
      if (OnSurfaces(scan, predicted.T_map_robot, step)) {
        if (map_.empty()) {
          step.match = MatchFrom(scan, predicted);  // kEmptyMap, at the prediction
        } else {
          matched_from = Match(scan, predicted, step);
        }
      }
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

// Whether the scan's beams lie on surfaces (surface_beams.hpp). When they do not, the step's
// match says so (kNoSurface) and stays unusable.
bool IncrementalMapper::OnSurfaces(const Scan& scan, const Pose2& T_map_robot,
                                   StepResult& step) {
  const SurfaceBeams beams =
      CountSurfaceBeams(scan, params_.segmenter.breakpoint(), noise_scratch_);
  step.surface_fraction = beams.fraction();
  if (beams.fraction() >= params_.min_surface_fraction) return true;
  step.match = MatchResult{};
  step.match.status = MatchStatus::kNoSurface;
  step.match.T_map_sensor = T_map_robot * scan.T_robot_sensor;
  char fraction[32];
  std::snprintf(fraction, sizeof fraction, "%g", params_.min_surface_fraction);
  step.match.message = std::to_string(beams.continuing) + " of " + std::to_string(beams.tested) +
                       " beams continue a neighbouring beam, fewer than min_surface_fraction " +
                       fraction + ": no surface";
  return false;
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
  if (params_.search.enabled) SearchIfUncertain(scan, predicted, step);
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

// Insert: every scan with a usable match into the map at the accepted pose; and, while the map
// has no segment to match against, every scan that lies on surfaces (the first one, and the
// next ones when the first saw nothing: a scanner's first frame may be blind or garbage).
void IncrementalMapper::Insert(const Scan& scan, StepResult& step) {
  const bool starts_map = map_.empty() && step.match.status != MatchStatus::kNoSurface;
  if (!starts_map && !step.match.usable()) return;
  map_.Insert(segmentation_.segments, scan, T_map_robot_ * scan.T_robot_sensor);
  step.inserted = true;
  assert(IdsAreIndices(map_));
}

// What the next step predicts from.
void IncrementalMapper::Remember(const Scan& scan, StepResult& step) {
  if (scan.T_odom_robot) T_odom_robot_prev_ = scan.T_odom_robot;
  stamp_prev_s_ = scan.stamp_s;
  last_usable_ = step.inserted || step.match.usable();
  ++scans_;
  step.T_map_robot = T_map_robot_;
}

}  // namespace navmap
