#pragma once
// Reading a map file: every field is checked (type, range, consistency) and a failure throws
// ParseError naming the file, the line and the field.

#include <vector>

#include "json_reader.hpp"
#include "map_state.hpp"

namespace navmap::map_detail {

/// The map state of a parsed document (indexes not built; links checked for symmetry).
MapState ReadMap(const json::Reader& root);

/// The polygons listed in the file, to compare with those the links give.
std::vector<std::vector<int>> ReadPolygons(const json::Reader& r, int count);

}  // namespace navmap::map_detail
