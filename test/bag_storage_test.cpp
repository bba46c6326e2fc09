// ROS 2 storage readers (sqlite3, MCAP) and ROS 2 bag directories, on bags written by the
// third-party writers (test/bags/storage_fixtures.py: rosbags and Foxglove's mcap), compared
// message by message with what was given to the writers; and on copies of them truncated,
// with flipped bytes, lying sizes and broken metadata.

#include <bzlib.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <lz4frame.h>
#include <sqlite3.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "decompress.hpp"
#include "mcap_storage.hpp"
#include "message_source.hpp"
#include "navmap/error.hpp"

namespace {

namespace fs = std::filesystem;
using navmap::ParseError;
using navmap::io::ReadDiagnostics;
using navmap::io::ReaderOptions;
using navmap::io::bag::BagErrors;
using navmap::io::bag::MessageSource;
using navmap::io::bag::RawMessage;
using navmap::io::bag::Serialization;
using Bytes = std::vector<std::uint8_t>;

const fs::path kFixtures = NAVMAP_BAG_FIXTURES_DIR;

struct Expected {
  std::string topic;
  std::int64_t log_time_ns = 0;
  Bytes data;
};

/// The fixture's JSON: a list of {"topic": ..., "log_time": ..., "data": hex}, as the script
/// writes it (no escapes in the strings).
std::vector<Expected> ReadExpected(const std::string& name) {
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

Read ReadAll(const std::string& path, const Opener& open, bool strict = false,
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

const Opener kBag = navmap::io::bag::OpenRos2Bag;
const Opener kSqlite = navmap::io::bag::OpenSqliteStorage;
const Opener kMcap = [](const std::string& p, BagErrors& e) {
  return navmap::io::bag::OpenMcapStorage(p, e);
};

std::string Describe(const ReadDiagnostics& d) {
  std::string s = "corrupt " + std::to_string(d.corrupt) + (d.truncated ? " truncated" : "");
  for (const auto& m : d.messages) s += "\n  " + m;
  return s;
}

void ExpectSame(const std::vector<Expected>& want, const std::vector<Expected>& got) {
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(want[i].topic, got[i].topic) << "message " << i;
    EXPECT_EQ(want[i].log_time_ns, got[i].log_time_ns) << "message " << i;
    EXPECT_EQ(want[i].data, got[i].data) << "message " << i;
  }
}

/// Every message of `got` is one of `want`, in the same order.
void ExpectSubsequence(const std::vector<Expected>& want, const std::vector<Expected>& got) {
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

Bytes Load(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string Save(const std::string& name, const Bytes& bytes) {
  const fs::path path = fs::path(testing::TempDir()) / ("bag_storage_" + name);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

/// A copy of a fixture bag directory, to damage.
fs::path CopyBag(const std::string& name, const std::string& copy) {
  const fs::path dst = fs::path(testing::TempDir()) / ("bag_storage_" + copy);
  fs::remove_all(dst);
  fs::copy(kFixtures / name, dst, fs::copy_options::recursive);
  return dst;
}

std::uint64_t U64(const Bytes& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return v;
}
void PutU64(Bytes& b, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// The offsets of the top-level Chunk records of an MCAP file.
std::vector<std::size_t> Chunks(const Bytes& b) {
  std::vector<std::size_t> out;
  for (std::size_t at = 8; at + 9 <= b.size();) {
    if (b[at] == 0x06) out.push_back(at);
    if (b[at] == 0x0F) break;
    at += 9 + static_cast<std::size_t>(U64(b, at + 1));
  }
  return out;
}

/// Runs `sql` on the sqlite3 database `path` (created when missing).
void Exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK)
      << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(db);
}

/// Whether an error message or a note (BagErrors::Note) says `part`.
bool HasMessage(const ReadDiagnostics& d, const std::string& part) {
  for (const auto* list : {&d.messages, &d.notes}) {
    for (const auto& m : *list) {
      if (m.find(part) != std::string::npos) return true;
    }
  }
  return false;
}

// --- good bags: every writer, every storage ---------------------------------------------

struct Case {
  const char* name;      ///< the JSON's name
  const char* path;      ///< under the fixtures
  bool counts_stated;    ///< the metadata or summary gives message counts
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.path; }

class GoodBag : public testing::TestWithParam<Case> {};

TEST_P(GoodBag, ReadsEveryMessageInStorageOrder) {
  const Case c = GetParam();
  const std::vector<Expected> want = ReadExpected(c.name);
  ASSERT_EQ(want.size(), 60u);
  const Read r = ReadAll((kFixtures / c.path).string(), kBag);
  EXPECT_EQ(r.diagnostics.corrupt, 0) << Describe(r.diagnostics);
  EXPECT_FALSE(r.diagnostics.truncated);
  ExpectSame(want, r.messages);
  ASSERT_EQ(r.topics.size(), 3u);
  for (const auto& t : r.topics) {
    EXPECT_EQ(t.serialization, Serialization::kCdr);
    EXPECT_EQ(t.type, t.name == "/chatter" ? "std_msgs/msg/String" : "sensor_msgs/msg/LaserScan");
    EXPECT_EQ(t.message_count, c.counts_stated ? 20 : -1) << t.name;
  }
  EXPECT_GE(r.records, 60);
  EXPECT_DOUBLE_EQ(r.progress, 1.0);
}

INSTANTIATE_TEST_SUITE_P(
    Writers, GoodBag,
    testing::Values(Case{"sqlite3", "sqlite3", true}, Case{"mcap_plain", "mcap_plain", true},
                    Case{"mcap_zstd", "mcap_zstd", true},
                    Case{"message_zstd", "message_zstd", true}, Case{"lz4", "lz4.mcap", true},
                    Case{"zstd_small", "zstd_small.mcap", true}, Case{"split", "split", true},
                    Case{"unchunked", "unchunked.mcap", false},
                    Case{"other_encodings", "other_encodings.mcap", true},
                    Case{"sqlite3", "sqlite3/sqlite3.db3", false},
                    Case{"mcap_zstd", "mcap_zstd/mcap_zstd.mcap", true}),
    [](const testing::TestParamInfo<Case>& param) {
      std::string n = param.param.path;
      for (char& ch : n) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
      return n;
    });

TEST(BagStorage, StorageReadersDirectly) {
  const std::vector<Expected> want = ReadExpected("sqlite3");
  const Read sqlite = ReadAll((kFixtures / "sqlite3/sqlite3.db3").string(), kSqlite);
  ExpectSame(want, sqlite.messages);
  EXPECT_EQ(sqlite.where.front().rfind("row ", 0), 0u) << sqlite.where.front();
  const Read mcap = ReadAll((kFixtures / "lz4.mcap").string(), kMcap);
  ExpectSame(want, mcap.messages);
  EXPECT_NE(mcap.where.front().find("chunk at offset"), std::string::npos) << mcap.where.front();
}

TEST(BagStorage, McapChannelsOfOtherEncodingsAreNotedAndLeftOut) {
  const Read r = ReadAll((kFixtures / "other_encodings.mcap").string(), kMcap);
  EXPECT_EQ(r.topics.size(), 3u);
  EXPECT_EQ(r.diagnostics.corrupt, 0);
  EXPECT_TRUE(HasMessage(r.diagnostics, "(/json): message encoding \"json\" not read"))
      << Describe(r.diagnostics);
  EXPECT_TRUE(HasMessage(r.diagnostics, "(/protobuf): message encoding \"protobuf\" not read"))
      << Describe(r.diagnostics);
  // Every record was read, the 120 messages left out included.
  EXPECT_GE(r.records, 180);
}

TEST(BagStorage, McapWithoutChunksOrChannelsInTheSummaryReadsTwice) {
  const Read r = ReadAll((kFixtures / "unchunked.mcap").string(), kMcap);
  EXPECT_TRUE(HasMessage(r.diagnostics, "first pass")) << Describe(r.diagnostics);
  EXPECT_EQ(r.where.front().rfind("offset ", 0), 0u) << r.where.front();
  ExpectSame(ReadExpected("unchunked"), r.messages);
}

TEST(BagStorage, SelectReturnsOnlyTheWantedTopics) {
  for (const char* path :
       {"sqlite3", "mcap_zstd", "zstd_small.mcap", "split", "unchunked.mcap", "lz4.mcap"}) {
    std::vector<Expected> want;
    for (const Expected& e : ReadExpected("sqlite3")) {
      if (e.topic == "/scan") want.push_back(e);
    }
    const Read r = ReadAll((kFixtures / path).string(), kBag, false, {"/scan"});
    SCOPED_TRACE(path);
    ExpectSame(want, r.messages);
  }
}

TEST(BagStorage, MessageCompressionIsUndone) {
  // The storage holds zstd frames; the bag gives the CDR bytes.
  const Read stored = ReadAll((kFixtures / "message_zstd/message_zstd.db3").string(), kSqlite);
  const std::vector<Expected> want = ReadExpected("message_zstd");
  ASSERT_EQ(stored.messages.size(), want.size());
  EXPECT_NE(stored.messages[0].data, want[0].data);
  ExpectSame(want, ReadAll((kFixtures / "message_zstd").string(), kBag).messages);
}

// --- MCAP damage --------------------------------------------------------------------------

TEST(BagStorage, McapTruncatedAnywhereKeepsTheMessagesBefore) {
  const std::vector<Expected> want = ReadExpected("zstd_small");
  const Bytes file = Load(kFixtures / "zstd_small.mcap");
  const std::vector<std::size_t> chunks = Chunks(file);
  ASSERT_GT(chunks.size(), 5u);
  for (std::size_t cut = 8; cut < file.size(); cut += 97) {
    const std::string path =
        Save("cut.mcap", Bytes(file.begin(), file.begin() + static_cast<long>(cut)));
    const Read r = ReadAll(path, kMcap);
    SCOPED_TRACE("cut at " + std::to_string(cut));
    ExpectSubsequence(want, r.messages);
    EXPECT_TRUE(r.diagnostics.truncated) << Describe(r.diagnostics);
    // Every chunk that ends before the cut is read whole.
    std::size_t whole = 0;
    for (std::size_t k = 0; k + 1 < chunks.size(); ++k) {
      if (chunks[k + 1] <= cut) whole = k + 1;
    }
    if (whole > 0) {
      EXPECT_GE(r.messages.size(), whole) << Describe(r.diagnostics);
    }
    EXPECT_THROW(ReadAll(path, kMcap, true), ParseError);
  }
}

TEST(BagStorage, McapBadChunkIsSkippedAndTheOthersKept) {
  const std::vector<Expected> want = ReadExpected("zstd_small");
  const Bytes file = Load(kFixtures / "zstd_small.mcap");
  const std::vector<std::size_t> chunks = Chunks(file);
  const std::size_t victim = chunks[2];
  const Read whole = ReadAll((kFixtures / "zstd_small.mcap").string(), kMcap);
  // The messages of the victim chunk: those whose where names it.
  std::vector<Expected> rest;
  for (std::size_t i = 0; i < whole.messages.size(); ++i) {
    const std::string in_victim = "chunk at offset " + std::to_string(victim) + ",";
    if (whole.where[i].find(in_victim) == std::string::npos) rest.push_back(whole.messages[i]);
  }
  ASSERT_LT(rest.size(), want.size());
  const std::size_t body = victim + 9;
  struct Damage {
    const char* what;
    const char* message;
    std::function<void(Bytes&)> apply;
  };
  const std::vector<Damage> damages = {
      {"wrong CRC", "CRC mismatch", [&](Bytes& b) { b[body + 24] ^= 0x5a; }},
      {"flipped data", "chunk at offset", [&](Bytes& b) { b[body + 40 + 4 + 20] ^= 0xff; }},
      {"uncompressed size lies (huge)", "over the limit",
       [&](Bytes& b) { PutU64(b, body + 16, std::uint64_t{1} << 40); }},
      {"uncompressed size lies (+1)", "zstd",
       [&](Bytes& b) { PutU64(b, body + 16, U64(b, body + 16) + 1); }},
      {"compressed size lies", "compressed size",
       [&](Bytes& b) { PutU64(b, body + 28 + 4 + 4, U64(b, body + 28 + 4 + 4) + 1000); }},
      {"record length lies", "record of",
       [&](Bytes& b) { PutU64(b, victim + 1, std::uint64_t{1} << 50); }},
  };
  for (const Damage& d : damages) {
    SCOPED_TRACE(d.what);
    Bytes bad = file;
    d.apply(bad);
    const std::string path = Save("bad_chunk.mcap", bad);
    const Read r = ReadAll(path, kMcap);
    EXPECT_EQ(r.diagnostics.corrupt, 1) << Describe(r.diagnostics);
    EXPECT_TRUE(HasMessage(r.diagnostics, d.message)) << Describe(r.diagnostics);
    EXPECT_TRUE(HasMessage(r.diagnostics, path + ": ")) << Describe(r.diagnostics);
    ExpectSame(rest, r.messages);
    try {
      ReadAll(path, kMcap, true);
      ADD_FAILURE() << "strict did not throw";
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("offset " + std::to_string(victim)), std::string::npos)
          << e.what();
    }
  }
}

TEST(BagStorage, McapDamagedSummaryFallsBackToAFirstPass) {
  const std::vector<Expected> want = ReadExpected("lz4");
  Bytes file = Load(kFixtures / "lz4.mcap");
  const std::size_t footer = file.size() - 8 - 29;
  const auto summary = static_cast<std::size_t>(U64(file, footer + 9));
  ASSERT_GT(summary, 8u);
  file[summary + 12] ^= 0x40;  // inside the first summary record, covered by the summary CRC
  const std::string path = Save("bad_summary.mcap", file);
  const Read r = ReadAll(path, kMcap);
  EXPECT_EQ(r.diagnostics.corrupt, 1) << Describe(r.diagnostics);
  EXPECT_TRUE(HasMessage(r.diagnostics, "summary")) << Describe(r.diagnostics);
  ExpectSame(want, r.messages);
  ASSERT_EQ(r.topics.size(), 3u);
  EXPECT_EQ(r.topics[1].type, "sensor_msgs/msg/LaserScan");
}

TEST(BagStorage, McapNotMcapIsAParseError) {
  const std::string path = Save("not.mcap", Bytes(100, 0x42));
  try {
    ReadAll(path, kMcap);
    ADD_FAILURE() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("not an MCAP file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadAll(Save("empty.mcap", {}), kMcap), ParseError);
}

TEST(BagStorage, McapRandomDamageNeverBreaksTheReader) {
  const unsigned seed = 20261223;
  std::mt19937 rng(seed);
  for (const char* name : {"lz4.mcap", "zstd_small.mcap", "mcap_plain/mcap_plain.mcap"}) {
    const Bytes file = Load(kFixtures / name);
    for (int round = 0; round < 150; ++round) {
      Bytes bad = file;
      const int flips = 1 + static_cast<int>(rng() % 8);
      for (int k = 0; k < flips; ++k) {
        bad[8 + rng() % (bad.size() - 8)] = static_cast<std::uint8_t>(rng());
      }
      const std::string path = Save("random.mcap", bad);
      SCOPED_TRACE(std::string(name) + " seed " + std::to_string(seed) + " round " +
                   std::to_string(round));
      const Read r = ReadAll(path, kMcap);
      EXPECT_LE(r.messages.size(), 60u);
      EXPECT_GE(r.progress, 0.0);
    }
  }
}

// --- sqlite3 damage -----------------------------------------------------------------------

TEST(BagStorage, SqliteThatIsNoRosbag2IsAParseError) {
  const std::string garbage = Save("garbage.db3", Bytes(8192, 0x17));
  try {
    ReadAll(garbage, kSqlite);
    ADD_FAILURE() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
  }
  const std::string other = (fs::path(testing::TempDir()) / "bag_storage_other.db3").string();
  fs::remove(other);
  Exec(other, "CREATE TABLE things(id INTEGER PRIMARY KEY, name TEXT)");
  try {
    ReadAll(other, kSqlite);
    ADD_FAILURE() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("not a rosbag2 sqlite3 database"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ReadAll((fs::path(testing::TempDir()) / "no_such.db3").string(), kSqlite),
               ParseError);
}

TEST(BagStorage, SqliteBadRowsAreCorruptAndSkipped) {
  std::vector<Expected> want = ReadExpected("sqlite3");
  const std::string path = Save("bad_rows.db3", Load(kFixtures / "sqlite3/sqlite3.db3"));
  Exec(path, "UPDATE messages SET topic_id = 99 WHERE id = 5; "
             "UPDATE messages SET timestamp = -1 WHERE id = 9");
  want.erase(want.begin() + 8);
  want.erase(want.begin() + 4);
  const Read r = ReadAll(path, kSqlite);
  EXPECT_EQ(r.diagnostics.corrupt, 2) << Describe(r.diagnostics);
  EXPECT_TRUE(HasMessage(r.diagnostics, path + ": row 5: message of unknown topic id 99"))
      << Describe(r.diagnostics);
  EXPECT_TRUE(HasMessage(r.diagnostics, "row 9: negative timestamp")) << Describe(r.diagnostics);
  ExpectSame(want, r.messages);
  try {
    ReadAll(path, kSqlite, true);
    ADD_FAILURE() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": row 9"), std::string::npos) << e.what();
  }
}

TEST(BagStorage, SqliteDamagedOrTruncatedNeverBreaksTheReader) {
  const std::vector<Expected> want = ReadExpected("sqlite3");
  const Bytes file = Load(kFixtures / "sqlite3/sqlite3.db3");
  const unsigned seed = 7;
  std::mt19937 rng(seed);
  for (int round = 0; round < 60; ++round) {
    Bytes bad = file;
    if (round % 3 == 0) {
      bad.resize(4096 * static_cast<std::size_t>(1 + rng() % (file.size() / 4096)) - rng() % 100);
    } else {
      const std::size_t page = 4096 * (1 + rng() % (file.size() / 4096 - 1));
      for (int k = 0; k < 16; ++k) bad[page + rng() % 4096] = static_cast<std::uint8_t>(rng());
    }
    const std::string path = Save("damaged.db3", bad);
    SCOPED_TRACE("seed " + std::to_string(seed) + " round " + std::to_string(round));
    try {
      const Read r = ReadAll(path, kSqlite);
      EXPECT_LE(r.messages.size(), want.size());
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

// --- bag directories and metadata.yaml ----------------------------------------------------

TEST(BagStorage, BrokenOrMissingMetadataReadsTheLoneStorageFile) {
  const std::vector<Expected> want = ReadExpected("sqlite3");
  const std::vector<std::pair<std::string, std::string>> yamls = {
      {"garbage", "rosbag2_bagfile_information: [\n  {: :: - ]]] }\n"},
      {"deep", std::string(200000, '[') + std::string(200000, ']')},
      {"deep block", std::string(5000, '-') + " x\n"},
      {"huge", std::string(3u << 20, '#')},
      {"binary", std::string("\0\1\2\3", 4)},
      {"wrong type", "rosbag2_bagfile_information:\n  version: [1, 2]\n"},
      {"no files", "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: sqlite3\n"},
  };
  for (const auto& [what, text] : yamls) {
    SCOPED_TRACE(what);
    const fs::path dir = CopyBag("sqlite3", "broken_yaml");
    std::ofstream(dir / "metadata.yaml", std::ios::binary) << text;
    const Read r = ReadAll(dir.string(), kBag, true);
    ExpectSame(want, r.messages);
    EXPECT_TRUE(HasMessage(r.diagnostics, "metadata.yaml")) << Describe(r.diagnostics);
    EXPECT_EQ(r.diagnostics.corrupt, 0);
  }
  const fs::path dir = CopyBag("mcap_zstd", "no_yaml");
  fs::remove(dir / "metadata.yaml");
  ExpectSame(ReadExpected("mcap_zstd"), ReadAll(dir.string(), kBag).messages);
  // Two storage files and no metadata: no order to read them in.
  const fs::path two = CopyBag("split", "split_no_yaml");
  fs::remove(two / "metadata.yaml");
  EXPECT_THROW(ReadAll(two.string(), kBag), ParseError);
}

TEST(BagStorage, MetadataOfEveryVersionReads) {
  // metadata.yaml as rosbag2 writes it: version 4 (foxy: offered_qos_profiles a YAML string,
  // no files list), 5 (files), 6-7 (custom_data, type_description_hash); and a path with the
  // bag's folder in front, as older writers put it.
  const std::vector<Expected> want = ReadExpected("sqlite3");
  auto topic = [](const char* name, const char* type, int version) {
    std::string t = std::string("    - topic_metadata:\n        name: ") + name +
                    "\n        type: " + type +
                    "\n        serialization_format: cdr\n        offered_qos_profiles: \"" +
                    "- history: 3\\n  depth: 0\\n  reliability: 1\\n  durability: 2\\n\"\n";
    if (version >= 7) t += "        type_description_hash: RIHS01_00\n";
    return t + "      message_count: 20\n";
  };
  for (int version = 4; version <= 7; ++version) {
    for (const char* listed : {"sqlite3.db3", "old_name/sqlite3.db3"}) {
      SCOPED_TRACE("version " + std::to_string(version) + ", " + listed);
      std::string yaml = "rosbag2_bagfile_information:\n  version: " + std::to_string(version) +
                         "\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - " +
                         listed + "\n  duration:\n    nanoseconds: 295000000\n  starting_time:\n"
                         "    nanoseconds_since_epoch: 1700000000000000000\n  message_count: 60\n"
                         "  topics_with_message_count:\n";
      yaml += topic("/chatter", "std_msgs/msg/String", version);
      yaml += topic("/scan", "sensor_msgs/msg/LaserScan", version);
      yaml += topic("/scan_rear", "sensor_msgs/msg/LaserScan", version);
      yaml += "  compression_format: \"\"\n  compression_mode: \"\"\n";
      if (version >= 5) {
        yaml += std::string("  files:\n    - path: ") + listed +
                "\n      starting_time:\n        nanoseconds_since_epoch: 1700000000000000000\n"
                "      duration:\n        nanoseconds: 295000000\n      message_count: 60\n";
      }
      if (version >= 6) yaml += "  custom_data: ~\n";
      const fs::path dir = CopyBag("sqlite3", "versions");
      std::ofstream(dir / "metadata.yaml") << yaml;
      const Read r = ReadAll(dir.string(), kBag, true);
      EXPECT_TRUE(r.diagnostics.messages.empty()) << Describe(r.diagnostics);
      ExpectSame(want, r.messages);
      for (const auto& t : r.topics) EXPECT_EQ(t.message_count, 20) << t.name;
    }
  }
}

TEST(BagStorage, ListedFilesOutsideTheBagOrNotRegularAreNotRead) {
  const fs::path dir = CopyBag("sqlite3", "outside");
  const fs::path fifo = dir / "fifo.db3";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::ifstream in(dir / "metadata.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const std::string from = "relative_file_paths:\n  - sqlite3.db3";
  ASSERT_NE(text.find(from), std::string::npos) << text;
  text.replace(text.find(from), from.size(),
               "relative_file_paths: [fifo.db3, ../../sqlite3/sqlite3.db3, /etc/passwd]");
  std::ofstream(dir / "metadata.yaml") << text;
  // The FIFO is skipped (not waited on), the second is read from the bag's folder by its name,
  // /etc/passwd is looked for as the bag's "passwd".
  const Read r = ReadAll(dir.string(), kBag);
  EXPECT_EQ(r.diagnostics.corrupt, 2) << Describe(r.diagnostics);
  ExpectSame(ReadExpected("sqlite3"), r.messages);
  EXPECT_THROW(ReadAll(fifo.string(), kBag), ParseError);
}

TEST(BagStorage, FileCompressionIsRefusedByName) {
  const fs::path dir = CopyBag("sqlite3", "file_compressed");
  std::ifstream in(dir / "metadata.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "compression_mode: ''";
  ASSERT_NE(text.find(from), std::string::npos) << text;
  text.replace(text.find(from), from.size(), "compression_mode: FILE");
  std::ofstream(dir / "metadata.yaml") << text;
  try {
    ReadAll(dir.string(), kBag);
    ADD_FAILURE() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("compression_mode \"file\""), std::string::npos)
        << e.what();
  }
}

TEST(BagStorage, SplitBagWithAMissingFileKeepsTheOther) {
  const std::vector<Expected> all = ReadExpected("split");
  const fs::path dir = CopyBag("split", "split_missing");
  fs::remove(dir / "split_0.db3");
  const Read r = ReadAll(dir.string(), kBag);
  EXPECT_EQ(r.diagnostics.corrupt, 1) << Describe(r.diagnostics);
  ExpectSame(std::vector<Expected>(all.begin() + 30, all.end()), r.messages);
  EXPECT_TRUE(HasMessage(r.diagnostics, "storage file split_0.db3")) << Describe(r.diagnostics);
  const Read both = ReadAll((kFixtures / "split").string(), kBag);
  EXPECT_EQ(both.where.front().rfind("split_0.db3: row ", 0), 0u) << both.where.front();
  EXPECT_EQ(both.where.back().rfind("split_1.db3: row ", 0), 0u) << both.where.back();
  EXPECT_THROW(ReadAll(dir.string(), kBag, true), ParseError);
}

TEST(BagStorage, NotABagIsAParseError) {
  EXPECT_THROW(ReadAll(Save("plain.txt", Bytes(64, 'a')), kBag), ParseError);
  try {
    ReadAll(Save("whole.db3.zstd", Bytes(64, 'a')), kBag);
    ADD_FAILURE() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("compression_mode FILE"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadAll((fs::path(testing::TempDir()) / "no_such_bag").string(), kBag), ParseError);
  const fs::path empty = fs::path(testing::TempDir()) / "bag_storage_empty_dir";
  fs::create_directories(empty);
  EXPECT_THROW(ReadAll(empty.string(), kBag), ParseError);
}

// --- decompression bounds -----------------------------------------------------------------

TEST(BagStorage, DecompressionHoldsToTheDeclaredSize) {
  using navmap::io::bag::Decompress;
  using navmap::io::bag::DecompressZstd;
  const Bytes plain(1u << 20, 0);  // 1 MiB of zeros: a few hundred bytes compressed
  Bytes zstd(ZSTD_compressBound(plain.size()));
  zstd.resize(ZSTD_compress(zstd.data(), zstd.size(), plain.data(), plain.size(), 3));
  Bytes lz4(LZ4F_compressFrameBound(plain.size(), nullptr));
  lz4.resize(LZ4F_compressFrame(lz4.data(), lz4.size(), plain.data(), plain.size(), nullptr));
  Bytes bz2(plain.size() / 50 + 600);
  auto bz2_size = static_cast<unsigned>(bz2.size());
  ASSERT_EQ(BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(bz2.data()), &bz2_size,
                                     const_cast<char*>(reinterpret_cast<const char*>(plain.data())),
                                     static_cast<unsigned>(plain.size()), 9, 0, 0),
            BZ_OK);
  bz2.resize(bz2_size);
  for (const auto& [name, packed] :
       {std::pair<std::string, Bytes>{"zstd", zstd}, {"lz4", lz4}, {"bz2", bz2}}) {
    SCOPED_TRACE(name);
    Bytes out;
    EXPECT_EQ(Decompress(name, packed.data(), packed.size(), plain.size(), out), "");
    EXPECT_EQ(out, plain);
    // Declared smaller: stops at the declared size, never writes beyond it.
    const std::string small = Decompress(name, packed.data(), packed.size(), 1000, out);
    EXPECT_NE(small.find("more than 1000 bytes"), std::string::npos) << small;
    EXPECT_LE(out.capacity(), std::size_t{1} << 20);
    const std::string big = Decompress(name, packed.data(), packed.size(), plain.size() + 1, out);
    EXPECT_NE(big.find("not the declared"), std::string::npos) << big;
    const std::string huge =
        Decompress(name, packed.data(), packed.size(), std::uint64_t{1} << 40, out);
    EXPECT_NE(huge.find("over the limit"), std::string::npos) << huge;
    const std::string cut = Decompress(name, packed.data(), packed.size() / 2, plain.size(), out);
    EXPECT_FALSE(cut.empty());
    EXPECT_FALSE(Decompress(name, packed.data(), 0, plain.size(), out).empty());
  }
  Bytes out;
  EXPECT_NE(Decompress("brotli", zstd.data(), zstd.size(), 10, out)
                .find("unsupported compression \"brotli\""),
            std::string::npos);
  EXPECT_EQ(Decompress("none", plain.data(), plain.size(), plain.size(), out), "");
  EXPECT_EQ(out, plain);
  EXPECT_NE(Decompress("", plain.data(), 10, 11, out).find("not the declared"), std::string::npos);
  EXPECT_EQ(DecompressZstd(zstd.data(), zstd.size(), out), "");
  EXPECT_EQ(out, plain);
  EXPECT_FALSE(DecompressZstd(plain.data(), 100, out).empty());
}

}  // namespace
