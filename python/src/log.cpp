/// @file
/// open_log: the readers of OpenLog as Python iterators of scans, with their options,
/// diagnostics and sensor report.

#include <memory>
#include <mutex>
#include <string>

#include "bindings.hpp"
#include "navmap/io/log_reader.hpp"
#include "params.hpp"

namespace navmap::python {
namespace {

using io::BagOptions;
using io::ReaderOptions;

/// A reader with a lock (next() runs without the GIL) that close() can end early.
struct Reader {
  std::unique_ptr<io::LogReader> reader;
  std::mutex busy;

  /// The reader; call with `busy` held.
  io::LogReader& get() {
    if (!reader) throw py::value_error("the log reader is closed");
    return *reader;
  }
  std::optional<Scan> Next() {
    Scan scan;
    bool more = false;
    {
      py::gil_scoped_release no_gil;
      std::lock_guard<std::mutex> lock(busy);
      more = get().Next(scan);
    }
    if (!more) return std::nullopt;
    return scan;
  }
  /// f(reader) with `busy` held.
  template <typename F>
  auto With(F f) {
    std::lock_guard<std::mutex> lock(busy);
    return f(get());
  }
};

void BindOptions(py::module_& m) {
  ExtraFields<io::SensorOverrides>::names = {"T_robot_sensor"};
  BindParams<io::SensorOverrides>(m, "SensorOverrides",
                                  "Sensor-model values given by the user; each wins over what the "
                                  "log states and what the data shows. None: left to the log.")
      .def_readwrite("T_robot_sensor", &io::SensorOverrides::T_robot_sensor,
                     "mounting of the sensor on the robot (Pose2), or None");
  py::class_<BagOptions>(m, "BagOptions",
                         "Which messages of a ROS bag make the scans and the odometry; an empty "
                         "field is picked from the bag.")
      .def(py::init([](std::string scan_topic, std::string odom_topic, std::string odom_frame,
                       std::string base_frame, std::string laser_frame) {
             return BagOptions{std::move(scan_topic), std::move(odom_topic), std::move(odom_frame),
                               std::move(base_frame), std::move(laser_frame)};
           }),
           "scan_topic"_a = "", "odom_topic"_a = "", "odom_frame"_a = "", "base_frame"_a = "",
           "laser_frame"_a = "")
      .def_readwrite("scan_topic", &BagOptions::scan_topic, "sensor_msgs/LaserScan")
      .def_readwrite("odom_topic", &BagOptions::odom_topic,
                     "nav_msgs/Odometry, or '/tf' for tf2_msgs/TFMessage")
      .def_readwrite("odom_frame", &BagOptions::odom_frame)
      .def_readwrite("base_frame", &BagOptions::base_frame)
      .def_readwrite("laser_frame", &BagOptions::laser_frame);
  py::class_<ReaderOptions>(m, "ReaderOptions", "How open_log reads.")
      .def(py::init([](bool strict, int max_kept_messages, const py::object& sensor,
                       int infer_scans, const py::object& bag) {
             ReaderOptions o;
             o.strict = strict;
             o.max_kept_messages = max_kept_messages;
             o.sensor = ParamsFrom<io::SensorOverrides>(sensor, py::dict());
             o.infer_scans = infer_scans;
             if (py::isinstance<py::dict>(bag)) {
               o.bag = py::module_::import("navmap._navmap").attr("BagOptions")(**bag).cast<BagOptions>();
             } else if (!bag.is_none()) {
               o.bag = bag.cast<BagOptions>();
             }
             return o;
           }),
           "strict"_a = false, "max_kept_messages"_a = 20, "sensor"_a = py::none(),
           "infer_scans"_a = 100, "bag"_a = py::none(),
           "strict: raise ParseError at the first corrupt record instead of skipping it; "
           "max_kept_messages: error messages kept in the diagnostics; sensor: SensorOverrides "
           "(or a dict); infer_scans: scans read ahead to infer the sensor model, >= 1; bag: "
           "BagOptions (or a dict), ROS bags only.")
      .def_readwrite("strict", &ReaderOptions::strict)
      .def_readwrite("max_kept_messages", &ReaderOptions::max_kept_messages)
      .def_readwrite("sensor", &ReaderOptions::sensor)
      .def_readwrite("infer_scans", &ReaderOptions::infer_scans)
      .def_readwrite("bag", &ReaderOptions::bag);
}

void BindReports(py::module_& m) {
  using D = io::ReadDiagnostics;
  py::class_<D>(m, "ReadDiagnostics", "What a reader met on its way through the log.")
      .def_readonly("records", &D::records)
      .def_readonly("scans", &D::scans)
      .def_readonly("odometry", &D::odometry)
      .def_readonly("corrupt", &D::corrupt, "records that could not be parsed, skipped")
      .def_readonly("truncated", &D::truncated)
      .def_readonly("ignored", &D::ignored, "records skipped by type: {name: count}")
      .def_readonly("messages", &D::messages, "the first error messages, 'file:line: what'")
      .def_readonly("notes", &D::notes,
                    "facts that are not errors: for a bag, the topics and frames read");
  using R = io::SensorReport;
  const auto source = [](io::ValueSource R::*f) {
    return [f](const R& r) { return io::ToString(r.*f); };
  };
  py::class_<R>(m, "SensorReport",
                "The sensor model a reader used and where each value came from ('default', "
                "'log', 'inferred' or 'flag').")
      .def_readonly("max_range_m", &R::max_range_m)
      .def_property_readonly("max_range_source", source(&R::max_range_source))
      .def_readonly("min_range_m", &R::min_range_m)
      .def_property_readonly("min_range_source", source(&R::min_range_source))
      .def_readonly("range_noise_m", &R::range_noise_m)
      .def_property_readonly("range_noise_source", source(&R::range_noise_source))
      .def_readonly("range_noise_scans", &R::range_noise_scans)
      .def_readonly("range_noise_per_m", &R::range_noise_per_m,
                    "growth of the range noise per metre of range; 0: none (the segmenters "
                    "then drop their assumed range growth); < 0: not known")
      .def_property_readonly("range_noise_per_m_source", source(&R::range_noise_per_m_source))
      .def_readonly("fov_rad", &R::fov_rad)
      .def_property_readonly("fov_source", source(&R::fov_source))
      .def_readonly("T_robot_sensor", &R::T_robot_sensor)
      .def_property_readonly("sensor_pose_source", source(&R::sensor_pose_source))
      .def_readonly("no_return_code_m", &R::no_return_code_m)
      .def_readonly("no_return_rule", &R::no_return_rule)
      .def_readonly("no_return_code_from_scan", &R::no_return_code_from_scan)
      .def_readonly("no_return_beams", &R::no_return_beams)
      .def_readonly("contradicted_max_range_m", &R::contradicted_max_range_m)
      .def_property_readonly("timestamps", [](const R& r) { return io::ToString(r.timestamps); })
      .def_readonly("stamps_zero", &R::stamps_zero)
      .def_readonly("stamps_repeated", &R::stamps_repeated)
      .def_readonly("stamps_back", &R::stamps_back)
      .def_readonly("stamps_not_finite", &R::stamps_not_finite)
      .def_readonly("notes", &R::notes);
}

ReaderOptions OptionsFrom(const py::object& options, const py::kwargs& kwargs) {
  if (!options.is_none()) {
    if (kwargs.size() > 0) throw py::type_error("open_log: give options or keyword arguments, not both");
    return options.cast<ReaderOptions>();
  }
  static const char* const kNames[] = {"strict", "max_kept_messages", "sensor", "infer_scans", "bag"};
  for (const auto& item : kwargs) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (const char* n : kNames) known = known || key == n;
    if (!known) {
      throw py::type_error("open_log: unknown option '" + key +
                           "' (options: strict, max_kept_messages, sensor, infer_scans, bag)");
    }
  }
  return py::module_::import("navmap._navmap").attr("ReaderOptions")(**kwargs).cast<ReaderOptions>();
}

}  // namespace

