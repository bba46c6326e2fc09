/// @file
/// The segmenters (batch and successive), their parameters, segments and results.

#include <cstdint>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "params.hpp"

namespace navmap::python {
namespace {

/// Segments as an (N, 4) array of start and end points.
py::object Endpoints(const std::vector<Segment>& segments) {
  void* data = nullptr;
  py::object out = NewArray({static_cast<py::ssize_t>(segments.size()), 4}, "float64", data);
  auto* p = static_cast<double*>(data);
  for (const Segment& s : segments) {
    *p++ = s.start.x();
    *p++ = s.start.y();
    *p++ = s.end.x();
    *p++ = s.end.y();
  }
  return out;
}

/// One int32 column of the segments: `Get` of each.
template <typename Get>
py::object IntColumn(const std::vector<Segment>& segments, int cols, Get get) {
  void* data = nullptr;
  const auto n = static_cast<py::ssize_t>(segments.size());
  py::object out = cols == 1 ? NewArray({n}, "int32", data) : NewArray({n, cols}, "int32", data);
  auto* p = static_cast<std::int32_t*>(data);
  for (const Segment& s : segments) p = get(s, p);
  return out;
}

void BindSegment(py::module_& m) {
  py::class_<Segment>(m, "Segment",
                      "A fitted line segment in the frame of its points (the sensor frame for "
                      "segmenter output): the endpoints are the projections of the first and "
                      "last point onto the total-least-squares line a x + b y + c = 0, whose "
                      "normal (a, b) faces away from the sensor.")
      .def_readonly("start", &Segment::start, "(x, y) [m]")
      .def_readonly("end", &Segment::end, "(x, y) [m]")
      .def_property_readonly(
          "line", [](const Segment& s) { return py::make_tuple(s.line.a(), s.line.b(), s.line.c()); },
          "(a, b, c) of a x + b y + c = 0, a^2 + b^2 = 1")
      .def_readonly("num_points", &Segment::num_points)
      .def_readonly("first_beam", &Segment::first_beam)
      .def_readonly("last_beam", &Segment::last_beam, "inclusive")
      .def_readonly("mean_residual_m", &Segment::mean_residual_m)
      .def_readonly("max_residual_m", &Segment::max_residual_m)
      .def_property_readonly(
          "covariance", [](const Segment& s) { return MatrixArray<2>(s.covariance); },
          "2x2 covariance of the line's (alpha [rad], rho [m])")
      .def_property_readonly("length", &Segment::length)
      .def_property_readonly("direction", &Segment::direction, "unit vector start -> end")
      .def_property_readonly("normal", &Segment::normal)
      .def_property_readonly("midpoint", &Segment::midpoint)
      .def("distance_to", &Segment::DistanceTo, "point"_a,
           "Distance of a point from the segment (not the infinite line).")
      .def("__repr__", [](const Segment& s) {
        return "<navmap.Segment (" + std::to_string(s.start.x()) + ", " +
               std::to_string(s.start.y()) + ") -> (" + std::to_string(s.end.x()) + ", " +
               std::to_string(s.end.y()) + "), " + std::to_string(s.num_points) + " points>";
      });
}

/// BeamCounts and SegmentationDiagnostics: what a segmentation dropped.
void BindDiagnostics(py::module_& m) {
  py::class_<BeamCounts>(m, "BeamCounts", "Invalid beams, by reason.")
      .def_readonly("not_finite", &BeamCounts::not_finite)
      .def_readonly("non_positive", &BeamCounts::non_positive)
      .def_readonly("below_min", &BeamCounts::below_min)
      .def_readonly("max_range", &BeamCounts::max_range)
      .def_property_readonly("total", &BeamCounts::total);
  using D = SegmentationDiagnostics;
  py::class_<D>(m, "SegmentationDiagnostics", "What a segmentation dropped, and why.")
      .def_readonly("beams", &D::beams)
      .def_readonly("invalid_beams", &D::invalid_beams)
      .def_readonly("candidates", &D::candidates, "candidate segments before the filters")
      .def_readonly("segments", &D::segments)
      .def_readonly("points_in_segments", &D::points_in_segments)
      .def_readonly("dropped_few_points", &D::dropped_few_points)
      .def_readonly("dropped_short", &D::dropped_short)
      .def_readonly("points_dropped", &D::points_dropped)
      .def_readonly("points_trimmed", &D::points_trimmed, "mixed-pixel end points removed");
}

void BindResult(py::module_& m) {
  BindDiagnostics(m);
  using R = SegmentationResult;
  py::class_<R>(m, "SegmentationResult",
                "The segments of one scan in beam order, in the sensor frame, with the "
                "diagnostics. Iterating gives Segment objects; the arrays give them at once.")
      .def_readonly("segments", &R::segments, "list of Segment")
      .def_readonly("diagnostics", &R::diagnostics)
      .def_property_readonly(
          "endpoints", [](const R& r) { return Endpoints(r.segments); },
          "(N, 4) float64: x0, y0, x1, y1 of each segment [m]")
      .def_property_readonly(
          "num_points",
          [](const R& r) {
            return IntColumn(r.segments, 1, [](const Segment& s, std::int32_t* p) {
              *p = s.num_points;
              return p + 1;
            });
          },
          "(N,) int32: the points each segment was fitted to")
      .def_property_readonly(
          "beams",
          [](const R& r) {
            return IntColumn(r.segments, 2, [](const Segment& s, std::int32_t* p) {
              p[0] = s.first_beam;
              p[1] = s.last_beam;
              return p + 2;
            });
          },
          "(N, 2) int32: first and last beam of each segment (inclusive)")
      .def_property_readonly(
          "lines",
          [](const R& r) {
            std::vector<double> v;
            v.reserve(3 * r.segments.size());
            for (const Segment& s : r.segments) v.insert(v.end(), {s.line.a(), s.line.b(), s.line.c()});
            return DoubleArray(v.data(), static_cast<py::ssize_t>(r.segments.size()), 3);
          },
          "(N, 3) float64: a, b, c of each segment's line")
      .def("__len__", [](const R& r) { return r.segments.size(); })
      .def("__getitem__",
           [](const R& r, py::ssize_t i) {
             const auto n = static_cast<py::ssize_t>(r.segments.size());
             if (i < 0) i += n;
             if (i < 0 || i >= n) throw py::index_error("segment index out of range");
             return r.segments[static_cast<std::size_t>(i)];
           })
      .def(
          "__iter__", [](const R& r) { return py::make_iterator(r.segments.begin(), r.segments.end()); },
          py::keep_alive<0, 1>());
}

void BindParamsStructs(py::module_& m) {
  BindParams<RangeThreshold>(m, "RangeThreshold",
                             "T(r) = max(base_m + per_range * r, noise_sigmas * sigma).");
  BindParams<BreakpointParams>(m, "BreakpointParams",
                               "Borges and Aldon's adaptive breakpoint detector.");
  BindParams<PostParams>(m, "PostParams", "Post-processing of every candidate segment.");
  BindParams<SefParams>(m, "SefParams", "Successive Edge Following.");
  BindParams<LtParams>(m, "LtParams", "Line Tracking.");
  BindParams<IepfParams>(m, "IepfParams", "Iterative End Point Fit (split-and-merge).");
  BindParams<SegmenterParams>(m, "SegmenterParams",
                              "The segmenter chosen at run time and the parameters of all three.");
}

/// The batch API of a segmenter class.
template <typename Seg, typename Cls>
void DefBatch(Cls& cls) {
  using P = std::decay_t<decltype(std::declval<Seg&>().params())>;
  cls.def(py::init([](const py::object& params, const py::kwargs& kwargs) {
            return Seg(ParamsFrom<P>(params, kwargs));
          }),
          "params"_a = py::none(),
          "From a parameter object (or dict) and/or its fields as keyword arguments. Raises "
          "ValueError listing every broken rule.");
  cls.def(
      "run", [](Seg& s, const Scan& scan) { return s.Run(scan); }, "scan"_a,
      "Segments a whole scan; returns a SegmentationResult.");
  cls.def("__call__", [](Seg& s, const Scan& scan) { return s.Run(scan); }, "scan"_a);
}

/// The successive API: beams pushed as they arrive, each segment out as soon as it is closed.
template <typename Seg, typename Cls>
void DefSuccessive(Cls& cls) {
  cls.def_property_readonly("params", [](const Seg& s) { return s.params(); });
  cls.def("begin", &Seg::Begin, "sensor"_a, "Starts a new scan.");
  cls.def("push", &Seg::Push, "range_m"_a, "angle_rad"_a,
          "Feeds the next beam (in increasing angle); returns a Segment it completed, or None.");
  cls.def(
      "push_beams",
      [](Seg& s, const py::handle& ranges, const py::handle& angles) {
        const std::vector<double> r = Doubles(ranges, "ranges"), a = Doubles(angles, "angles");
        if (r.size() != a.size()) throw py::value_error("push_beams: ranges and angles differ in length");
        std::vector<Segment> out;
        for (std::size_t i = 0; i < r.size(); ++i) {
          if (auto seg = s.Push(r[i], a[i])) out.push_back(std::move(*seg));
        }
        return out;
      },
      "ranges"_a, "angles"_a, "Pushes several beams; returns the segments they closed.");
  cls.def(
      "end",
      [](Seg& s) {
        std::vector<Segment> out;
        while (auto seg = s.End()) out.push_back(std::move(*seg));
        return out;
      },
      "Ends the scan; returns the segments still due (the last open one; with LT also one held\n"
      "for its boundary), as a list.");
  cls.def_property_readonly("stream_diagnostics", &Seg::stream_diagnostics,
                            "diagnostics of the scan being streamed");
}

}  // namespace

void BindSegmentation(py::module_& m) {
  BindSegment(m);
  BindResult(m);
  BindParamsStructs(m);

  py::class_<SefSegmenter> sef(m, "SefSegmenter",
                               "Successive Edge Following, batch (run) and successive (begin, "
                               "push, end); both give the same segments.");
  DefBatch<SefSegmenter>(sef);
  DefSuccessive<SefSegmenter>(sef);
  py::class_<LtSegmenter> lt(m, "LtSegmenter",
                             "Line Tracking, batch (run) and successive (begin, push, end); both "
                             "give the same segments.");
  DefBatch<LtSegmenter>(lt);
  DefSuccessive<LtSegmenter>(lt);
  py::class_<IepfSegmenter> iepf(m, "IepfSegmenter", "Iterative End Point Fit (split-and-merge).");
  DefBatch<IepfSegmenter>(iepf);
  iepf.def_property_readonly("params", [](const IepfSegmenter& s) { return s.params(); });

  py::class_<Segmenter> any(m, "Segmenter",
                            "The segmenter of SegmenterParams.algorithm: Segmenter(algorithm='lt', "
                            "lt={'seed_points': 5}).");
  any.def(py::init([](const py::object& params, const py::kwargs& kwargs) {
            return Segmenter(ParamsFrom<SegmenterParams>(params, kwargs));
          }),
          "params"_a = py::none());
  any.def_property_readonly("algorithm", [](const Segmenter& s) { return ToString(s.algorithm()); });
  any.def("run", [](Segmenter& s, const Scan& scan) { return s.Run(scan); }, "scan"_a);
  any.def("__call__", [](Segmenter& s, const Scan& scan) { return s.Run(scan); }, "scan"_a);

  m.def(
      "segment",
      [](const Scan& scan, const py::object& params, const py::kwargs& kwargs) {
        Segmenter s(ParamsFrom<SegmenterParams>(params, kwargs));
        return s.Run(scan);
      },
      "scan"_a, "params"_a = py::none(),
      "Segments one scan with a new Segmenter of SegmenterParams (or its fields as keyword "
      "arguments: algorithm='sef', ...). For many scans keep a segmenter: it reuses its storage.");
}

}  // namespace navmap::python
