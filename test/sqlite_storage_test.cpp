// rosbag2 sqlite3 storage files written by rosbags (test/bags/storage_fixtures.py), damaged:
// no rosbag2 database, bad rows, damaged or truncated files.

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "support/bag_storage.hpp"

namespace {

using namespace navmap_test::bag_storage;  // NOLINT(google-build-using-namespace): the helpers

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

}  // namespace
