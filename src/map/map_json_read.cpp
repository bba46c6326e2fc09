// Reading a map file (map_json_read.hpp): every field is checked (type, range, consistency)
// and a failure throws ParseError naming the file, the line and the field.
#include "map_json_read.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include "json.hpp"
#include "map_json.hpp"
#include "navmap/limits.hpp"
#include "segment_ops.hpp"

namespace navmap::map_detail {

namespace {

Eigen::Vector2d ReadPoint(const json::Reader& r) {
  r.ExpectSize(2);
  return {r.At(0).Number(), r.At(1).Number()};
}

/// A map coordinate [m]: |v| <= limits::kMaxCoordinateM.
template <typename T>
T Coordinate(const json::Reader& r, T v) {
  if (!limits::Within(static_cast<double>(v), limits::kMaxCoordinateM)) {
    r.Fail("beyond the largest map coordinate, " + json::Num(limits::kMaxCoordinateM) + " m");
  }
  return v;
}

Eigen::Vector2d ReadPosition(const json::Reader& r) {
  r.ExpectSize(2);
  return {Coordinate(r.At(0), r.At(0).Number()), Coordinate(r.At(1), r.At(1).Number())};
}

double ReadNonNegative(const json::Reader& r) {
  const double v = r.Number();
  if (v < 0.0) r.Fail("must be >= 0");
  return v;
}

EndpointKind ReadKind(const json::Reader& r, bool corner_allowed) {
  const auto k = KindFromName(r.String());
  if (!k || (!corner_allowed && *k == EndpointKind::kCorner)) {
    r.Fail("invalid endpoint kind \"" + r.String() + "\"");
  }
  return *k;
}

MapParams ReadParams(const json::Reader& r) {
  std::vector<std::string> names;
  ForEachParam([&names](const char* name, double MapParams::*) { names.emplace_back(name); });
  r.OnlyFields(names);
  MapParams p;
  ForEachParam([&](const char* name, double MapParams::*member) {
    p.*member = r.Field(name).Number();
  });
  const std::vector<Violation> violations = p.Validate();
  if (!violations.empty()) {
    const Violation& v = violations.front();
    r.Field(v.field.substr(std::string("MapParams.").size()))
        .Fail(v.rule + " (is " + v.value + ")");
  }
  return p;
}

Line ReadLine(const json::Reader& r) {
  r.ExpectSize(3);
  const double a = r.At(0).Number(), b = r.At(1).Number(), c = r.At(2).Number();
  if (std::abs(a * a + b * b - 1.0) > 1e-12) r.Fail("(a, b) must be a unit normal");
  // Canonical, as the mapper stores lines: one normalisation can leave (a, b) a rounding step
  // off unit length, and the map would not save to the bytes it loads from.
  return Canonical(Line::FromImplicit(a, b, c));
}

LineMoments ReadFit(const json::Reader& r, SegmentState& st) {
  r.OnlyFields({"n", "mean", "sxx", "syy", "sxy", "sigma_m", "end_counts", "contradictions"});
  const long n = r.Field("n").Integer(1, 1L << 52);
  const Eigen::Vector2d mean = ReadPosition(r.Field("mean"));
  const double sxx = ReadNonNegative(r.Field("sxx"));
  const double syy = ReadNonNegative(r.Field("syy"));
  const double sxy = r.Field("sxy").Number();
  if (sxy * sxy > sxx * syy * (1.0 + 1e-9) + 1e-300) {
    r.Field("sxy").Fail("scatter matrix is not positive semi-definite");
  }
  st.range_noise_m = r.Field("sigma_m").Float();
  if (st.range_noise_m < 0.0f) r.Field("sigma_m").Fail("must be >= 0");
  const json::Reader counts = r.Field("end_counts");
  counts.ExpectSize(2);
  st.start_count = static_cast<std::uint16_t>(counts.At(0).Integer(0, kMaxEndCount));
  st.end_count = static_cast<std::uint16_t>(counts.At(1).Integer(0, kMaxEndCount));
  st.contradictions = static_cast<int>(r.Field("contradictions").Integer(0, INT_MAX));
  return LineMoments::FromCentredSums(n, mean, sxx, syy, sxy);
}

/// The geometry fields of a segment; checks that the endpoints lie on the line, in order.
void ReadGeometry(const json::Reader& r, Segment& s) {
  s.start = ReadPosition(r.Field("start"));
  s.end = ReadPosition(r.Field("end"));
  s.line = ReadLine(r.Field("line"));
  for (const Eigen::Vector2d& p : {s.start, s.end}) {
    if (s.line.Distance(p) > 1e-6 * std::max(1.0, p.norm()))
      r.Field("line").Fail("endpoints are not on the line");
  }
  if (AlongLine(s.line).dot(s.end - s.start) <= 0.0) {
    r.Field("end").Fail("start -> end must run along the normal turned +90 deg");
  }
  const json::Reader cov = r.Field("covariance");
  cov.ExpectSize(2);
  for (std::size_t i = 0; i < 2; ++i) {
    const Eigen::Vector2d row = ReadPoint(cov.At(i));
    s.covariance(static_cast<Eigen::Index>(i), 0) = row.x();
    s.covariance(static_cast<Eigen::Index>(i), 1) = row.y();
  }
  if (s.covariance(0, 1) != s.covariance(1, 0)) cov.Fail("must be symmetric");
  s.mean_residual_m = ReadNonNegative(r.Field("mean_residual_m"));
  s.max_residual_m = ReadNonNegative(r.Field("max_residual_m"));
  s.first_beam = s.last_beam = -1;
}

void ReadSegment(const json::Reader& r, int id, int count, MapSegment& ms,
                 SegmentState& st) {
  r.OnlyFields({"id", "start", "end", "line", "num_points", "observations", "mean_residual_m",
                "max_residual_m", "covariance", "start_kind", "end_kind", "start_link", "end_link",
                "seen_start_kind", "seen_end_kind", "fit"});
  if (r.Field("id").Integer(0, INT_MAX) != id)
    r.Field("id").Fail("must equal the index " + std::to_string(id));
  ms.id = id;
  ReadGeometry(r, ms.segment);
  ms.observations = static_cast<int>(r.Field("observations").Integer(1, INT_MAX));
  ms.start_link = static_cast<int>(r.Field("start_link").Integer(-1, count - 1));
  ms.end_link = static_cast<int>(r.Field("end_link").Integer(-1, count - 1));
  if (ms.start_link == id || ms.end_link == id)
    r.Field("end_link").Fail("a segment cannot link to itself");
  st.seen_start = ReadKind(r.Field("seen_start_kind"), false);
  st.seen_end = ReadKind(r.Field("seen_end_kind"), false);
  st.moments = ReadFit(r.Field("fit"), st);
  ms.segment.num_points = static_cast<int>(r.Field("num_points").Integer(0, INT_MAX));
  if (ms.segment.num_points != static_cast<int>(std::min<long>(st.moments.count(), INT_MAX))) {
    r.Field("num_points").Fail("must equal fit.n");
  }
  UpdateKinds(ms, st);
  if (ReadKind(r.Field("start_kind"), true) != ms.start_kind) {
    r.Field("start_kind").Fail("must be \"corner\" when linked, else seen_start_kind");
  }
  if (ReadKind(r.Field("end_kind"), true) != ms.end_kind) {
    r.Field("end_kind").Fail("must be \"corner\" when linked, else seen_end_kind");
  }
}

void ReadPoints(const json::Reader& r, MapState& m) {
  const double cell = m.params.point_cell_m;
  for (std::size_t i = 0; i < r.Size(); ++i) {
    const json::Reader e = r.At(i);
    e.ExpectSize(5);
    const Cell c{static_cast<std::int32_t>(e.At(0).Integer(INT_MIN, INT_MAX)),
                 static_cast<std::int32_t>(e.At(1).Integer(INT_MIN, INT_MAX))};
    PointCell pc{Coordinate(e.At(2), e.At(2).Float()), Coordinate(e.At(3), e.At(3).Float()),
                 static_cast<std::uint32_t>(e.At(4).Integer(1, UINT32_MAX))};
    const double slack = 0.01 * cell;
    if (pc.x < c.x * cell - slack || pc.x > (c.x + 1.0) * cell + slack ||
        pc.y < c.y * cell - slack || pc.y > (c.y + 1.0) * cell + slack) {
      e.Fail("point is not inside its cell");
    }
    if (!m.points.emplace(KeyOf(c), pc).second) e.Fail("duplicate cell");
  }
}

/// A vertex of a visibility polygon: the free end of a beam, so within limits::kMaxRangeM of the
/// pose the scan was taken at (plus the rounding of float coordinates).
std::array<float, 2> ReadVertex(const json::Reader& r, const StoredPolygon& p) {
  r.ExpectSize(2);
  const std::array<float, 2> v{Coordinate(r.At(0), r.At(0).Float()),
                               Coordinate(r.At(1), r.At(1).Float())};
  const double dx = double{v[0]} - p.pose[0], dy = double{v[1]} - p.pose[1];
  const double slack = 1e-6 * (std::abs(double{p.pose[0]}) + std::abs(double{p.pose[1]})) + 1e-3;
  if (std::hypot(dx, dy) > limits::kMaxRangeM + slack) {
    r.Fail("farther from the pose than the largest range, " + json::Num(limits::kMaxRangeM) +
           " m");
  }
  return v;
}

void ReadVisibility(const json::Reader& r, MapState& m) {
  for (std::size_t i = 0; i < r.Size(); ++i) {
    const json::Reader e = r.At(i);
    e.OnlyFields({"pose", "vertices"});
    const json::Reader pose = e.Field("pose"), vs = e.Field("vertices");
    pose.ExpectSize(3);
    StoredPolygon p;
    for (std::size_t k = 0; k < 3; ++k) p.pose[k] = pose.At(k).Float();
    for (std::size_t k = 0; k < 2; ++k) Coordinate(pose.At(k), p.pose[k]);
    if (vs.Size() < 3) vs.Fail("a polygon needs at least 3 vertices");
    p.vertices.reserve(vs.Size());
    for (std::size_t k = 0; k < vs.Size(); ++k) p.vertices.push_back(ReadVertex(vs.At(k), p));
    p.vertices.shrink_to_fit();
    p.lo = p.hi = p.vertices.front();
    for (const auto& v : p.vertices) {
      p.lo = {std::min(p.lo[0], v[0]), std::min(p.lo[1], v[1])};
      p.hi = {std::max(p.hi[0], v[0]), std::max(p.hi[1], v[1])};
    }
    m.polygons.push_back(std::move(p));
  }
}

/// Refuses a map whose spatial index would have more than limits::kMaxGridCells cells (an upper
/// bound: the cells each segment passes, the bounding box of each polygon), before any is built.
void CheckIndexCells(const json::Reader& root, const MapState& m) {
  const double cell = m.params.cell_size_m;
  double cells = 0.0;
  for (const MapSegment& s : m.segments) {
    const Eigen::Vector2d d = (s.segment.end - s.segment.start).cwiseAbs();
    cells += (d.x() + d.y()) / cell + 2.0;
  }
  for (const StoredPolygon& p : m.polygons) {
    const double w = (double{p.hi[0]} - p.lo[0]) / cell, h = (double{p.hi[1]} - p.lo[1]) / cell;
    cells += (w + 2.0) * (h + 2.0);
  }
  if (cells > static_cast<double>(limits::kMaxGridCells)) {
    root.Field("params").Field("cell_size_m")
        .Fail("the segments and visibility polygons would cover about " + json::Num(cells) +
              " cells of this size, more than " + std::to_string(limits::kMaxGridCells));
  }
}

}  // namespace

MapState ReadMap(const json::Reader& root) {
  root.OnlyFields({"format", "version", "params", "segments", "polygons", "points", "visibility"});
  if (root.Field("format").String() != kMapFormat) {
    root.Field("format").Fail(std::string("expected \"") + kMapFormat + "\"");
  }
  const long version = root.Field("version").Integer(0, LONG_MAX / 2);
  if (version != kMapVersion) {
    root.Field("version").Fail("unsupported version " + std::to_string(version) + " (expected " +
                               std::to_string(kMapVersion) + ")");
  }
  MapState m;
  m.params = ReadParams(root.Field("params"));
  const json::Reader segs = root.Field("segments");
  const int count = static_cast<int>(std::min<std::size_t>(segs.Size(), INT_MAX));
  m.segments.resize(static_cast<std::size_t>(count));
  m.states.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    ReadSegment(segs.At(ui), i, count, m.segments[ui], m.states[ui]);
  }
  for (int i = 0; i < count; ++i) {
    const MapSegment& s = m.segments[static_cast<std::size_t>(i)];
    if (s.end_link >= 0 && m.segments[static_cast<std::size_t>(s.end_link)].start_link != i) {
      segs.At(static_cast<std::size_t>(i))
          .Field("end_link")
          .Fail("the linked segment's start_link does not point back");
    }
    if (s.start_link >= 0 && m.segments[static_cast<std::size_t>(s.start_link)].end_link != i) {
      segs.At(static_cast<std::size_t>(i))
          .Field("start_link")
          .Fail("the linked segment's end_link does not point back");
    }
  }
  ReadPoints(root.Field("points"), m);
  ReadVisibility(root.Field("visibility"), m);
  CheckIndexCells(root, m);
  return m;
}

std::vector<std::vector<int>> ReadPolygons(const json::Reader& r, int count) {
  std::vector<std::vector<int>> out(r.Size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const json::Reader chain = r.At(i);
    for (std::size_t k = 0; k < chain.Size(); ++k) {
      out[i].push_back(static_cast<int>(chain.At(k).Integer(0, count - 1)));
    }
  }
  return out;
}

}  // namespace navmap::map_detail
