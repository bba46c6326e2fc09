#pragma once
/// @file
/// What the MCAP reader knows of a file's channels, from its summary or a first pass: the
/// Schema, Channel, Statistics and ChunkIndex records (https://mcap.dev/spec), parsed with
/// every field checked (a record that does not parse is refused whole).

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "mcap_fields.hpp"

namespace navmap::io::bag::mcap {

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema = 0;
  std::string topic;
  std::string encoding;
};

/// What the summary or the first pass knows of the file.
struct Catalogue {
  std::map<std::uint16_t, std::string> schemas;  ///< id -> name
  std::vector<Channel> channels;                 ///< in the order first seen
  std::map<std::uint16_t, std::uint64_t> counts; ///< Statistics: messages per channel
  std::int64_t stated_channels = -1;             ///< Statistics: the channel count
  /// ChunkIndex: chunk record offset -> the channels it holds.
  std::map<std::uint64_t, std::vector<std::uint16_t>> chunks;

  /// Each returns false when the record does not parse.
  bool AddSchema(Fields f) {
    const std::uint16_t id = f.U16();
    std::string name = f.String();
    if (!f.ok() || id == 0) return false;
    schemas.emplace(id, std::move(name));
    return true;
  }
  bool AddChannel(Fields f) {
    Channel c;
    c.id = f.U16();
    c.schema = f.U16();
    c.topic = f.String();
    c.encoding = f.String();
    if (!f.ok()) return false;
    const bool known = std::any_of(channels.begin(), channels.end(),
                                   [&](const Channel& k) { return k.id == c.id; });
    if (!known) channels.push_back(std::move(c));
    return true;
  }
  bool AddStatistics(Fields f) {
    f.Take(8 + 2);
    stated_channels = f.U32();
    f.Take(4 + 4 + 4 + 8 + 8);
    const std::uint32_t bytes = f.U32();
    if (!f.ok() || bytes % 10 != 0 || bytes > f.left()) return false;
    for (std::uint32_t i = 0; i < bytes / 10; ++i) {
      const std::uint16_t id = f.U16();
      counts[id] = f.U64();
    }
    return f.ok();
  }
  bool AddChunkIndex(Fields f) {
    f.Take(16);
    const std::uint64_t offset = f.U64();
    f.Take(8);
    const std::uint32_t bytes = f.U32();
    if (!f.ok() || bytes % 10 != 0 || bytes > f.left()) return false;
    std::vector<std::uint16_t>& ids = chunks[offset];
    for (std::uint32_t i = 0; i < bytes / 10; ++i) {
      ids.push_back(f.U16());
      f.Take(8);
    }
    return f.ok();
  }
};

}  // namespace navmap::io::bag::mcap
