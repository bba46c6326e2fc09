#pragma once
// The map <-> JSON conversion (format documented in include/navmap/map/map_io.hpp). Writing is
// exact (shortest round-trip numbers); reading (map_json_read.hpp) checks every field and names
// it in the error.

#include <optional>
#include <string>
#include <vector>

#include "map_state.hpp"

namespace navmap::map_detail {

inline constexpr const char* kMapFormat = "navmap-map";
inline constexpr long kMapVersion = 1;

/// The file's name of an endpoint kind ("corner", "occlusion", "range_end", "edge", "unknown").
const char* KindName(EndpointKind k);
/// The kind of a name KindName gives, or nothing.
std::optional<EndpointKind> KindFromName(const std::string& s);

/// Calls f(name, member) for every MapParams field, in the order of the table (and the file).
template <typename F>
void ForEachParam(F&& f) {
  params::ForEachField<MapParams>([&f](const auto& field) { f(field.name, field.member); });
}

/// The map file's text: `m` and the polygons its links give.
std::string ToJson(const MapState& m, const std::vector<std::vector<int>>& polygons);

}  // namespace navmap::map_detail
