// MCAP storage files written by Foxglove's mcap (test/bags/storage_fixtures.py), damaged:
// truncated anywhere, bad chunks, a damaged summary, no MCAP at all, random damage.

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "support/bag_storage.hpp"

namespace {

using namespace navmap_test::bag_storage;  // NOLINT(google-build-using-namespace): the helpers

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

}  // namespace
