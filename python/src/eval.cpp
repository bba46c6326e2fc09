/// @file
/// The relations metric (eval/relations.hpp) and TUM trajectories (eval/trajectory.hpp).
/// A trajectory is an array of shape (N, 4): stamp [s], x [m], y [m], theta [rad].

#include <string>
#include <vector>

#include "bindings.hpp"
#include "navmap/eval/relations.hpp"
#include "navmap/eval/trajectory.hpp"
#include "params.hpp"

namespace navmap::python {
namespace {

using eval::Relation;
using eval::RelationsResult;
using eval::Trajectory;

py::object TrajectoryArray(const Trajectory& t) {
  std::vector<double> v;
  v.reserve(4 * t.size());
  for (const auto& p : t) {
    v.insert(v.end(), {p.stamp_s, p.T_world_robot.x(), p.T_world_robot.y(), p.T_world_robot.theta()});
  }
  return DoubleArray(v.data(), static_cast<py::ssize_t>(t.size()), 4);
}

/// An (N, 4) array-like, or a sequence of (stamp, Pose2) pairs.
Trajectory TrajectoryFrom(const py::handle& poses) {
  Trajectory t;
  if (py::isinstance<py::sequence>(poses) && !py::isinstance<py::str>(poses) && py::len(poses) > 0) {
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(poses);
    const py::object first = seq[0];
    if (py::isinstance<py::sequence>(first) && py::len(first) == 2) {
      for (const py::handle item : seq) {
        const py::sequence pair = py::reinterpret_borrow<py::sequence>(item);
        t.push_back({pair[0].cast<double>(), pair[1].cast<Pose2>()});
      }
      return t;
    }
  }
  py::ssize_t rows = 0;
  const std::vector<double> v = DoubleRows(poses, 4, "trajectory", rows);
  for (py::ssize_t i = 0; i < rows; ++i) {
    t.push_back({v[4 * i], Pose2(v[4 * i + 1], v[4 * i + 2], v[4 * i + 3])});
  }
  return t;
}

/// With `lenient`, bad lines are skipped and returned as messages; otherwise the first raises.
template <typename F>
py::object ReadMaybeLenient(F read, bool lenient) {
  eval::SkippedLines skipped;
  py::object value = read(lenient ? &skipped : nullptr);
  if (!lenient) return value;
  std::vector<std::string> messages;
  for (const ParseError& e : skipped.first) messages.emplace_back(e.what());
  return py::make_tuple(value, skipped.count, messages);
}

void BindRelations(py::module_& m) {
  py::class_<Relation>(m, "Relation",
                       "A true motion T_1_2 from the robot pose at t1 to the pose at t2, in the "
                       "frame of the pose at t1.")
      .def(py::init([](double t1_s, double t2_s, const Pose2& T_1_2) {
             return Relation{t1_s, t2_s, T_1_2, 0};
           }),
           "t1_s"_a, "t2_s"_a, "T_1_2"_a)
      .def_readwrite("t1_s", &Relation::t1_s)
      .def_readwrite("t2_s", &Relation::t2_s)
      .def_readwrite("T_1_2", &Relation::T_1_2)
      .def_readonly("line", &Relation::line, "the file's line it was read from, or 0");
  py::class_<eval::ErrorStats>(m, "ErrorStats", "Mean, standard deviation and maximum.")
      .def_readonly("mean", &eval::ErrorStats::mean)
      .def_readonly("std", &eval::ErrorStats::std)
      .def_readonly("max", &eval::ErrorStats::max)
      .def("__repr__", [](const eval::ErrorStats& s) {
        return "ErrorStats(mean=" + std::string(py::repr(py::float_(s.mean))) +
               ", std=" + std::string(py::repr(py::float_(s.std))) +
               ", max=" + std::string(py::repr(py::float_(s.max))) + ")";
      });
  py::class_<eval::RelationError>(m, "RelationError", "The error of one used relation.")
      .def_readonly("relation", &eval::RelationError::relation)
      .def_readonly("pose1", &eval::RelationError::pose1)
      .def_readonly("pose2", &eval::RelationError::pose2)
      .def_readonly("E", &eval::RelationError::E, "(estimated motion)^-1 * (true motion)")
      .def_readonly("translational_m", &eval::RelationError::translational_m)
      .def_readonly("rotational_rad", &eval::RelationError::rotational_rad);
  py::class_<eval::SkippedRelation>(m, "SkippedRelation",
                                    "A relation without a pose within max_dt_s of t1 or t2.")
      .def_readonly("relation", &eval::SkippedRelation::relation)
      .def_readonly("dt1_s", &eval::SkippedRelation::dt1_s)
      .def_readonly("dt2_s", &eval::SkippedRelation::dt2_s);
  py::class_<RelationsResult>(m, "RelationsResult",
                              "The relations metric of Kuemmerle et al.: statistics of the "
                              "translational [m] and rotational [deg] errors.")
      .def_readonly("used", &RelationsResult::used)
      .def_readonly("skipped", &RelationsResult::skipped)
      .def_readonly("translational_m", &RelationsResult::translational_m)
      .def_readonly("rotational_deg", &RelationsResult::rotational_deg)
      .def_readonly("max_dt_s", &RelationsResult::max_dt_s)
      .def_readonly("max_matched_dt_s", &RelationsResult::max_matched_dt_s)
      .def_readonly("errors", &RelationsResult::errors)
      .def_readonly("skipped_relations", &RelationsResult::skipped_relations)
      .def_property_readonly("ok", &RelationsResult::ok, "False when no relation could be used")
      .def("to_json", [](const RelationsResult& r) { return eval::ToJson(r); },
           "The summary as navmap_eval --json writes it.");
}

}  // namespace

void BindEval(py::module_& m) {
  BindParams<eval::RelationsParams>(m, "RelationsParams", "The relations metric's tolerance.");
  BindRelations(m);
  m.def(
      "read_relations",
      [](const std::string& path, bool lenient) {
        return ReadMaybeLenient(
            [&](eval::SkippedLines* s) { return py::cast(eval::ReadRelations(path, s)); }, lenient);
      },
      "path"_a, "lenient"_a = false,
      "Reads a relations file (t1 t2 x y z roll pitch yaw a line); a bad line raises ParseError "
      "naming the file, the line and the field. lenient=True returns (relations, skipped count, "
      "messages) instead.");
  m.def(
      "read_tum",
      [](const std::string& path, bool lenient) {
        return ReadMaybeLenient(
            [&](eval::SkippedLines* s) { return TrajectoryArray(eval::ReadTum(path, s)); }, lenient);
      },
      "path"_a, "lenient"_a = false,
      "Reads a TUM trajectory as an (N, 4) array: stamp, x, y, theta (the yaw of the "
      "quaternion). lenient=True returns (trajectory, skipped count, messages).");
  m.def(
      "write_tum",
      [](const std::string& path, const py::handle& trajectory) {
        eval::WriteTum(path, TrajectoryFrom(trajectory));
      },
      "path"_a, "trajectory"_a,
      "Writes a trajectory ((N, 4) array or (stamp, Pose2) pairs) as navmap_replay does.");
  m.def(
      "evaluate_relations",
      [](const py::handle& trajectory, const std::vector<Relation>& relations,
         const py::object& params, const py::kwargs& kwargs) {
        return eval::EvaluateRelations(TrajectoryFrom(trajectory), relations,
                                       ParamsFrom<eval::RelationsParams>(params, kwargs));
      },
      "trajectory"_a, "relations"_a, "params"_a = py::none(),
      "The relations metric of `trajectory` ((N, 4) array of stamp, x, y, theta, or (stamp, "
      "Pose2) pairs; any order) against `relations`; e.g. max_dt_s=0.01.");
}

}  // namespace navmap::python
