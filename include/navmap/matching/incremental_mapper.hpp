#pragma once
/// @file
/// The incremental polygonal navigation map, end to end (paper section 7): the first segmented
/// scan is the map; each new scan is segmented, predicted by dead reckoning, correlated with
/// the map (Ceres, odometry prior), and, when the match is usable, merged into the map. When it
/// is not, the pose follows dead reckoning and the scan is not inserted.
///
/// One step (Process) runs these phases, each one named function:
///   initialise (first scan only) | predict -> match (with its search and retry) -> accept;
///   then insert. A scan whose beams lie on no surface (MapperParams::min_surface_fraction)
///   skips the match: its pose is the prediction, and it is not inserted. While the map has no
///   segment (the first scans saw nothing, or lay on no surface), each scan that lies on
///   surfaces is inserted at the prediction: the map starts with the first one that has a
///   segment.
/// StepResult times them: t_segment_ms (the scan's check and segmentation), t_match_ms
/// (initialise or predict, match, accept), t_map_ms (insert); t_search_ms is the part of
/// t_match_ms spent in the correlative searches.
///
/// When the prediction is uncertain (constant velocity, an odometry jump, a last match that
/// was unusable, a match from the prediction that is unusable or weak, or a prediction whose
/// window_sigmas displacement at the scan's RMS range exceeds the correlator's first gate: a
/// large step), a correlative search (correlative_search.hpp) over a window of window_sigmas
/// of the prediction seeds a second Ceres match; the one with more inliers is kept. A weak
/// match from the odometry is tried again from constant velocity. When every match is still
/// unusable or weak, the search runs once more over the largest heading window
/// (MapperParams::widen_heading: an odometry that lost a turn), and its match is kept when it
/// is not weak and has more inliers.

#include <optional>
#include <string>
#include <vector>

#include "navmap/map/nav_map.hpp"
#include "navmap/matching/correlative_search.hpp"
#include "navmap/matching/correlator.hpp"
#include "navmap/matching/motion_model.hpp"
#include "navmap/segmentation/segmenter.hpp"

namespace navmap {

struct MapperParams {
  SegmenterParams segmenter;   ///< IEPF by default
  CorrelatorParams correlator; ///< segment-point by default
  MapParams map;
  MotionModelParams motion;
  CorrelativeSearchParams search;  ///< the wide search of uncertain predictions
  bool use_odometry = true;    ///< false: ignore the log's odometry (constant velocity)
  bool use_prior = true;       ///< odometry as a prior factor, not only the initial guess
  /// A match from the odometry prediction with fewer inliers than this fraction of the scan
  /// points is tried again from the constant-velocity prediction (odometry spikes), and the
  /// better of the two is kept, [0, 1]; 0 never retries.
  double retry_below_fraction = 0.5;
  /// A step whose every match (from the prediction, the search, constant velocity) is unusable
  /// or weak (below retry_below_fraction) is searched again over the largest heading window
  /// (search.max_window_rad) with a prediction that uncertain in heading: an odometry that
  /// lost a turn (wheel slip) beyond its motion model. Its match is kept when it is not weak
  /// and has more inliers.
  bool widen_heading = true;
  /// A scan in which fewer than this fraction of the valid beams continue a neighbouring beam
  /// within the segmenter's breakpoint bound (surface_beams.hpp) lies on no surface: it is not
  /// correlated (status kNoSurface) nor inserted (the first scan included: the map then starts
  /// with a later one), and the pose follows the prediction, [0, 1]; 0 never rejects. Real
  /// scans: 0.77 or more on every log measured (docs/benchmarks.md); random ranges: about 0.2.
  double min_surface_fraction = 0.5;

