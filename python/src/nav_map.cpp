/// @file
/// NavMap: its parameters, segments, queries, saving and loading.

#include <string>
#include <vector>

#include "bindings.hpp"
#include "navmap/map/map_io.hpp"
#include "navmap/map/nav_map.hpp"
#include "params.hpp"

namespace navmap::python {
namespace {

/// As in the map file (map_io.hpp).
const char* KindText(EndpointKind k) {
  switch (k) {
    case EndpointKind::kUnknown: return "unknown";
    case EndpointKind::kCorner: return "corner";
    case EndpointKind::kOcclusion: return "occlusion";
    case EndpointKind::kRangeEnd: return "range_end";
    case EndpointKind::kEdge: return "edge";
  }
  return "?";
}

const char* OccupancyText(Occupancy o) {
  switch (o) {
    case Occupancy::kUnknown: return "unknown";
    case Occupancy::kFree: return "free";
    case Occupancy::kOccupied: return "occupied";
  }
  return "?";
}

std::vector<Pose2> Poses(const py::handle& poses) {
  std::vector<Pose2> out;
  if (poses.is_none()) return out;
  for (const py::handle p : poses) out.push_back(p.cast<Pose2>());
  return out;
}

void BindValues(py::module_& m) {
  py::class_<MapSegment>(m, "MapSegment",
                         "A wall piece of the map (map frame): its Segment, what ends it at "
                         "either end, how many scan segments were merged into it, and its "
                         "corner links.")
      .def_readonly("id", &MapSegment::id, "index in NavMap.segments")
      .def_readonly("segment", &MapSegment::segment)
      .def_property_readonly("start", [](const MapSegment& s) { return s.segment.start; })
      .def_property_readonly("end", [](const MapSegment& s) { return s.segment.end; })
      .def_property_readonly("start_kind", [](const MapSegment& s) { return KindText(s.start_kind); },
                             "unknown, corner, occlusion, range_end or edge")
      .def_property_readonly("end_kind", [](const MapSegment& s) { return KindText(s.end_kind); })
      .def_readonly("observations", &MapSegment::observations)
      .def_readonly("start_link", &MapSegment::start_link,
                    "id of the segment whose end meets this start at a corner, or -1")
      .def_readonly("end_link", &MapSegment::end_link)
      .def("__repr__", [](const MapSegment& s) {
        return "<navmap.MapSegment " + std::to_string(s.id) + ": " +
               std::to_string(s.segment.length()) + " m, " + std::to_string(s.observations) +
               " observations>";
      });
  py::class_<RayHit>(m, "RayHit", "The first segment a ray hits.")
      .def_readonly("segment_id", &RayHit::segment_id)
      .def_readonly("range_m", &RayHit::range_m)
      .def_readonly("point", &RayHit::point)
      .def_readonly("from_front", &RayHit::from_front,
                    "the ray hits the side the wall was seen from");
  py::class_<SegmentDistance>(m, "SegmentDistance",
                              "The nearest map segment to a point and the point's signed distance "
                              "(negative on the side the wall was seen from).")
      .def_readonly("segment_id", &SegmentDistance::segment_id)
      .def_readonly("signed_distance_m", &SegmentDistance::signed_distance_m)
      .def_readonly("closest_point", &SegmentDistance::closest_point);
  py::class_<VisibilityPolygon>(m, "VisibilityPolygon", "The area one scan saw free (map frame).")
      .def_readonly("T_map_sensor", &VisibilityPolygon::T_map_sensor)
      .def_property_readonly(
          "vertices",
          [](const VisibilityPolygon& v) {
            std::vector<double> xy;
            for (const auto& p : v.vertices) xy.insert(xy.end(), {p.x(), p.y()});
            return DoubleArray(xy.data(), static_cast<py::ssize_t>(v.vertices.size()), 2);
          },
          "(N, 2) float64, not repeated at the end");
  py::class_<InsertStats>(m, "InsertStats", "What one insertion did.")
      .def_readonly("merged", &InsertStats::merged)
      .def_readonly("added", &InsertStats::added)
      .def_readonly("fused", &InsertStats::fused)
      .def_readonly("rejected", &InsertStats::rejected)
      .def_readonly("removed", &InsertStats::removed)
      .def_readonly("skipped", &InsertStats::skipped)
      .def_readonly("points_added", &InsertStats::points_added)
      .def_readonly("visibility_stored", &InsertStats::visibility_stored);
}

void BindQueries(py::class_<NavMap>& cls) {
  cls.def("ray_cast", &NavMap::RayCast, "origin"_a, "direction"_a, "max_range_m"_a,
          "The first segment hit by the ray from `origin` along the unit `direction` within "
          "`max_range_m` (either side): a RayHit, or None.");
  cls.def("signed_distance", &NavMap::SignedDistance, "point"_a, "max_distance_m"_a,
          "The nearest segment within `max_distance_m`: a SegmentDistance, or None.");
  cls.def(
      "classify", [](const NavMap& map, const Eigen::Vector2d& p) { return OccupancyText(map.Classify(p)); },
      "point"_a,
      "'occupied' (within occupied_distance_m of a segment), else 'free' (inside a stored "
      "visibility polygon), else 'unknown'.");
  cls.def(
      "segments_near",
      [](const NavMap& map, const Eigen::Vector2d& p, double radius_m) {
        std::vector<int> ids;
        map.SegmentsNear(p, radius_m, ids);
        return ids;
      },
      "point"_a, "radius_m"_a, "Ids of the segments within `radius_m`, ascending.");
  cls.def("nearest_point", &NavMap::NearestPoint, "point"_a, "radius_m"_a,
          "The stored map point nearest to `point` within `radius_m`, or None.");
  cls.def(
      "points_near",
      [](const NavMap& map, const Eigen::Vector2d& p, double radius_m) {
        std::vector<Eigen::Vector2d> pts;
        map.PointsNear(p, radius_m, pts);
        std::vector<double> xy;
        for (const auto& q : pts) xy.insert(xy.end(), {q.x(), q.y()});
        return DoubleArray(xy.data(), static_cast<py::ssize_t>(pts.size()), 2);
      },
      "point"_a, "radius_m"_a, "The stored map points within `radius_m`, (N, 2).");
  cls.def("polygons", &NavMap::Polygons,
          "Chains of segment ids connected at corners; a closed one repeats its first id.");
}

/// NavMap's file input and output: JSON (save, load, to_json, from_json) and SVG.
void BindFiles(py::class_<NavMap>& cls) {
  cls.def(
      "save", [](const NavMap& map, const std::string& path) { SaveMap(map, path); }, "path"_a,
      "Writes the map as JSON (docs/map_format.md).");
  cls.def_static("load", &LoadMap, "path"_a, py::call_guard<py::gil_scoped_release>(),
                 "Reads a map written by save(); a bad file raises ParseError naming the file, "
                 "the line and the field.");
  cls.def("to_json", &MapToJson);
  cls.def_static("from_json", &MapFromJson, "json"_a, "source"_a = "<string>");
  cls.def(
      "save_svg",
      [](const NavMap& map, const std::string& path, const py::object& trajectory,
         const py::object& odometry, const std::string& caption) {
        MapSvgOptions options;
        options.caption = caption;
        SaveMapSvg(map, path, Poses(trajectory), Poses(odometry), options);
      },
      "path"_a, "trajectory"_a = py::none(), "odometry"_a = py::none(), "caption"_a = "",
      "Draws the map, the seen-free area and, if given, the trajectories (sequences of Pose2).");
}

}  // namespace

void BindMap(py::module_& m) {
  BindParams<MapParams>(m, "MapParams", "Merging, polygons, negative evidence and free space.");
  BindValues(m);
  py::class_<NavMap> cls(m, "NavMap",
                         "The polygonal navigation map (map frame). Queries may run "
                         "concurrently with each other, not with insert or the mapper's process.");
  cls.def(py::init([](const py::object& params, const py::kwargs& kwargs) {
            return NavMap(ParamsFrom<MapParams>(params, kwargs));
          }),
          "params"_a = py::none(), "An empty map.");
  cls.def_property_readonly("segments", &NavMap::segments, "list of MapSegment; segments[i].id == i");
  cls.def_property_readonly(
      "segment_array",
      [](const NavMap& map) {
        std::vector<double> v;
        for (const MapSegment& s : map.segments()) {
          v.insert(v.end(), {s.segment.start.x(), s.segment.start.y(), s.segment.end.x(),
                             s.segment.end.y()});
        }
        return DoubleArray(v.data(), static_cast<py::ssize_t>(map.segments().size()), 4);
      },
      "(N, 4) float64: x0, y0, x1, y1 of each map segment");
  cls.def("__len__", [](const NavMap& map) { return map.segments().size(); });
  cls.def_property_readonly("empty", &NavMap::empty);
  cls.def_property_readonly("num_points", &NavMap::num_points);
  cls.def_property_readonly("num_visibility_polygons", &NavMap::num_visibility_polygons);
  cls.def("visibility_polygons", &NavMap::VisibilityPolygons);
  cls.def("memory_bytes", &NavMap::MemoryBytes);
  cls.def_property_readonly("params", &NavMap::params, py::return_value_policy::copy);
  cls.def("insert", &NavMap::Insert, "segments"_a, "scan"_a, "T_map_sensor"_a,
          "Merges a corrected scan: its segments (sensor frame, from a segmenter run on `scan`) "
          "placed by T_map_sensor. Returns InsertStats.");
  BindQueries(cls);
  BindFiles(cls);
  cls.def("__copy__", [](const NavMap& map) { return NavMap(map); });
  cls.def("__deepcopy__", [](const NavMap& map, const py::object&) { return NavMap(map); });
  cls.def("__repr__", [](const NavMap& map) {
    return "<navmap.NavMap " + std::to_string(map.segments().size()) + " segments, " +
           std::to_string(map.num_points()) + " points, " +
           std::to_string(map.num_visibility_polygons()) + " visibility polygons>";
  });
  m.def("save_map", &SaveMap, "map"_a, "path"_a);
  m.def("load_map", &LoadMap, "path"_a, py::call_guard<py::gil_scoped_release>());
}

}  // namespace navmap::python
