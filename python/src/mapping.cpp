/// @file
/// IncrementalMapper: its parameters, the match result and the step result.

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "navmap/matching/incremental_mapper.hpp"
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

}  // namespace

void BindMapping(py::module_& m) {
  BindParams<CorrelatorParams>(m, "CorrelatorParams", "Scan-to-map correlation (Ceres).");
  BindParams<MotionModelParams>(m, "MotionModelParams", "Dead-reckoning prediction.");
  BindParams<CorrelativeSearchParams>(m, "CorrelativeSearchParams",
                                      "The correlative search of uncertain predictions.");
  BindParams<MapperParams>(m, "MapperParams",
                           "Segmenter, correlator, map and motion model of the mapper.");
  BindResults(m);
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