  [[nodiscard]] std::vector<Violation> Validate() const;
};

/// The mapper's parameters; Validate checks the chosen segmenter's (not the other two).
template <>
struct params::Table<MapperParams> {
  static constexpr const char* kName = "MapperParams";
  using M = MapperParams;
  static constexpr auto kFields = std::make_tuple(
      params::Nested("segmenter", &M::segmenter, "segmentation"),
      params::Nested("correlator", &M::correlator, "scan-to-map correlation"),
      params::Nested("map", &M::map, "the map"),
      params::Nested("motion", &M::motion, "dead-reckoning prediction"),
      params::Nested("search", &M::search, "correlative search of uncertain predictions"),
      params::Flag("use_odometry", &M::use_odometry,
                   "false: ignore the log's odometry (constant velocity)"),
      params::Flag("use_prior", &M::use_prior,
                   "odometry as a prior factor, not only the initial guess"),
      params::Number("retry_below_fraction", &M::retry_below_fraction, "1",
                     params::Range<M>::Ge(0).Le(1),
                     "a weaker odometry match is tried again from constant velocity"),
      params::Flag("widen_heading", &M::widen_heading,
                   "a step with every match unusable or weak is searched over the largest "
                   "heading window"),
      params::Number("min_surface_fraction", &M::min_surface_fraction, "1",
                     params::Range<M>::Ge(0).Le(1),
                     "a scan with fewer beams continuing a neighbour lies on no surface: not "
                     "matched nor inserted"));
};

/// Where the prediction came from.
/// kOdometry: the odometry step, judged against the time since the last scan; kOdometryStep:
/// the same without a usable time (stamps zero, repeated or going back), judged against the
/// log's recent steps; kOdometryJump: a step the robot cannot have made (constant velocity
/// instead).
enum class Prediction { kFirstScan, kOdometry, kOdometryStep, kConstantVelocity, kOdometryJump };
const char* ToString(Prediction p);

/// The correlative searches of one step. searched, kept, score, window and stats describe the
/// search of an uncertain prediction; the widened fields, the search over the largest heading
/// window that a step runs when its every match is unusable or weak (MapperParams::widen_heading).
struct StepSearch {
  bool searched = false;  ///< the prediction was uncertain and the search ran
  bool kept = false;      ///< the match it seeded was kept (more inliers, or the only usable one)
  double score = 0.0;     ///< the best pose's score (0-1; 0 when none reached min_score)
  SearchWindow window;    ///< the window searched around the predicted sensor pose
  SearchStats stats;
  bool widened = false;        ///< the largest heading window was searched too
  bool widened_kept = false;   ///< the match that search seeded was kept
  double widened_score = 0.0;  ///< that search's best score (0 when none reached min_score)
};

struct StepResult {
  Pose2 T_map_robot;            ///< the estimate for this scan
  Prediction prediction = Prediction::kFirstScan;
  MatchResult match;            ///< kEmptyMap while the map has no segment (the first scan)
  bool inserted = false;        ///< the scan went into the map (its segments, points, free space)
  bool retried = false;         ///< a weak odometry match was tried again from constant velocity
  StepSearch search;            ///< the correlative searches (of an uncertain prediction, widened)
  int segments = 0;             ///< segments of the scan
  /// Of the scan's valid beams with a neighbour, the fraction whose point continues it
  /// (surface_beams.hpp; 1 when no beam has a valid neighbour); below min_surface_fraction the
  /// scan lies on no surface (status kNoSurface).
  double surface_fraction = 1.0;
  /// Beams and poses of the scan beyond navmap/limits.hpp that were set aside (Scan::Sanitize):
  /// invalid beams, dropped odometry. The readers never return such scans; a caller may.
  long sanitized = 0;
  double t_segment_ms = 0.0;     ///< checking and segmenting the scan [ms] (0 for given segments)
  double t_match_ms = 0.0;       ///< initialise, or predict, match (searches, retry), accept [ms]
  double t_map_ms = 0.0;         ///< inserting into the map [ms]
  double t_search_ms = 0.0;      ///< of t_match_ms, the correlative searches [ms]
};

/// The step's match status as the tools print it: "first" for a first scan that started the
/// map (it has no match), else the status's name (a first scan on no surface: "no-surface").
inline const char* StatusName(const StepResult& s) {
  return s.prediction == Prediction::kFirstScan && s.match.status != MatchStatus::kNoSurface
             ? "first"
             : ToString(s.match.status);
}

class IncrementalMapper {
 public:
  /// Throws InvalidArgument listing every violation.
  explicit IncrementalMapper(const MapperParams& params = {});

