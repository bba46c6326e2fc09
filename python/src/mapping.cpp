/// @file
/// IncrementalMapper: its parameters, the match result and the step result.

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/matching/loop_closure.hpp"
#include "params.hpp"

namespace navmap::python {
namespace {

/// The mapper with a lock: process() runs without the GIL, so two Python threads could call
/// it at once.
struct Mapper {
  explicit Mapper(const MapperParams& params) : mapper(params) {}
  IncrementalMapper mapper;
  std::mutex busy;
};

void BindResults(py::module_& m) {
  py::class_<MatchResult>(m, "MatchResult", "The outcome of one scan-to-map correlation.")
      .def_property_readonly("status", [](const MatchResult& r) { return ToString(r.status); },
                             "converged, degenerate, too-few-matches, rejected-by-prior, "
                             "empty-map, invalid-input or no-surface (see usable)")
      .def_readonly("T_map_sensor", &MatchResult::T_map_sensor, "the estimate (the guess if unusable)")
      .def_property_readonly(
          "covariance", [](const MatchResult& r) { return MatrixArray<3>(r.covariance); },
          "3x3 covariance of (x [m], y [m], theta [rad])")
      .def_readonly("iterations", &MatchResult::iterations)
      .def_readonly("matches", &MatchResult::matches)
      .def_readonly("inliers", &MatchResult::inliers)
      .def_readonly("scan_points", &MatchResult::scan_points)
      .def_readonly("final_cost", &MatchResult::final_cost)
      .def_readonly("prior_mahalanobis", &MatchResult::prior_mahalanobis)
      .def_readonly("observed_directions", &MatchResult::observed_directions)
      .def_readonly("message", &MatchResult::message)
      .def_readonly("rejected_values", &MatchResult::rejected_values)
      .def_property_readonly("inlier_fraction", &MatchResult::inlier_fraction)
      .def_property_readonly("usable", &MatchResult::usable,
                             "converged or degenerate: the pose can be used")
      .def("__repr__", [](const MatchResult& r) {
        return std::string("<navmap.MatchResult ") + ToString(r.status) + ", " +
               std::to_string(r.inliers) + "/" + std::to_string(r.scan_points) + " inliers>";
      });
  py::class_<StepResult>(m, "StepResult", "What the mapper did with one scan.")
      .def_readonly("T_map_robot", &StepResult::T_map_robot, "the pose estimate of this scan")
      .def_property_readonly("prediction", [](const StepResult& s) { return ToString(s.prediction); },
                             "where the prediction came from")
      .def_readonly("match", &StepResult::match)
      .def_readonly("inserted", &StepResult::inserted)
      .def_readonly("retried", &StepResult::retried)
      .def_property_readonly("searched", [](const StepResult& s) { return s.search.searched; },
                             "the prediction was uncertain and the correlative search ran")
      .def_property_readonly("search_kept", [](const StepResult& s) { return s.search.kept; },
                             "the match the search seeded was kept")
      .def_property_readonly("search_widened", [](const StepResult& s) { return s.search.widened; },
                             "every match was unusable or weak: the largest heading window was "
                             "searched too")
      .def_property_readonly("search_widened_kept",
                             [](const StepResult& s) { return s.search.widened_kept; },
                             "the match the widened search seeded was kept")
      .def_property_readonly("search_score", [](const StepResult& s) { return s.search.score; },
                             "the search's best score (0-1)")
      .def_readonly("t_search_ms", &StepResult::t_search_ms, "of t_match_ms, the search [ms]")
      .def_readonly("segments", &StepResult::segments, "segments of the scan")
      .def_readonly("surface_fraction", &StepResult::surface_fraction,
                    "of the valid beams with a neighbour, the fraction continuing it; below "
                    "min_surface_fraction the scan lies on no surface (status no-surface)")
      .def_readonly("sanitized", &StepResult::sanitized)
      .def_readonly("t_segment_ms", &StepResult::t_segment_ms)
      .def_readonly("t_match_ms", &StepResult::t_match_ms)
      .def_readonly("t_map_ms", &StepResult::t_map_ms)
      .def("__repr__", [](const StepResult& s) {
        return "<navmap.StepResult (" + std::to_string(s.T_map_robot.x()) + ", " +
               std::to_string(s.T_map_robot.y()) + ", " + std::to_string(s.T_map_robot.theta()) +
               "), " + StatusName(s) +
               (s.inserted ? ", inserted>" : ">");
      });
}

void BindLoopCloser(py::module_& m) {
  py::class_<LoopClosureStats>(m, "LoopClosureStats", "What LoopCloser.close() did.")
      .def_readonly("queries", &LoopClosureStats::queries, "scans that looked for a loop")
      .def_readonly("candidates", &LoopClosureStats::candidates,
                    "of them, with an earlier scan near enough")
      .def_readonly("loops", &LoopClosureStats::loops, "loop edges added")
      .def_readonly("solves", &LoopClosureStats::solves, "pose-graph solves")
      .def_readonly("unkept_scans", &LoopClosureStats::unkept_scans,
                    "scans past max_kept_beams (nodes only)")
      .def_readonly("t_search_s", &LoopClosureStats::t_search_s)
      .def_readonly("t_solve_s", &LoopClosureStats::t_solve_s);
  py::class_<LoopCloser>(m, "LoopCloser",
                         "Loop closure over a replayed trajectory, as navmap_replay does it: "
                         "add() every scan with the mapper's pose, then close().")
      .def(py::init([](const py::object& mapper, const py::object& params,
                       const py::kwargs& kwargs) {
             return std::make_unique<LoopCloser>(ParamsFrom<MapperParams>(mapper, py::dict()),
                                                 ParamsFrom<LoopClosureParams>(params, kwargs));
           }),
           "mapper"_a = py::none(), "params"_a = py::none(),
           "`mapper`: the MapperParams of the mapper that tracked the scans (default ones "
           "when None); `params`: LoopClosureParams (or a dict) and/or its fields as keyword "
           "arguments. Raises ValueError listing every broken rule.")
      .def("add", py::overload_cast<const Scan&, const Pose2&, bool>(&LoopCloser::Add), "scan"_a,
           "T_map_robot"_a, "observed"_a = true,
           "One scan and its pose from the mapper (StepResult.T_map_robot), in order; "
           "`observed`: the mapper's match observed the whole pose (status 'converged'), else "
           "the step to it is as uncertain as the motion model says.")
      .def(
          "add", [](LoopCloser& self, const Scan& scan, const StepResult& step) {
            self.Add(scan, step);
          },
          "scan"_a, "step"_a, "The same from the mapper's StepResult of the scan.")
      .def("__len__", &LoopCloser::size)
      .def(
          "close",
          [](const LoopCloser& self) {
            LoopClosureStats stats;
            std::vector<Pose2> poses;
            {
              py::gil_scoped_release no_gil;
              poses = self.Close(&stats);
            }
            return py::make_tuple(poses, stats);
          },
          "(poses, LoopClosureStats): the corrected pose of every scan added, in order. Runs "
          "without the GIL.")
      .def("rebuild_map", &LoopCloser::RebuildMap, "poses"_a,
           "A NavMap of the scans added, inserted at `poses` (close()'s).");
}

}  // namespace

void BindMapping(py::module_& m) {
  BindParams<CorrelatorParams>(m, "CorrelatorParams", "Scan-to-map correlation (Ceres).");
  BindParams<MotionModelParams>(m, "MotionModelParams", "Dead-reckoning prediction.");
  BindParams<CorrelativeSearchParams>(m, "CorrelativeSearchParams",
                                      "The correlative search of uncertain predictions.");
  BindParams<MapperParams>(m, "MapperParams",
                           "Segmenter, correlator, map and motion model of the mapper.");
  BindParams<LoopClosureParams>(m, "LoopClosureParams",
                                "Loop closure over a replayed trajectory (navmap_replay's).");
  BindResults(m);
  BindLoopCloser(m);
  py::class_<Mapper>(m, "IncrementalMapper",
                     "The incremental map, end to end: each scan is segmented, predicted by "
                     "dead reckoning, correlated with the map and, when the match is usable, "
                     "merged in.")
      .def(py::init([](const py::object& params, const py::kwargs& kwargs) {
             return std::make_unique<Mapper>(ParamsFrom<MapperParams>(params, kwargs));
           }),
           "params"_a = py::none(),
           "From MapperParams (or a dict) and/or its fields as keyword arguments, e.g. "
           "IncrementalMapper(segmenter={'algorithm': 'lt'}, use_odometry=False). Raises "
           "ValueError listing every broken rule.")
      .def(
          "process",
          [](Mapper& self, const Scan& scan, const std::optional<std::vector<Segment>>& segments) {
            py::gil_scoped_release no_gil;
            std::lock_guard<std::mutex> lock(self.busy);
            return segments ? self.mapper.Process(scan, *segments) : self.mapper.Process(scan);
          },
          "scan"_a, "segments"_a = py::none(),
          "The step for one scan; returns a StepResult. With `segments` (the scan's, sensor "
          "frame, e.g. from a successive segmenter) the mapper's own segmenter is skipped. "
          "Runs without the GIL.")
      .def_property_readonly(
          "map", [](const Mapper& self) -> const NavMap& { return self.mapper.map(); },
          py::return_value_policy::reference_internal,
          "The mapper's map (not a copy: it changes with every process()).")
      .def_property_readonly("params", [](const Mapper& self) { return self.mapper.params(); })
      .def_property_readonly("scans", [](const Mapper& self) { return self.mapper.scans(); });
}

}  // namespace navmap::python
