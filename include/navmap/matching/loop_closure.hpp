#pragma once
/// @file
/// Loop closure over a replayed trajectory: a pose graph of every scan, whose edges are the
/// incremental mapper's steps and the loops found where the robot comes back. Scan by scan, in
/// the log's order, a scan that has travelled far enough from an earlier one but lies near it
/// (at the poses corrected so far) is searched for (correlative_search.hpp) and matched
/// (Correlator) against a submap of the scans around the earlier one; a match that observes the
/// whole pose becomes a loop edge, and the graph is solved with Ceres (robust loss on the loops).
/// The mapper's map is left as it is; the corrected poses can rebuild one (RebuildMap).

#include <Eigen/Core>
#include <atomic>
#include <vector>

#include "navmap/map/nav_map.hpp"
#include "navmap/matching/correlator.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/params/table.hpp"
#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/segmenter.hpp"

namespace navmap {

struct LoopClosureParams {
  bool enabled = true;  ///< navmap_replay closes loops (false: --no-close-loops)
  /// Least path travelled between two scans for them to close a loop [m], > 0: nearer scans
  /// are already tied by the mapper's steps.
  double min_travel_m = 10.0;
  /// Path travelled between two scans that look for a loop [m], >= 0.
  double query_spacing_m = 1.0;
  /// An earlier scan is a candidate when its corrected position lies this near [m], in (0, 50];
  /// the search window's half-width in x and y.
  double max_distance_m = 2.0;
  /// The window grows by this much per metre travelled since the last loop (or since the
  /// candidate, if nearer) [m/m], >= 0: the drift of the mapper's poses between loops.
  double window_per_m = 0.02;
  /// The window's largest half-width in x and y [m], in [max_distance_m, 50] (the search's
  /// raster and time grow with it: at 50 m, aces took 65 MB and 16 s).
  double max_window_m = 5.0;
  /// The search window's half-width in heading [rad], in (0, pi].
  double max_heading_rad = 0.5;
  /// The submap of a candidate: the scans within this much path of it, either side [m], >= 0.
  double submap_travel_m = 2.0;
  /// A loop match needs this fraction of the scan's points as inliers, (0, 1].
  double min_inlier_fraction = 0.6;
  /// Sigma of one mapper step: a floor plus a part per metre travelled [m, m/m, rad, rad/m].
  double step_sigma_m = 0.02;
  double step_sigma_per_m = 0.02;
  double step_sigma_rad = 0.004;
  double step_sigma_rad_per_m = 0.004;
  /// Sigma of a loop edge [m, rad], > 0.
  double loop_sigma_m = 0.05;
  double loop_sigma_rad = 0.01;
  /// Beams kept for the loop matches, >= 0 (about 31 bytes each with the scan's segments,
  /// measured on freiburg-079: 20 million are some 600 MB); the scans past it are nodes of the
  /// graph only (a pose and a few flags each).
  std::size_t max_kept_beams = 20'000'000;

  [[nodiscard]] std::vector<Violation> Validate() const;
};

template <>
struct params::Table<LoopClosureParams> {
  static constexpr const char* kName = "LoopClosureParams";
  using L = LoopClosureParams;
  using R = params::Range<L>;
  static constexpr auto kFields = std::make_tuple(
      params::Flag("enabled", &L::enabled, "navmap_replay closes loops (false: --no-close-loops)"),
      params::Number("min_travel_m", &L::min_travel_m, "m", R::Gt(0),
                     "least path between two scans that close a loop"),
      params::Number("query_spacing_m", &L::query_spacing_m, "m", R::Ge(0),
                     "path between two scans that look for a loop"),
      params::Number("max_distance_m", &L::max_distance_m, "m", R::Gt(0).Le(50, "50"),
                     "an earlier scan this near is a candidate; the search's half-width"),
      params::Number("window_per_m", &L::window_per_m, "m/m", R::Ge(0),
                     "the window's growth per metre since the last loop"),
      params::Number("max_window_m", &L::max_window_m, "m",
                     R::GeField(&L::max_distance_m, "max_distance_m").Le(50, "50"),
                     "the window's largest half-width in x and y"),
      params::Number("max_heading_rad", &L::max_heading_rad, "rad", R::Gt(0).Le(kPi, "pi"),
                     "the search's half-width in heading"),
      params::Number("submap_travel_m", &L::submap_travel_m, "m", R::Ge(0),
                     "a candidate's submap: the scans within this path of it"),
      params::Number("min_inlier_fraction", &L::min_inlier_fraction, "1", R::Gt(0).Le(1),
                     "a loop match needs this fraction of inliers"),
      params::Number("step_sigma_m", &L::step_sigma_m, "m", R::Gt(0), "sigma of a step"),
      params::Number("step_sigma_per_m", &L::step_sigma_per_m, "m/m", R::Ge(0),
                     "sigma of a step, per metre"),
      params::Number("step_sigma_rad", &L::step_sigma_rad, "rad", R::Gt(0),
                     "heading sigma of a step"),
      params::Number("step_sigma_rad_per_m", &L::step_sigma_rad_per_m, "rad/m", R::Ge(0),
                     "heading sigma of a step, per metre"),
      params::Number("loop_sigma_m", &L::loop_sigma_m, "m", R::Gt(0), "sigma of a loop edge"),
      params::Number("loop_sigma_rad", &L::loop_sigma_rad, "rad", R::Gt(0),
                     "heading sigma of a loop edge"),
      params::Number("max_kept_beams", &L::max_kept_beams, "count", R::Ge(0),
                     "beams kept for the loop matches"));
};

inline std::vector<Violation> LoopClosureParams::Validate() const {
  return params::ValidateFields(*this);
}

/// What Close did.
struct LoopClosureStats {
  long queries = 0;        ///< scans that looked for a loop
  long candidates = 0;     ///< of them, with an earlier scan near enough: searched and matched
  long loops = 0;          ///< loop edges added (matches that observed the whole pose)
  long solves = 0;         ///< pose-graph solves
  long unkept_scans = 0;   ///< scans past max_kept_beams (or not Consistent()): nodes only
  bool stopped = false;    ///< stopped looking for loops when asked to (Close's `stop`)
  double t_search_s = 0.0; ///< building submaps, searching and matching [s]
  double t_solve_s = 0.0;  ///< solving the graph [s]
};

class LoopCloser {
 public:
  /// `mapper` gives the segmenter, correlator, search and map parameters (MapperParams as the
  /// mapper that tracked the scans had them). Throws InvalidArgument listing every violation of
  /// `mapper` or `params`.
  explicit LoopCloser(const MapperParams& mapper, const LoopClosureParams& params = {});

