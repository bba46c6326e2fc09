// Live odometry: the odometry buffer (interpolation, what it refuses, pruning) and the text
// stream of 'stamp x y theta' lines (parsing, formatting, chunked reading, fuzzed bytes).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/live/odometry.hpp"

namespace navmap::live {
namespace {

TEST(OdometryBuffer, InterpolatesBetweenSamplesAndAcrossThePiWrap) {
  OdometryBuffer b;
  ASSERT_TRUE(b.Push(1.0, Pose2(0, 0, kPi - 0.1)));
  ASSERT_TRUE(b.Push(2.0, Pose2(2, -4, -kPi + 0.1)));  // +0.2 rad across the wrap
  const auto mid = b.At(1.5);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->x(), 1.0, 1e-12);
  EXPECT_NEAR(mid->y(), -2.0, 1e-12);
  EXPECT_NEAR(std::abs(mid->theta()), kPi, 1e-12);
  const auto quarter = b.At(1.25);
  ASSERT_TRUE(quarter);
  EXPECT_NEAR(quarter->theta(), kPi - 0.05, 1e-12);
  const auto exact = b.At(2.0);
  ASSERT_TRUE(exact);
  EXPECT_EQ(exact->x(), 2.0);
  EXPECT_EQ(b.stats().interpolated, 3);
}

// Samples far apart (a keyframe log's odometry, one sample per scan): a stamp within a
// microsecond of a sample, as the scan sent with it has after a round trip through text, is that
// sample's pose; between them, the gap is still refused.
TEST(OdometryBuffer, ASampleWithinAMicrosecondIsAtTheStamp) {
  OdometryBuffer b;  // max_gap_s 1
  ASSERT_TRUE(b.Push(10.0, Pose2(0, 0, 0)));
  ASSERT_TRUE(b.Push(13.0, Pose2(3, 0, 0)));
  ASSERT_TRUE(b.Push(16.0, Pose2(6, 0, 0)));
  const auto before = b.At(std::nextafter(13.0, 0.0));
  ASSERT_TRUE(before);
  EXPECT_EQ(before->x(), 3.0);
  const auto after = b.At(13.0 + 0.9e-6);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->x(), 3.0);
  EXPECT_FALSE(b.At(13.0 - 2e-6));
  EXPECT_FALSE(b.At(14.5));
  // At the ends too: the sample, not an extrapolation, and the newest covers such a stamp.
  const long extrapolated = b.stats().extrapolated;
  const auto newest = b.At(16.0 + 0.9e-6);
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->x(), 6.0);
  const auto oldest = b.At(10.0 - 0.9e-6);
  ASSERT_TRUE(oldest);
  EXPECT_EQ(oldest->x(), 0.0);
  EXPECT_EQ(b.stats().extrapolated, extrapolated);
  EXPECT_TRUE(b.Covers(16.0 + 0.9e-6));
  EXPECT_FALSE(b.Covers(16.0 + 2e-6));
}

TEST(OdometryBuffer, RefusesWhatItCannotKnow) {
  OdometryBufferParams p;
  p.max_gap_s = 0.5;
  p.max_extrapolation_s = 0.1;
  OdometryBuffer b(p);
  EXPECT_FALSE(b.At(0.0));  // empty
  b.Push(1.0, Pose2(0, 0, 0));
  b.Push(1.2, Pose2(0.2, 0, 0));
  EXPECT_FALSE(b.Push(1.2, Pose2(9, 9, 0)));  // not increasing
  EXPECT_FALSE(b.Push(std::nan(""), Pose2(9, 9, 0)));
  EXPECT_EQ(b.stats().out_of_order, 2);
  EXPECT_FALSE(b.At(0.85));  // too far before the oldest
  const auto before = b.At(0.95);
  ASSERT_TRUE(before);  // just before: extrapolated back
  EXPECT_NEAR(before->x(), -0.05, 1e-12);
  const auto ahead = b.At(1.25);
  ASSERT_TRUE(ahead);  // 0.05 s past the newest: extrapolated at the last velocity
  EXPECT_NEAR(ahead->x(), 0.25, 1e-12);
  EXPECT_FALSE(b.At(1.35));  // too far ahead
  b.Push(2.0, Pose2(1.0, 0, 0));
  EXPECT_FALSE(b.At(1.6));            // inside a 0.8 s gap
  const auto after_gap = b.At(2.05);  // not extrapolated from across that gap: the sample
  ASSERT_TRUE(after_gap);
  EXPECT_EQ(after_gap->x(), 1.0);
  EXPECT_EQ(b.stats().extrapolated, 3);
  EXPECT_EQ(b.stats().misses, 4);
  OdometryBufferParams bad;
  bad.horizon_s = 0.0;
  bad.max_samples = 1;
  try {
    OdometryBuffer unused(bad);
    ADD_FAILURE() << "bad params accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.violations().size(), 2u) << e.what();
  }
}