void BindLog(py::module_& m) {
  BindOptions(m);
  BindReports(m);
  py::class_<Reader>(m, "LogReader",
                     "A log read one scan at a time: iterate it for Scan objects (each read "
                     "without the GIL). Use it as a context manager, or close() it, to end a "
                     "rawlog's reader process early.")
      .def("__iter__", [](Reader& r) -> Reader& { return r; })
      .def("__next__",
           [](Reader& r) {
             std::optional<Scan> scan = r.Next();
             if (!scan) throw py::stop_iteration();
             return std::move(*scan);
           })
      .def("read", &Reader::Next, "The next Scan, or None at the end of the log.")
      .def_property_readonly(
          "diagnostics", [](Reader& r) { return r.With([](io::LogReader& l) { return l.diagnostics(); }); },
          "ReadDiagnostics so far (a copy)")
      .def_property_readonly(
          "sensor_report", [](Reader& r) { return r.With([](io::LogReader& l) { return l.sensor_report(); }); },
          "SensorReport so far (a copy)")
      .def_property_readonly("format", [](Reader& r) { return r.With([](io::LogReader& l) { return io::ToString(l.format()); }); },
                             "carmen, mrpt-rawlog, ros1-bag or ros2-bag")
      .def_property_readonly("path", [](Reader& r) { return r.With([](io::LogReader& l) { return l.path(); }); })
      .def_property_readonly("progress", [](Reader& r) { return r.With([](io::LogReader& l) { return l.progress(); }); },
                             "fraction of the file consumed, or a negative value if unknown")
      .def("close",
           [](Reader& r) {
             py::gil_scoped_release no_gil;
             std::lock_guard<std::mutex> lock(r.busy);
             r.reader.reset();
           })
      .def_property_readonly("closed", [](const Reader& r) { return !r.reader; })
      .def("__enter__", [](Reader& r) -> Reader& { return r; })
      .def("__exit__", [](Reader& r, const py::args&) {
        py::gil_scoped_release no_gil;
        std::lock_guard<std::mutex> lock(r.busy);
        r.reader.reset();
      });
  m.def(
      "open_log",
      [](const std::string& path, const py::object& options, const py::kwargs& kwargs) {
        const ReaderOptions o = OptionsFrom(options, kwargs);
        auto r = std::make_unique<Reader>();
        py::gil_scoped_release no_gil;
        r->reader = io::OpenLog(path, o);
        return r;
      },
      "path"_a, "options"_a = py::none(),
      "Opens a laser log of the format found in its content (CARMEN, MRPT rawlog, ROS bag). "
      "Options as a ReaderOptions or as its fields: open_log(path, strict=True, "
      "sensor={'max_range_m': 30.0}, bag={'scan_topic': '/scan'}). A file that cannot be "
      "opened raises ParseError; bad options raise ValueError.");
  m.def(
      "detect_format", [](const std::string& path) { return io::ToString(io::DetectFormat(path)); },
      "path"_a, "The format open_log would read the file as.");
}

}  // namespace navmap::python
