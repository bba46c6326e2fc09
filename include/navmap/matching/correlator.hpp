#pragma once
/// @file
/// Scan-to-map correlation (paper section 7), solved with Ceres, fused with odometry.
/// Three variants: segment-segment (scan segments against map lines), segment-point (the raw
/// scan points against map lines, signed distance of eq. 9) and point-point (ICP against the
/// map's points). Data association uses the map's spatial index, gated by distance, by the
/// normal angle and by visibility (a map line is only matched from the side it was seen from);
/// scan terms have a robust loss; association and solve alternate with a shrinking gate. The
/// odometry prediction enters the same problem as a Mahalanobis prior. The scan terms'
/// information is eigen-decomposed after the solve: in a direction it does not observe (along a
/// long corridor) the pose keeps the prediction and its uncertainty, whatever the inliers, with
/// or without the prior in the solve (solution remapping, Zhang et al. ICRA 2016).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/params/table.hpp"
#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/segment.hpp"

namespace navmap {

enum class Matcher { kSegmentSegment, kSegmentPoint, kPointPoint };

const char* ToString(Matcher m);
/// "segment-segment", "segment-point" or "point-point".
std::optional<Matcher> ParseMatcher(const std::string& name);

/// Covariance of (x [m], y [m], theta [rad]).
using PoseCovariance = Eigen::Matrix3d;

struct CorrelatorParams {
  Matcher matcher = Matcher::kSegmentPoint;  ///< the default is the most accurate (benchmarks.md)
  double initial_gate_m = 0.5;       ///< association radius of the first round [m], > 0
  double final_gate_m = 0.15;        ///< association radius of the last rounds [m], in (0, initial]
  int rounds = 12;                   ///< at most this many association + solve rounds, >= 1
  int gate_rounds = 3;               ///< rounds over which the gate shrinks to final, >= 1
  /// Rounds stop early when a round at the final gate moves the pose by less than this [m], > 0.
  double stop_step_m = 5e-4;
  double stop_step_rad = 5e-5;       ///< ... and by less than this in heading [rad], > 0
  /// Cell of the association's cache of map segments near each scan point [m], in
  /// [limits::kMinIndexCellM, 1e6): each cell's candidates are looked up once per match (the
  /// exact distance is checked per point).
  double candidate_cell_m = 0.5;
  int max_iterations = 10;           ///< Ceres iterations per round, >= 1
  double max_normal_angle_rad = 0.35;  ///< normal gate (about 20 deg), (0, pi]
  double point_sigma_m = 0.03;       ///< 1-sigma of a scan term [m], > 0
  double huber_sigmas = 2.0;         ///< Huber loss threshold in sigmas, > 0
  int point_stride = 1;              ///< use every n-th valid beam (segment-point, point-point), >= 1
  /// Segment-point: when too few scan points match map lines (kTooFewMatches), or the lines leave
  /// a direction of the pose unobserved (kDegenerate), the scan points on no scan segment are
  /// matched to the map's points too (a local line of them, or the nearest one) in a second
  /// solve, kept when it observes more directions with at least as many inliers (or as many
  /// directions with more inliers), so that trunks, poles, door frames, clutter and curved walls
  /// count.
  bool point_terms = true;
  /// Radius of the map's points that make a local line for such a point [m], > 0: five of the
  /// map's 5 cm point cells either side. A nearest map point with fewer than two others within
  /// it samples its surface too sparsely to say where on it the scan point lies: no term.
  double local_line_radius_m = 0.25;
  int min_matches = 15;              ///< fewer inlier points: status kTooFewMatches, >= 1
  /// A direction of the pose is observed by the scan when its information is at least this
  /// many scan points' worth (src/matching/observability.hpp; 1: some point lies across it);
  /// in the others the pose keeps the prediction, > 0. Measured in docs/benchmarks.md.
  double min_observed_points = 1.0;
  double max_prior_mahalanobis = 6.0;  ///< a correction beyond this many sigmas of the prior is
                                       ///< rejected (kRejectedByPrior), > 0
  double strong_match_fraction = 0.6;  ///< a match rejected by the prior is still kept when,
                                       ///< solved on the scan alone, at least this fraction of
                                       ///< the scan points are inliers (odometry slip), (0, 1]

