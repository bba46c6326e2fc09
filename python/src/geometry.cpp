/// @file
/// Pose2, SensorModel and Scan.

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "navmap/scan/scan.hpp"

namespace navmap::python {
namespace {

const char* StatusText(BeamStatus s) {
  switch (s) {
    case BeamStatus::kValid: return "valid";
    case BeamStatus::kNotFinite: return "not_finite";
    case BeamStatus::kNonPositive: return "non_positive";
    case BeamStatus::kBelowMin: return "below_min";
    case BeamStatus::kMaxRange: return "max_range";
  }
  return "?";
}

std::string PoseRepr(const Pose2& p) {
  return "Pose2(" + std::string(py::repr(py::float_(p.x()))) + ", " +
         std::string(py::repr(py::float_(p.y()))) + ", " +
         std::string(py::repr(py::float_(p.theta()))) + ")";
}

/// Points (N, 2) mapped by T_a_b.
py::object TransformPoints(const Pose2& T_a_b, const py::handle& points) {
  py::ssize_t rows = 0;
  const std::vector<double> p = DoubleRows(points, 2, "points", rows);
  std::vector<double> out(p.size());
  for (py::ssize_t i = 0; i < rows; ++i) {
    const Eigen::Vector2d q = T_a_b * Eigen::Vector2d(p[2 * i], p[2 * i + 1]);
    out[2 * i] = q.x();
    out[2 * i + 1] = q.y();
  }
  return DoubleArray(out.data(), rows, 2);
}

void BindPose(py::module_& m) {
  py::class_<Pose2>(m, "Pose2",
                    "A rigid motion of the plane, T_a_b: rotation by theta [rad] then translation "
                    "by (x, y) [m]. theta is kept in (-pi, pi]. T_a_b * T_b_c = T_a_c and "
                    "T_a_b * p_b = p_a.")
      .def(py::init<double, double, double>(), "x"_a = 0.0, "y"_a = 0.0, "theta"_a = 0.0)
      .def(py::init([](const py::tuple& t) {
             if (t.size() != 3) throw py::value_error("Pose2: expected (x, y, theta)");
             return Pose2(t[0].cast<double>(), t[1].cast<double>(), t[2].cast<double>());
           }),
           "From a tuple (x, y, theta).")
      .def_property_readonly("x", &Pose2::x)
      .def_property_readonly("y", &Pose2::y)
      .def_property_readonly("theta", &Pose2::theta)
      .def_property_readonly("translation", &Pose2::translation, "(x, y)")
      .def("inverse", &Pose2::Inverse, "T_b_a from T_a_b.")
      .def("between", &Pose2::Between, "other"_a,
           "The motion from this pose to `other`, both in one frame: this^-1 * other.")
      .def("__mul__", [](const Pose2& a, const Pose2& b) { return a * b; }, py::is_operator())
      .def(
          "__mul__", [](const Pose2& a, const Eigen::Vector2d& p) { return a * p; },
          py::is_operator())
      .def("transform", &TransformPoints, "points"_a,
           "Maps an array of points of shape (N, 2) from frame b into frame a.")
      .def("to_tuple", [](const Pose2& p) { return py::make_tuple(p.x(), p.y(), p.theta()); })
      .def("__iter__",
           [](const Pose2& p) { return py::iter(py::make_tuple(p.x(), p.y(), p.theta())); })
      .def(
          "__eq__",
          [](const Pose2& a, const Pose2& b) {
            return a.x() == b.x() && a.y() == b.y() && a.theta() == b.theta();
          },
          py::is_operator())
      .def("__repr__", &PoseRepr)
      .def("__copy__", [](const Pose2& p) { return p; })
      .def("__deepcopy__", [](const Pose2& p, const py::object&) { return p; });
  py::implicitly_convertible<py::tuple, Pose2>();
  m.def("wrap_angle", &WrapAngle, "angle_rad"_a, "The angle wrapped into (-pi, pi].");
}

void BindSensorModel(py::module_& m) {
  py::class_<SensorModel>(m, "SensorModel", "What the scanner can measure.")
      .def(py::init([](double angular_resolution_rad, double min_range_m, double max_range_m,
                       double range_noise_m, double range_noise_per_m) {
             return SensorModel{angular_resolution_rad, min_range_m, max_range_m, range_noise_m,
                                range_noise_per_m};
           }),
           "angular_resolution_rad"_a = 0.0, "min_range_m"_a = 0.0, "max_range_m"_a = 80.0,
           "range_noise_m"_a = 0.05, "range_noise_per_m"_a = -1.0)
      .def_readwrite("angular_resolution_rad", &SensorModel::angular_resolution_rad,
                     "angle between successive beams [rad]; 0: from the beam angles")
      .def_readwrite("min_range_m", &SensorModel::min_range_m, "readings below are invalid [m]")
      .def_readwrite("max_range_m", &SensorModel::max_range_m,
                     "readings at or above are no return [m]")
      .def_readwrite("range_noise_m", &SensorModel::range_noise_m, "1-sigma range noise [m]")
      .def_readwrite("range_noise_per_m", &SensorModel::range_noise_per_m,
                     "growth of the range noise per metre of range [m/m]; IEPF's and LT's "
                     "thresholds grow by at most 3 times it; < 0: not known")
      .def("__repr__", [](const SensorModel& s) {
        return "SensorModel(angular_resolution_rad=" +
               std::string(py::repr(py::float_(s.angular_resolution_rad))) +
               ", min_range_m=" + std::string(py::repr(py::float_(s.min_range_m))) +
               ", max_range_m=" + std::string(py::repr(py::float_(s.max_range_m))) +
               ", range_noise_m=" + std::string(py::repr(py::float_(s.range_noise_m))) +
               ", range_noise_per_m=" +
               std::string(py::repr(py::float_(s.range_noise_per_m))) + ")";
      });
}

Scan MakeScan(const py::handle& ranges, const py::handle& angles, double stamp_s,
              std::optional<Pose2> odometry, const SensorModel& sensor, const Pose2& sensor_pose,
              const std::string& source) {
  Scan scan;
  scan.ranges_m = Doubles(ranges, "ranges");
  scan.angles_rad = Doubles(angles, "angles");
  if (scan.angles_rad.size() != scan.ranges_m.size()) {
    throw py::value_error("Scan: " + std::to_string(scan.ranges_m.size()) + " ranges but " +
                          std::to_string(scan.angles_rad.size()) + " angles");
  }
  scan.stamp_s = stamp_s;
  scan.T_odom_robot = odometry;
  scan.sensor = sensor;
  scan.T_robot_sensor = sensor_pose;
  scan.source = source;
  scan.Classify();
  return scan;
}

py::object StatusArray(const Scan& s) {
  void* data = nullptr;
  py::object out = NewArray({static_cast<py::ssize_t>(s.status.size())}, "uint8", data);
  if (!s.status.empty()) std::memcpy(data, s.status.data(), s.status.size());
  return out;
}

py::object ValidArray(const Scan& s) {
  void* data = nullptr;
  py::object out = NewArray({static_cast<py::ssize_t>(s.status.size())}, "bool", data);
  auto* p = static_cast<bool*>(data);
  for (std::size_t i = 0; i < s.status.size(); ++i) p[i] = s.status[i] == BeamStatus::kValid;
  return out;
}

/// Scan.uniform: evenly spaced beams.
Scan UniformScan(double start_angle_rad, double increment_rad, const py::handle& ranges,
                 const SensorModel& sensor, double stamp_s, std::optional<Pose2> odometry,
                 const Pose2& sensor_pose) {
  Scan s = Scan::FromUniform(start_angle_rad, increment_rad, Doubles(ranges, "ranges"), sensor);
  s.stamp_s = stamp_s;
  s.T_odom_robot = odometry;
  s.T_robot_sensor = sensor_pose;
  return s;
}

/// Scan.points: the valid beams as points (N, 2), sensor frame.
py::object ValidPoints(const Scan& s) {
  std::vector<double> xy;
  xy.reserve(2 * s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!s.valid(i)) continue;
    const Eigen::Vector2d p = s.Point(i);
    xy.push_back(p.x());
    xy.push_back(p.y());
  }
  return DoubleArray(xy.data(), static_cast<py::ssize_t>(xy.size() / 2), 2);
}

std::string ScanRepr(const Scan& s) {
  long valid = 0;
  for (std::size_t i = 0; i < s.size(); ++i) valid += s.valid(i) ? 1 : 0;
  return "<navmap.Scan " + std::to_string(s.size()) + " beams (" + std::to_string(valid) +
         " valid), stamp " + std::string(py::repr(py::float_(s.stamp_s))) + ">";
}

void BindScan(py::module_& m) {
  py::class_<Scan>(m, "Scan",
                   "One 2D laser scan in the sensor frame (x forward, y left, angles "
                   "counter-clockwise): ranges, beam angles, each beam's status, the stamp, the "
                   "robot's odometry pose if known, the sensor's mounting and model.")
      .def(py::init(&MakeScan), "ranges"_a, "angles"_a, "stamp_s"_a = 0.0,
           "odometry"_a = py::none(), "sensor"_a = SensorModel(), "sensor_pose"_a = Pose2(),
           "source"_a = "",
           "From arrays of ranges [m] and angles [rad] (increasing); every beam is classified "
           "against `sensor`. `odometry` is T_odom_robot, `sensor_pose` T_robot_sensor.")
      .def_static("uniform", &UniformScan, "start_angle_rad"_a, "increment_rad"_a, "ranges"_a,
                  "sensor"_a = SensorModel(), "stamp_s"_a = 0.0, "odometry"_a = py::none(),
                  "sensor_pose"_a = Pose2(),
                  "Evenly spaced beams; a sensor model without angular resolution takes the "
                  "increment.")
      .def_property_readonly(
          "ranges", [](const Scan& s) { return DoubleArray(s.ranges_m); },
          "the ranges [m] (a copy)")
      .def_property_readonly(
          "angles", [](const Scan& s) { return DoubleArray(s.angles_rad); },
          "the beam angles [rad] (a copy)")
      .def_property_readonly("status", &StatusArray,
                             "each beam's status code (uint8): 0 valid, 1 not finite, 2 not "
                             "positive, 3 below the minimum range, 4 no return")
      .def_property_readonly("valid", &ValidArray, "True for the valid beams")
      .def(
          "status_of", [](const Scan& s, std::size_t i) { return StatusText(s.status.at(i)); },
          "beam"_a, "The status of one beam as text ('valid', 'max_range', ...).")
      .def("points", &ValidPoints, "The valid beams as points (N, 2) in the sensor frame.")
      .def_readwrite("stamp_s", &Scan::stamp_s, "acquisition time [s]")
      .def_readwrite("odometry", &Scan::T_odom_robot,
                     "T_odom_robot, the robot's odometry pose, or None")
      .def_readwrite("sensor_pose", &Scan::T_robot_sensor, "T_robot_sensor, the mounting")
      .def_readwrite("sensor", &Scan::sensor, "the sensor model (classify() after a change)")
      .def_readwrite("source", &Scan::source, "where it came from, e.g. 'CObservation2DRangeScan'")
      .def("classify", &Scan::Classify, "Re-classifies every beam against the sensor model.")
      .def("consistent", &Scan::Consistent,
           "True when the scan is within navmap's limits (the readers only return such scans).")
      .def("__len__", &Scan::size)
      .def("__copy__", [](const Scan& s) { return s; })
      .def("__deepcopy__", [](const Scan& s, const py::object&) { return s; })
      .def("__repr__", &ScanRepr);
}

}  // namespace

void BindGeometry(py::module_& m) {
  BindPose(m);
  BindSensorModel(m);
  BindScan(m);
}

}  // namespace navmap::python
