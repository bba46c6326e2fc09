/// @file
/// Tests of OpenLog and the readers on what is no log: format names, missing files, directories,
/// empty files. The readers themselves: rawlog_reader_test.cpp, carmen_reader_test.cpp.

#include <gtest/gtest.h>

#include <string>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "support/log_files.hpp"

namespace navmap::io {
namespace {

using namespace navmap_test;  // NOLINT(google-build-using-namespace): the shared helpers

TEST(LogFormatTest, ToStringNamesEachFormat) {
  EXPECT_STREQ(ToString(LogFormat::kCarmen), "carmen");
  EXPECT_STREQ(ToString(LogFormat::kMrptRawlog), "mrpt-rawlog");
}

TEST_F(IoFileTest, MissingFileThrowsParseErrorNamingIt) {
  const std::string path = (dir_ / "no_such.log").string();
  const auto expect_error = [&](const char* what, const auto& call) {
    try {
      call();
      ADD_FAILURE() << what << ": no ParseError";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.file(), path) << what;
      EXPECT_EQ(e.line(), 0) << what;
      EXPECT_EQ(std::string(e.what()), path + ": cannot open: No such file or directory") << what;
    }
  };
  expect_error("DetectFormat", [&] { DetectFormat(path); });
  expect_error("OpenLog", [&] { OpenLog(path); });
  expect_error("OpenCarmenLog", [&] { OpenCarmenLog(path); });
  expect_error("OpenMrptRawlog", [&] { OpenMrptRawlog(path); });
}

TEST_F(IoFileTest, DirectoryIsNotALog) {
  const std::string path = dir_.string();
  EXPECT_THROW(OpenCarmenLog(path), ParseError);
  EXPECT_THROW(OpenMrptRawlog(path), ParseError);
  EXPECT_THROW(OpenLog(path), ParseError);
}

TEST_F(IoFileTest, EmptyFileHasNoFormatButReadsAsEmpty) {
  const std::string path = Write("empty.log", "");
  try {
    DetectFormat(path);
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": empty file");
  }
  EXPECT_THROW(OpenLog(path), ParseError);
  for (const auto open : {&OpenCarmenLog, &OpenMrptRawlog}) {
    const auto reader = open(path, {});
    const Contents log = ReadAll(*reader);
    const ReadDiagnostics& d = log.diagnostics;
    SCOPED_TRACE(Describe(d));
    EXPECT_TRUE(log.scans.empty());
    EXPECT_EQ(d.records, 0);
    EXPECT_EQ(d.corrupt, 0);
    EXPECT_FALSE(d.truncated);
  }
}

}  // namespace
}  // namespace navmap::io