  [[nodiscard]] std::vector<Violation> Validate() const;
};

template <>
struct params::Table<CorrelatorParams> {
  static constexpr const char* kName = "CorrelatorParams";
  using C = CorrelatorParams;
  using R = params::Range<C>;
  static constexpr auto kFields = std::make_tuple(
      params::Choice("matcher", &C::matcher, &ToString, &ParseMatcher,
                     "segment-segment, segment-point or point-point", "scan-to-map correlation"),
      params::Number("initial_gate_m", &C::initial_gate_m, "m", R::Gt(0),
                     "association radius of the first round"),
      params::Number("final_gate_m", &C::final_gate_m, "m",
                     R::Gt(0).LeField(&C::initial_gate_m, "initial_gate_m"),
                     "association radius of the last rounds"),
      params::Number("rounds", &C::rounds, "count", R::Ge(1),
                     "at most this many association + solve rounds"),
      params::Number("gate_rounds", &C::gate_rounds, "count", R::Ge(1),
                     "rounds over which the gate shrinks to final_gate_m"),
      params::Number("stop_step_m", &C::stop_step_m, "m", R::Gt(0),
                     "rounds stop when one at the final gate moves the pose less than this"),
      params::Number("stop_step_rad", &C::stop_step_rad, "rad", R::Gt(0),
                     "... and less than this in heading"),
      params::Number("candidate_cell_m", &C::candidate_cell_m, "m",
                     R::Ge(limits::kMinIndexCellM).Lt(1e6, "1e6"),
                     "cell of the association's cache of nearby map segments"),
      params::Number("max_iterations", &C::max_iterations, "count", R::Ge(1),
                     "Ceres iterations per round"),
      params::Number("max_normal_angle_rad", &C::max_normal_angle_rad, "rad",
                     R::Gt(0).Le(kPi, "pi"), "normal gate"),
      params::Number("point_sigma_m", &C::point_sigma_m, "m", R::Gt(0), "1-sigma of a scan term"),
      params::Number("huber_sigmas", &C::huber_sigmas, "1", R::Gt(0),
                     "Huber loss threshold in sigmas"),
      params::Number("point_stride", &C::point_stride, "count", R::Ge(1),
                     "use every n-th valid beam (segment-point, point-point)"),
      params::Flag("point_terms", &C::point_terms,
                   "segment-point: scan points on no map line matched to the map's points"),
      params::Number("local_line_radius_m", &C::local_line_radius_m, "m", R::Gt(0),
                     "radius of the map's points that make a local line"),
      params::Number("min_matches", &C::min_matches, "count", R::Ge(1),
                     "fewer inlier points: too few matches"),
      params::Number("min_observed_points", &C::min_observed_points, "count", R::Gt(0),
                     "information a direction needs to be observed, in scan points"),
      params::Number("max_prior_mahalanobis", &C::max_prior_mahalanobis, "1", R::Gt(0),
                     "a correction beyond this many sigmas of the prior is rejected"),
      params::Number("strong_match_fraction", &C::strong_match_fraction, "1", R::Gt(0).Le(1),
                     "a match rejected by the prior is kept with this inlier fraction alone"));
};

enum class MatchStatus {
  kConverged,        ///< a good match
  /// Matched, but the scan does not observe every direction of the pose: in those the pose
  /// and its covariance are the prediction's (observed_directions says how many are observed).
  kDegenerate,
  kTooFewMatches,    ///< not enough correspondences: not usable
  kRejectedByPrior,  ///< the match disagrees with the odometry prior: not usable
  kEmptyMap,         ///< nothing to match against: not usable
  kInvalidInput,     ///< the initial pose is not finite or beyond navmap/limits.hpp: not usable
  /// The scan's beams lie on no surface (MapperParams::min_surface_fraction): not correlated,
  /// not usable. Set by the mapper, never by Correlator::Match.
  kNoSurface,
};

const char* ToString(MatchStatus s);

struct MatchResult {
  MatchStatus status = MatchStatus::kEmptyMap;
  Pose2 T_map_sensor;                                   ///< the estimate (the guess if unusable)
  PoseCovariance covariance = PoseCovariance::Identity();  ///< from the normal equations
  int iterations = 0;     ///< Ceres iterations, all rounds
  int matches = 0;        ///< scan points matched in the last round (a segment: its points)
  int inliers = 0;        ///< of them, within the final gate after the solve
  int scan_points = 0;    ///< valid scan points offered to the match
  double final_cost = 0.0;  ///< Ceres cost of the last round
  double prior_mahalanobis = 0.0;  ///< of the correction against the prior
  /// Directions of (x, y, theta) the scan observes, 0-3: each has at least
  /// min_observed_points scan points' worth of information (theta counted at the points' RMS
  /// range); in the others the pose keeps the prediction.
  int observed_directions = 0;
  std::string message;    ///< why, when not converged
  /// Scan terms dropped and solver evaluations refused because a value was not finite or beyond
  /// what a pose within navmap/limits.hpp gives. Counted here, never printed: Ceres is never
  /// handed a value it would log about (navmap leaves glog's global state alone).
  int rejected_values = 0;

  /// Inliers as a fraction of the scan points offered.
  [[nodiscard]] double inlier_fraction() const {
    return scan_points > 0 ? static_cast<double>(inliers) / scan_points : 0.0;
  }
  /// Converged or degenerate: the pose can be used and the scan inserted.
  [[nodiscard]] bool usable() const {
    return status == MatchStatus::kConverged || status == MatchStatus::kDegenerate;
  }
};

/// A Gaussian prior on the sensor pose in the map frame (from odometry or a motion model).
struct PosePrior {
  Pose2 T_map_sensor;
  PoseCovariance covariance = PoseCovariance::Identity();
};

class Correlator {
 public:
  /// Throws InvalidArgument listing every violation.
  explicit Correlator(const CorrelatorParams& params = {});

  /// Correlates one scan with the map, starting at `prior.T_map_sensor`. `segments` are the
  /// scan's segments in the sensor frame (used by segment-segment and for point normals).
  /// Without `use_prior` the prior only gives the initial guess.
  [[nodiscard]] MatchResult Match(const NavMap& map, const Scan& scan,
                                  const std::vector<Segment>& segments, const PosePrior& prior,
                                  bool use_prior = true) const;
  /// The same, with the solve started at `T_map_sensor_start` (a correlative search's best
  /// pose, correlative_search.hpp) instead of at the prior's mean; the prior is unchanged, and
  /// in a direction the scan does not observe the pose keeps the prior's mean.
  [[nodiscard]] MatchResult MatchFrom(const NavMap& map, const Scan& scan,
                                      const std::vector<Segment>& segments, const PosePrior& prior,
                                      const Pose2& T_map_sensor_start, bool use_prior = true) const;

  [[nodiscard]] const CorrelatorParams& params() const { return params_; }

 private:
  CorrelatorParams params_;
};

}  // namespace navmap
