// Writing the map file (map_json.hpp): shortest round-trip numbers, fixed field order.
#include "map_json.hpp"

#include <algorithm>
#include <cstdint>
#include <utility>

#include "json.hpp"
#include "segment_ops.hpp"

namespace navmap::map_detail {

namespace {

template <typename T>
std::string Pair(T x, T y) {
  return "[" + json::Num(x) + ", " + json::Num(y) + "]";
}

std::string SegmentJson(const MapSegment& ms, const SegmentState& st) {
  const Segment& s = ms.segment;
  const LineMoments& m = st.moments;
  const auto& c = s.covariance;
  std::string o =
      "{\"id\": " + std::to_string(ms.id) + ", \"start\": " + Pair(s.start.x(), s.start.y()) +
      ", \"end\": " + Pair(s.end.x(), s.end.y()) + ", \"line\": [" + json::Num(s.line.a()) + ", " +
      json::Num(s.line.b()) + ", " + json::Num(s.line.c()) + "]";
  o += ", \"num_points\": " + std::to_string(s.num_points) +
       ", \"observations\": " + std::to_string(ms.observations) +
       ", \"mean_residual_m\": " + json::Num(s.mean_residual_m) +
       ", \"max_residual_m\": " + json::Num(s.max_residual_m) + ", \"covariance\": [" +
       Pair(c(0, 0), c(0, 1)) + ", " + Pair(c(1, 0), c(1, 1)) + "]";
  o += std::string(", \"start_kind\": \"") + KindName(ms.start_kind) + "\", \"end_kind\": \"" +
       KindName(ms.end_kind) + "\", \"start_link\": " + std::to_string(ms.start_link) +
       ", \"end_link\": " + std::to_string(ms.end_link) + ", \"seen_start_kind\": \"" +
       KindName(st.seen_start) + "\", \"seen_end_kind\": \"" + KindName(st.seen_end) + "\"";
  o += ", \"fit\": {\"n\": " + std::to_string(m.count()) +
       ", \"mean\": " + Pair(m.centroid().x(), m.centroid().y()) +
       ", \"sxx\": " + json::Num(m.sxx()) + ", \"syy\": " + json::Num(m.syy()) +
       ", \"sxy\": " + json::Num(m.sxy()) + ", \"sigma_m\": " + json::Num(st.range_noise_m) +
       ", \"end_counts\": [" + std::to_string(st.start_count) + ", " +
       std::to_string(st.end_count) +
       "], \"contradictions\": " + std::to_string(st.contradictions) + "}}";
  return o;
}

template <typename List, typename F>
void AppendList(std::string& out, const char* name, const List& list, F&& item, bool last) {
  out += std::string("  \"") + name + "\": [";
  for (std::size_t i = 0; i < list.size(); ++i) out += (i ? ",\n    " : "\n    ") + item(list[i]);
  out += list.empty() ? "]" : "\n  ]";
  out += last ? "\n" : ",\n";
}

}  // namespace

const char* KindName(EndpointKind k) {
  switch (k) {
    case EndpointKind::kCorner:
      return "corner";
    case EndpointKind::kOcclusion:
      return "occlusion";
    case EndpointKind::kRangeEnd:
      return "range_end";
    case EndpointKind::kEdge:
      return "edge";
    default:
      return "unknown";
  }
}

std::optional<EndpointKind> KindFromName(const std::string& s) {
  for (const EndpointKind k :
       {EndpointKind::kUnknown, EndpointKind::kCorner, EndpointKind::kOcclusion,
        EndpointKind::kRangeEnd, EndpointKind::kEdge}) {
    if (s == KindName(k)) return k;
  }
  return std::nullopt;
}

std::string ToJson(const MapState& m, const std::vector<std::vector<int>>& polygons) {
  std::string o = std::string("{\n  \"format\": \"") + kMapFormat +
                  "\",\n  \"version\": " + std::to_string(kMapVersion) + ",\n  \"params\": {";
  const char* sep = "";
  ForEachParam([&](const char* name, double MapParams::*member) {
    o += std::string(sep) + "\"" + name + "\": " + json::Num(m.params.*member);
    sep = ", ";
  });
  o += "},\n";
  std::vector<std::size_t> order(m.segments.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  AppendList(
      o, "segments", order, [&](std::size_t i) { return SegmentJson(m.segments[i], m.states[i]); },
      false);
  AppendList(
      o, "polygons", polygons,
      [](const std::vector<int>& chain) {
        std::string s = "[";
        for (std::size_t i = 0; i < chain.size(); ++i)
          s += (i ? ", " : "") + std::to_string(chain[i]);
        return s + "]";
      },
      false);
  std::vector<std::pair<std::uint64_t, PointCell>> cells(m.points.begin(), m.points.end());
  std::sort(cells.begin(), cells.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  AppendList(
      o, "points", cells,
      [](const std::pair<std::uint64_t, PointCell>& kv) {
        const Cell c = CellOfKey(kv.first);
        return "[" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", " +
               json::Num(kv.second.x) + ", " + json::Num(kv.second.y) + ", " +
               std::to_string(kv.second.count) + "]";
      },
      false);
  AppendList(
      o, "visibility", m.polygons,
      [](const StoredPolygon& p) {
        std::string s = "{\"pose\": [" + json::Num(p.pose[0]) + ", " + json::Num(p.pose[1]) + ", " +
                        json::Num(p.pose[2]) + "], \"vertices\": [";
        for (std::size_t i = 0; i < p.vertices.size(); ++i) {
          s += (i ? ", " : "") + Pair(p.vertices[i][0], p.vertices[i][1]);
        }
        return s + "]}";
      },
      true);
  return o + "}\n";
}

}  // namespace navmap::map_detail
