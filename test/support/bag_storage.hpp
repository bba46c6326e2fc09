#pragma once
// What the ROS 2 storage tests share: the fixtures written by test/bags/storage_fixtures.py and
// the messages given to the writers, reading a whole source, comparing messages, damaged
// copies of files and bags, MCAP record offsets and sqlite3 statements.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "mcap_storage.hpp"
#include "message_source.hpp"
#include "navmap/error.hpp"

namespace navmap_test::bag_storage {

namespace fs = std::filesystem;
using navmap::ParseError;
using navmap::io::ReadDiagnostics;
using navmap::io::ReaderOptions;
using navmap::io::bag::BagErrors;
using navmap::io::bag::MessageSource;
using navmap::io::bag::RawMessage;
using navmap::io::bag::Serialization;
using Bytes = std::vector<std::uint8_t>;

inline const fs::path kFixtures = NAVMAP_BAG_FIXTURES_DIR;

struct Expected {
  std::string topic;
  std::int64_t log_time_ns = 0;
  Bytes data;
};

/// The fixture's JSON: a list of {"topic": ..., "log_time": ..., "data": hex}, as the script
/// writes it (no escapes in the strings).
inline std::vector<Expected> ReadExpected(const std::string& name) {
  std::ifstream in(kFixtures / (name + ".json"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto value = [&](std::size_t& pos, const std::string& key) {
    pos = text.find("\"" + key + "\":", pos);
    if (pos == std::string::npos) return std::string();
    pos = text.find_first_not_of(" \n\"", pos + key.size() + 3);
    const std::size_t end = text.find_first_of("\",}\n", pos);
    std::string v = text.substr(pos, end - pos);
    pos = end;
    return v;
  };
  std::vector<Expected> out;
  std::size_t pos = 0;
  for (;;) {
    Expected e;
    e.topic = value(pos, "topic");
    if (pos == std::string::npos) break;
    e.log_time_ns = std::stoll(value(pos, "log_time"));
    const std::string hex = value(pos, "data");
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
      e.data.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    }
    out.push_back(std::move(e));
  }
  return out;
}

struct Read {
  std::vector<Expected> messages;
  std::vector<navmap::io::bag::Topic> topics;
  std::vector<std::string> where;
  ReadDiagnostics diagnostics;
  long records = 0;
  double progress = 0;
};

using Opener = std::function<std::unique_ptr<MessageSource>(const std::string&, BagErrors&)>;

inline Read ReadAll(const std::string& path, const Opener& open, bool strict = false,
             const std::vector<std::string>& only = {}) {
  ReaderOptions options;
  options.strict = strict;
  options.max_kept_messages = 100;
  Read r;
  BagErrors errors(path, options, r.diagnostics);
  auto source = open(path, errors);
  r.topics = source->topics();
  if (!only.empty()) {
    std::vector<bool> wanted;
    for (const auto& t : r.topics) {
      wanted.push_back(std::find(only.begin(), only.end(), t.name) != only.end());
    }
    source->Select(wanted);
  }
  RawMessage m;
  while (source->Next(m)) {
    EXPECT_LT(m.topic, r.topics.size());
    r.messages.push_back(
        {r.topics.at(m.topic).name, m.log_time_ns, Bytes(m.data, m.data + m.size)});
    r.where.push_back(m.where);
  }
  r.records = source->records();
  r.progress = source->progress();
  return r;
}

inline const Opener kBag = navmap::io::bag::OpenRos2Bag;
inline const Opener kSqlite = navmap::io::bag::OpenSqliteStorage;
inline const Opener kMcap = [](const std::string& p, BagErrors& e) {
  return navmap::io::bag::OpenMcapStorage(p, e);
};

inline std::string Describe(const ReadDiagnostics& d) {
  std::string s = "corrupt " + std::to_string(d.corrupt) + (d.truncated ? " truncated" : "");
  for (const auto& m : d.messages) s += "\n  " + m;
  return s;
}

inline void ExpectSame(const std::vector<Expected>& want, const std::vector<Expected>& got) {
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(want[i].topic, got[i].topic) << "message " << i;
    EXPECT_EQ(want[i].log_time_ns, got[i].log_time_ns) << "message " << i;
    EXPECT_EQ(want[i].data, got[i].data) << "message " << i;
  }
}

/// Every message of `got` is one of `want`, in the same order.
inline void ExpectSubsequence(const std::vector<Expected>& want, const std::vector<Expected>& got) {
  std::size_t j = 0;
  for (const Expected& g : got) {
    while (j < want.size() && !(want[j].topic == g.topic && want[j].log_time_ns == g.log_time_ns &&
                                want[j].data == g.data)) {
      ++j;
    }
    ASSERT_LT(j, want.size()) << "a message that was not written, at " << g.log_time_ns;
    ++j;
  }
}

inline Bytes Load(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline std::string Save(const std::string& name, const Bytes& bytes) {
  const fs::path path = fs::path(testing::TempDir()) / ("bag_storage_" + name);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

/// A copy of a fixture bag directory, to damage.
inline fs::path CopyBag(const std::string& name, const std::string& copy) {
  const fs::path dst = fs::path(testing::TempDir()) / ("bag_storage_" + copy);
  fs::remove_all(dst);
  fs::copy(kFixtures / name, dst, fs::copy_options::recursive);
  return dst;
}

inline std::uint64_t U64(const Bytes& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return v;
}
inline void PutU64(Bytes& b, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// The offsets of the top-level Chunk records of an MCAP file.
inline std::vector<std::size_t> Chunks(const Bytes& b) {
  std::vector<std::size_t> out;
  for (std::size_t at = 8; at + 9 <= b.size();) {
    if (b[at] == 0x06) out.push_back(at);
    if (b[at] == 0x0F) break;
    at += 9 + static_cast<std::size_t>(U64(b, at + 1));
  }
  return out;
}

/// Runs `sql` on the sqlite3 database `path` (created when missing).
inline void Exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK)
      << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(db);
}

/// Whether an error message or a note (BagErrors::Note) says `part`.
inline bool HasMessage(const ReadDiagnostics& d, const std::string& part) {
  for (const auto* list : {&d.messages, &d.notes}) {
    for (const auto& m : *list) {
      if (m.find(part) != std::string::npos) return true;
    }
  }
  return false;
}

}  // namespace navmap_test::bag_storage