  /// One scan and its pose from the mapper (robot in the map frame), in the log's order. The
  /// scan is kept (ranges, angles, statuses and its segments) until Close, within
  /// max_kept_beams; past that a scan is only a node of the graph. So is a scan that is not
  /// Consistent() (the mapper processes a sanitized copy of it), and a pose beyond
  /// navmap/limits.hpp is taken as the one before (the mapper gives none). `observed`: the mapper's
  /// match observed the whole pose (MatchStatus::kConverged); else the step from the scan
  /// before is as uncertain as the motion model says (at least the step sigmas), since the
  /// pose followed the prediction in a direction at least.
  /// The scan's segments are the mapper's segmenter's (MapperParams::segmenter), computed here.
  void Add(const Scan& scan, const Pose2& T_map_robot, bool observed = true) {
    AddScan(scan, T_map_robot, observed, nullptr);
  }
  /// The same from the mapper's StepResult of the scan, and, when given, the segments the mapper
  /// used (IncrementalMapper::segments() right after its Process): they are not computed again.
  void Add(const Scan& scan, const StepResult& step,
           const std::vector<Segment>* segments = nullptr) {
    AddScan(scan, step.T_map_robot, step.match.status == MatchStatus::kConverged, segments);
  }
  [[nodiscard]] std::size_t size() const { return poses_.size(); }

  /// The corrected poses of every scan added, in order (the mapper's when no loop is found).
  /// When `stop` becomes true (an interrupt), no more loops are looked for, and the graph of
  /// the loops found so far is solved (LoopClosureStats::stopped).
  std::vector<Pose2> Close(LoopClosureStats* stats = nullptr,
                           const std::atomic<bool>* stop = nullptr) const;
  /// A map of every kept scan inserted at `poses` (Close's), with the mapper's map parameters.
  [[nodiscard]] NavMap RebuildMap(const std::vector<Pose2>& poses) const;

 private:
  struct Edge {
    int a = 0, b = 0;
    Pose2 Z_a_b;            ///< b in a's frame
    Eigen::Vector3d sigma;  ///< in x, y (a's frame) and theta
    bool loop = false;
  };
  void AddScan(const Scan& scan, const Pose2& T_map_robot, bool observed,
               const std::vector<Segment>* segments);
  void InsertScan(NavMap& map, int k, const Pose2& T_map_robot) const;
  [[nodiscard]] int Candidate(int i, const std::vector<Pose2>& est, double since_loop_m,
                              double& window_m) const;
  [[nodiscard]] NavMap Submap(int j, int i, const std::vector<Pose2>& est) const;
  bool MatchLoop(int j, int i, const std::vector<Pose2>& est, double window_m, Edge& edge) const;
  void Solve(int last, const std::vector<Edge>& edges, std::vector<Pose2>& est,
             LoopClosureStats& st) const;

  MapperParams mapper_;
  LoopClosureParams params_;
  Segmenter segmenter_;
  Correlator correlator_;
  [[nodiscard]] const Scan& ScanOf(int k) const { return scans_[slot_[k]]; }
  [[nodiscard]] const std::vector<Segment>& SegmentsOf(int k) const {
    return segments_[slot_[k]];
  }

  std::vector<Scan> scans_;  ///< the kept scans
  std::vector<std::vector<Segment>> segments_;  ///< theirs
  std::vector<Pose2> poses_;
  std::vector<double> travel_;  ///< path length of the mapper's poses up to each scan [m]
  std::vector<int> slot_;  ///< per scan added: its index in scans_, -1 when not kept
  std::vector<bool> observed_;  ///< the mapper's match of the scan observed the whole pose
  std::size_t kept_beams_ = 0;
};

}  // namespace navmap
