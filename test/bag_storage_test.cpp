// ROS 2 bags on bags written by the third-party writers (test/bags/storage_fixtures.py: rosbags
// and Foxglove's mcap), compared message by message with what was given to the writers: every
// writer and storage, bag directories and broken metadata, and the bounds of decompression.
// The storage files damaged: mcap_storage_test.cpp, sqlite_storage_test.cpp.

#include <bzlib.h>
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <zstd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "decompress.hpp"
#include "support/bag_storage.hpp"

namespace {

using namespace navmap_test::bag_storage;  // NOLINT(google-build-using-namespace): the helpers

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