  /// The top-level step for one scan.
  /// The scan at the API edge (ConsistentScan, scan.hpp): a scan that is not Consistent() is
  /// processed as its Sanitize()d copy, and what Sanitize changed is counted in
  /// StepResult::sanitized, never thrown: ranges and angles of different lengths (cut to the
  /// shorter), missing statuses, valid beams with a non-finite or far angle or a range beyond
  /// limits::kMaxRangeM, poses beyond the limits. A scan Sanitize cannot repair, one whose valid
  /// beams' angles do not increase with the index, throws InvalidArgument naming the beams; the
  /// mapper is then unchanged.
  StepResult Process(const Scan& scan);
  /// The same step for a scan already segmented (in the sensor frame, beam order, e.g. by a
  /// successive segmenter while the scan streamed in): the mapper's own segmenter is skipped.
  /// With the segments that segmenter would give, the result is the same as Process(scan).
  /// The scan is checked as by Process(scan); then every segment's beams must index it
  /// (0 <= first_beam <= last_beam < the size of the scan, sanitized if it was), else
  /// InvalidArgument names the first segment that does not, and the mapper is unchanged.
  StepResult Process(const Scan& scan, const std::vector<Segment>& segments);

  [[nodiscard]] const NavMap& map() const { return map_; }
  [[nodiscard]] const MapperParams& params() const { return params_; }
  [[nodiscard]] long scans() const { return scans_; }
  /// The segments of the scan processed last (sensor frame): its segmenter's, or those given to
  /// Process(scan, segments); they index the beams of its sanitized copy when the scan was not
  /// Consistent().
  [[nodiscard]] const std::vector<Segment>& segments() const { return segmentation_.segments; }

 private:
  struct Predicted {
    Pose2 T_map_robot;
    Eigen::Matrix3d covariance;
    Prediction kind;
  };
  // The step and its phases (paper section 7), in order.
  void Step(const Scan& scan, StepResult& step);
  void Initialise(const Scan& scan, StepResult& step);
  Predicted PredictPose(const Scan& scan, StepResult& step);
  bool OnSurfaces(const Scan& scan, const Pose2& T_map_robot, StepResult& step);
  Predicted Match(const Scan& scan, const Predicted& predicted, StepResult& step) const;
  void Accept(const Scan& scan, const Predicted& matched_from, const StepResult& step);
  void Insert(const Scan& scan, StepResult& step);
  void Remember(const Scan& scan, StepResult& step);

  Predicted Predict(const Scan& scan) const;
  Predicted ConstantVelocity(const Scan& scan) const;
  MatchResult MatchFrom(const Scan& scan, const Predicted& pred) const;
  PosePrior SensorPrior(const Scan& scan, const Predicted& pred) const;
  bool Uncertain(const Scan& scan, const Predicted& pred, const PosePrior& prior,
                 const MatchResult& match) const;
  // The searches (mapper_search.cpp).
  void SearchIfUncertain(const Scan& scan, const Predicted& predicted, StepResult& step) const;
  bool SearchAndMatch(const Scan& scan, const PosePrior& prior, const SearchWindow& window,
                      bool only_strong, StepSearch& search, StepResult& step) const;
  bool WidenedSearch(const Scan& scan, const Predicted& pred, StepResult& step) const;
  bool Weak(const MatchResult& m) const;

  MapperParams params_;
  Segmenter segmenter_;
  Correlator correlator_;
  NavMap map_;
  SegmentationResult segmentation_;
  Scan checked_;  ///< a sanitized copy of a scan that is not Consistent()
  std::vector<double> noise_scratch_;  ///< the range noise estimate of a scan that states none
  long scans_ = 0;
  Pose2 T_map_robot_;                      ///< last estimate
  Pose2 velocity_;                         ///< last increment, for constant velocity
  std::optional<Pose2> T_odom_robot_prev_; ///< odometry of the last scan
  double stamp_prev_s_ = 0.0;              ///< stamp of the last scan
  RecentSteps recent_steps_;               ///< odometry steps, for logs without usable time
  bool last_usable_ = true;                ///< the last scan's match was usable
};

}  // namespace navmap