TEST(OdometryBuffer, KeepsSamplesFarAheadOfTheQueriesAndPrunesBehindThem) {
  // Odometry may run far ahead of the scans (a burst of queued telegrams): nothing the next
  // scans need is dropped; what lies more than the horizon behind the last query is.
  OdometryBufferParams p;
  p.horizon_s = 1.0;
  OdometryBuffer b(p);
  for (int k = 0; k <= 1000; ++k) b.Push(0.1 * k, Pose2(0.1 * k, 0, 0));
  ASSERT_TRUE(b.At(0.05));
  EXPECT_NEAR(b.At(0.05)->x(), 0.05, 1e-12);
  EXPECT_EQ(b.size(), 1001u);
  ASSERT_TRUE(b.At(50.0));
  EXPECT_LE(b.size(), 513u);
  EXPECT_FALSE(b.At(48.0));  // pruned
  OdometryBuffer one;
  one.Push(5.0, Pose2(1, 2, 0));
  ASSERT_TRUE(one.At(4.99));  // a moment before or after the only sample: that sample
  EXPECT_EQ(one.At(4.99)->y(), 2.0);
  ASSERT_TRUE(one.At(5.01));
  EXPECT_EQ(one.At(5.01)->x(), 1.0);
  EXPECT_FALSE(one.At(5.2));
}

TEST(OdometryLines, ParsesAndFormatsTheTextStream) {
  OdometrySample s;
  std::string error;
  ASSERT_TRUE(ParseOdometryLine("  12.5 1 -2.25 0.5 ", s, error)) << error;
  EXPECT_EQ(s.stamp_s, 12.5);
  EXPECT_EQ(s.T_odom_robot.y(), -2.25);
  EXPECT_FALSE(ParseOdometryLine("12.5 1 2", s, error));
  EXPECT_NE(error.find("3 field(s)"), std::string::npos) << error;
  EXPECT_FALSE(ParseOdometryLine("12.5 1 2 x", s, error));
  EXPECT_NE(error.find("'theta'"), std::string::npos) << error;
  EXPECT_FALSE(ParseOdometryLine("12.5 1 2 3 4", s, error));
  EXPECT_FALSE(ParseOdometryLine("12.5 1 2 inf", s, error));
  EXPECT_FALSE(ParseOdometryLine("12.5 1,0 2 3", s, error));
  const OdometrySample t{3.000001, Pose2(1.23456, -7.5, 0.1234567)};
  ASSERT_TRUE(ParseOdometryLine(FormatOdometryLine(t), s, error)) << error;
  EXPECT_EQ(s.stamp_s, 3.000001);
  // The position reads back bit for bit (a log's odometry served by the emulator is its own),
  // the heading within the rounding of Pose2's wrap into (-pi, pi].
  EXPECT_EQ(s.T_odom_robot.x(), 1.23456);
  EXPECT_EQ(s.T_odom_robot.y(), -7.5);
  EXPECT_NEAR(s.T_odom_robot.theta(), 0.1234567, 1e-15);
  const OdometrySample odd{1.0, Pose2(-0.0167813, 1.0 / 3.0, -2.718281828459045)};
  ASSERT_TRUE(ParseOdometryLine(FormatOdometryLine(odd), s, error)) << error;
  EXPECT_EQ(s.T_odom_robot.x(), -0.0167813);
  EXPECT_EQ(s.T_odom_robot.y(), 1.0 / 3.0);
  EXPECT_NEAR(s.T_odom_robot.theta(), -2.718281828459045, 1e-15);
}

TEST(OdometryLines, ReaderSplitsChunksCountsBadLinesAndTruncation) {
  OdometryLineReader r;
  const std::string text = "# odometry\n1 0 0 0\r\n\n2 1 0 0\nbad line\n3 2 0";
  std::vector<OdometrySample> all;
  for (char c : text) {
    for (const auto& s : r.Feed(std::string_view(&c, 1))) all.push_back(s);
  }
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].stamp_s, 2.0);
  EXPECT_EQ(r.stats().lines, 2);
  EXPECT_EQ(r.stats().bad_lines, 1);
  ASSERT_EQ(r.errors().size(), 1u);
  EXPECT_EQ(r.errors()[0].rfind("line 5: ", 0), 0u) << r.errors()[0];
  r.Reset();  // "3 2 0" was cut
  EXPECT_EQ(r.stats().truncated, 1);
  EXPECT_EQ(r.Feed("4 0 0 0\n").size(), 1u);
  EXPECT_EQ(r.Feed(std::string(5000, '1') + "\n").size(), 0u);
  EXPECT_EQ(r.stats().bad_lines, 2);
}

TEST(OdometryLines, FuzzRandomBytesAreCountedNeverThrown) {
  std::mt19937 rng(20261213);
  OdometryLineReader r;
  long good = 0, samples = 0;
  for (int round = 0; round < 3000; ++round) {
    std::string chunk;
    if (rng() % 3 == 0) {
      chunk = FormatOdometryLine({static_cast<double>(round), Pose2(0.001 * round, 0, 0)});
      ++good;
    } else {
      chunk.resize(rng() % 40);
      for (char& c : chunk) c = "0123456789 .-+eE\n\r#x\t"[rng() % 21];
      if (!chunk.empty() && rng() % 5 == 0) chunk[rng() % chunk.size()] = static_cast<char>(rng());
    }
    for (const OdometrySample& s : r.Feed(chunk)) {
      ++samples;
      EXPECT_TRUE(std::isfinite(s.stamp_s) && std::isfinite(s.T_odom_robot.theta()));
    }
    if (rng() % 50 == 0) r.Reset();
  }
  EXPECT_EQ(r.stats().lines, samples);
  EXPECT_GT(r.stats().lines, good / 4);
  EXPECT_GT(r.stats().bad_lines, 0);
  EXPECT_LE(r.errors().size(), 10u);
  r.Reset();  // the reader still works
  EXPECT_EQ(r.Feed("\n1 2 3 0.5\n").size(), 1u);
}

}  // namespace
}  // namespace navmap::live
