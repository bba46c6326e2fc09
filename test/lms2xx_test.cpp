// SICK LMS2xx binary telegrams: the CRC against the telegram listing's examples, encode -> parse
// round trips in any chunking, streaming, the parser's fields, codes and parameters. Faults,
// host requests and the fuzz loop: lms2xx_faults_test.cpp.

#include "navmap/live/lms2xx.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "support/lms2xx_frames.hpp"

namespace {

using namespace navmap_test::lms2xx;  // NOLINT(google-build-using-namespace): the shared helpers

TEST(Lms2xxCrc, KnownAnswersFromTheTelegramListing) {
  // Complete telegrams printed in SICK's telegram listing / quick manual.
  EXPECT_EQ(Hex(navmap::live::Lms2xxRequestContinuous()), "02 00 02 00 20 24 34 08");
  EXPECT_EQ(Hex(navmap::live::Lms2xxRequestStop()), "02 00 02 00 20 25 35 08");
  EXPECT_EQ(Hex(FrameLms2xxTelegram(0x00, 0x31)), "02 00 01 00 31 15 12");  // status request
  EXPECT_EQ(Hex(FrameLms2xxTelegram(0x00, 0x3B, {0xB4, 0x00, 0x32, 0x00})),
            "02 00 05 00 3B B4 00 32 00 3B 1F");  // variant 180° / 0.5°
  EXPECT_EQ(Hex(navmap::live::Lms2xxModeChangeReply()), "02 80 03 00 A0 00 10 16 0A");
  EXPECT_EQ(Hex(navmap::live::Lms2xxModeChangeReply(0x81)), "02 81 03 00 A0 00 10 36 1A");
  const Bytes start{0x02, 0x00, 0x02, 0x00, 0x20, 0x24};
  EXPECT_EQ(navmap::live::Lms2xxCrc16(start.data(), start.size()), 0x0834);
}

TEST(Lms2xxEncoder, MeasurementFrameLayout) {
  // 361 values: length 1 + 2 + 722 + 1 = 726 = 0x02D6, 732 bytes in all (TL's example).
  const Scan scan = MakeScan(361, 0.5 * kDeg, Lms2xxUnit::kMillimetre, 1);
  const Bytes frame = Encode(scan, Lms2xxUnit::kMillimetre, 0x10);
  ASSERT_EQ(frame.size(), 732u);
  EXPECT_EQ(Hex({frame.begin(), frame.begin() + 7}), "02 80 D6 02 B0 69 41");  // 361 | mm
  EXPECT_EQ(frame[4 + 726 - 1], 0x10);                                         // status
  EXPECT_EQ(frame[7 + 2 * 3] | (frame[8 + 2 * 3] << 8), navmap::live::kLms2xxNotValid);
  EXPECT_EQ(frame[7 + 2 * 5] | (frame[8 + 2 * 5] << 8), navmap::live::kLms2xxAboveMaxRange);
  const Bytes cm = Encode(MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 2), Lms2xxUnit::kCentimetre);
  EXPECT_EQ(Hex({cm.begin() + 5, cm.begin() + 7}), "B5 00");  // 181 | cm
}

TEST(Lms2xxEncoder, RejectsScansTheTelegramCannotCarry) {
  EXPECT_THROW(EncodeLms2xxMeasurement(Scan{}, {}), navmap::InvalidArgument);
  const Scan big = MakeScan(1024, 0.1 * kDeg, Lms2xxUnit::kCentimetre, 3);
  try {
    EncodeLms2xxMeasurement(big, {});
    FAIL();
  } catch (const navmap::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("1024 beams"), std::string::npos) << e.what();
  }
}

TEST(Lms2xxEncoder, UnitNames) {
  Lms2xxUnit u = Lms2xxUnit::kCentimetre;
  EXPECT_TRUE(navmap::live::ParseLms2xxUnit("mm", u));
  EXPECT_EQ(u, Lms2xxUnit::kMillimetre);
  EXPECT_STREQ(navmap::live::ToString(u), "mm");
  EXPECT_FALSE(navmap::live::ParseLms2xxUnit("dm", u));
}

TEST(Lms2xxMeasuringModes, SixteenAndThirtyTwoMetreRangesRoundTripAndFlagsAreIgnored) {
  using navmap::live::Lms2xxRangeBits;
  for (const double range_m : {16.0, 32.0}) {
    SCOPED_TRACE(range_m);
    Lms2xxRangeBits bits = Lms2xxRangeBits::k13;
    ASSERT_TRUE(navmap::live::Lms2xxRangeBitsOf(range_m, bits));
    const int nbits = static_cast<int>(bits);
    EXPECT_EQ(nbits, range_m == 16.0 ? 14 : 15);
    // 361 beams in mm, out to the mode's range, one beyond it, one without return.
    std::mt19937 rng(nbits);
    std::uniform_real_distribution<double> r(0.2, range_m - 0.2);
    SensorModel sensor;
    sensor.max_range_m = range_m;
    std::vector<double> ranges(361);
    for (double& x : ranges) x = r(rng);
    ranges[10] = range_m + 5.0;
    ranges[20] = 0.0;
    const Scan sent = Scan::FromUniform(-90.0 * kDeg, 0.5 * kDeg, ranges, sensor);
    Lms2xxEncodeParams e;
    e.unit = Lms2xxUnit::kMillimetre;
    e.range_bits = bits;
    const Bytes frame = EncodeLms2xxMeasurement(sent, e);
    EXPECT_EQ(frame[7 + 2 * 10] | (frame[8 + 2 * 10] << 8), (1 << nbits) - 9);  // above max
    EXPECT_EQ(frame[7 + 2 * 20] | (frame[8 + 2 * 20] << 8), (1 << nbits) - 1);  // not valid
    // The same values with every flag bit set above the range bits.
    std::vector<std::uint16_t> flagged;
    for (int i = 0; i < 361; ++i) {
      const auto v = static_cast<std::uint16_t>(frame[7 + 2 * i] | (frame[8 + 2 * i] << 8));
      flagged.push_back(static_cast<std::uint16_t>(v | (0xFFFF << nbits)));
    }
    const Bytes with_flags = B0Frame(static_cast<std::uint16_t>(361 | (1 << 14)), flagged);
    Lms2xxParserParams p;
    p.sensor = sensor;
    p.range_bits = bits;
    for (const Bytes* f : {&frame, &with_flags}) {
      Recorder rec;
      Lms2xxParser parser(p, rec.Callbacks());
      parser.Feed(f->data(), f->size());
      ASSERT_EQ(rec.scans.size(), 1u);
      EXPECT_EQ(parser.diagnostics().errors(), 0);
      ExpectSameScan(sent, rec.scans[0], 0.001);
      EXPECT_EQ(rec.scans[0].status[10], BeamStatus::kMaxRange);
    }
    // Read as the default 13-bit mode, the long ranges come out wrong: the mode matters.
    Recorder wrong;
    Lms2xxParser default_mode(Params(Lms2xxUnit::kMillimetre), wrong.Callbacks());
    default_mode.Feed(with_flags.data(), with_flags.size());
    ASSERT_EQ(wrong.scans.size(), 1u);
    double worst = 0.0;
    for (int i = 0; i < 361; ++i) {
      if (sent.valid(i)) worst = std::max(worst, std::abs(wrong.scans[0].ranges_m[i] - ranges[i]));
    }
    EXPECT_GT(worst, 1.0);
  }
  navmap::live::Lms2xxRangeBits bits = navmap::live::Lms2xxRangeBits::k13;
  EXPECT_FALSE(navmap::live::Lms2xxRangeBitsOf(40.0, bits));
  Lms2xxParserParams bad;
  bad.range_bits = static_cast<navmap::live::Lms2xxRangeBits>(12);
  const auto v = bad.Validate();
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, "Lms2xxParserParams.range_bits");
}

class Lms2xxUnits : public ::testing::TestWithParam<Lms2xxUnit> {};

TEST_P(Lms2xxUnits, RoundTripInAnyChunkingGivesIdenticalScans) {
  const Lms2xxUnit unit = GetParam();
  const Scan sent = SimulatedScan(unit, 11);
  const Bytes frame = Encode(sent, unit, 0x12);
  std::vector<Scan> got;
  for (unsigned max_chunk : {0U, 1U, 7U, 97U}) {  // 0: one chunk
    Recorder rec;
    Lms2xxParser parser(Params(unit), rec.Callbacks());
    std::mt19937 rng(max_chunk);
    if (max_chunk == 0)
      parser.Feed(frame.data(), frame.size());
    else
      FeedChunks(parser, frame, rng, max_chunk);
    ASSERT_EQ(rec.scans.size(), 1u) << "chunks up to " << max_chunk;
    ExpectSameScan(sent, rec.scans[0], UnitM(unit));
    EXPECT_EQ(parser.diagnostics().errors(), 0);
    EXPECT_EQ(parser.diagnostics().garbage_bytes, 0);
    EXPECT_EQ(parser.diagnostics().telegrams, 1);
    EXPECT_EQ(parser.last_status(), 0x12);
    got.push_back(std::move(rec.scans[0]));
  }
  for (const Scan& s : got) {
    EXPECT_EQ(s.ranges_m, got[0].ranges_m);
    EXPECT_EQ(s.angles_rad, got[0].angles_rad);
    EXPECT_EQ(s.status, got[0].status);
  }
}

TEST_P(Lms2xxUnits, StreamOfScansInRandomChunks) {
  const Lms2xxUnit unit = GetParam();
  std::vector<Scan> sent;
  Bytes stream;
  for (int k = 0; k < 5; ++k) {
    sent.push_back(MakeScan(k % 2 ? 181 : 401, k % 2 ? kDeg : 0.25 * kDeg, unit, 20U + k));
    stream = Cat({stream, Encode(sent.back(), unit)});
  }
  Recorder rec;
  Lms2xxParser parser(Params(unit), rec.Callbacks());
  std::mt19937 rng(5);
  FeedChunks(parser, stream, rng, 300);
  ASSERT_EQ(rec.scans.size(), sent.size());
  for (std::size_t k = 0; k < sent.size(); ++k) {
    ExpectSameScan(sent[k], rec.scans[k], UnitM(unit));
    EXPECT_EQ(rec.headers[k].scan_counter, k);
  }
  EXPECT_EQ(parser.diagnostics().bytes, static_cast<long>(stream.size()));
  EXPECT_EQ(parser.diagnostics().errors(), 0);
}

INSTANTIATE_TEST_SUITE_P(Units, Lms2xxUnits,
                         ::testing::Values(Lms2xxUnit::kCentimetre, Lms2xxUnit::kMillimetre),
                         [](const auto& param_info) {
                           return param_info.param == Lms2xxUnit::kCentimetre ? "cm" : "mm";
                         });

TEST(Lms2xxParser, BeamsStreamBeforeTheFrameEnds) {
  const Scan sent = MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 4);
  const Bytes frame = Encode(sent, Lms2xxUnit::kCentimetre);
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  for (std::size_t i = 0; i < frame.size(); ++i) {
    parser.Feed(&frame[i], 1);
    // Beam j is complete with byte 8 + 2j (STX, address, length, command, count word first).
    const std::size_t complete = i >= 8 ? std::min<std::size_t>((i - 8) / 2 + 1, 181) : 0;
    ASSERT_EQ(rec.beams.size(), complete) << "byte " << i;
    ASSERT_EQ(rec.begun, i >= 6 ? 1 : 0) << "byte " << i;
    ASSERT_EQ(rec.scans.size(), i + 1 == frame.size() ? 1u : 0u) << "byte " << i;
  }
  for (int j = 0; j < 181; ++j) {
    EXPECT_EQ(rec.beams[static_cast<std::size_t>(j)].first, j);
    EXPECT_DOUBLE_EQ(rec.beams[static_cast<std::size_t>(j)].second,
                     rec.scans[0].ranges_m[static_cast<std::size_t>(j)]);
  }
}

TEST(Lms2xxParser, HeaderAndScanFields) {
  Lms2xxParserParams p = Params();
  p.T_robot_sensor = navmap::Pose2(0.2, -0.1, 0.05);
  Recorder rec;
  Lms2xxParser parser(p, rec.Callbacks());
  const Bytes f =
      Encode(MakeScan(361, 0.5 * kDeg, Lms2xxUnit::kCentimetre, 5), Lms2xxUnit::kCentimetre);
  parser.Feed(Cat({f, f}).data(), 2 * f.size());
  ASSERT_EQ(rec.scans.size(), 2u);
  const ScanHeader& h = rec.headers[1];
  EXPECT_FALSE(h.has_scanner_time);
  EXPECT_EQ(h.scan_counter, 1u);
  EXPECT_EQ(h.telegram_counter, 1u);
  EXPECT_EQ(h.beams, 361);
  EXPECT_NEAR(h.start_angle_rad, -90 * kDeg, 1e-12);
  EXPECT_NEAR(h.angle_step_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(h.sensor.angular_resolution_rad, 0.5 * kDeg, 1e-12);
  const Scan& s = rec.scans[1];
  EXPECT_EQ(s.stamp_s, 0.0);
  EXPECT_EQ(s.source, "LMS2xx");
  EXPECT_NEAR(s.T_robot_sensor.x(), 0.2, 1e-12);
  EXPECT_NEAR(s.sensor.angular_resolution_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(s.angles_rad.back(), 90 * kDeg, 1e-12);
}

TEST(Lms2xxParser, InfersTheStepFromTheCount) {
  struct Case {
    int n;
    double step_deg, fov_deg;
  };
  for (const Case c : {Case{181, 1, 180}, Case{361, 0.5, 180}, Case{101, 1, 100},
                       Case{201, 0.5, 100}, Case{401, 0.25, 100}}) {
    Recorder rec;
    Lms2xxParser parser(Params(), rec.Callbacks());
    const Bytes f = B0Frame(static_cast<std::uint16_t>(c.n),
                            std::vector<std::uint16_t>(static_cast<std::size_t>(c.n), 100));
    parser.Feed(f.data(), f.size());
    ASSERT_EQ(rec.scans.size(), 1u) << c.n;
    EXPECT_NEAR(rec.scans[0].angles_rad.front(), -c.fov_deg / 2 * kDeg, 1e-12) << c.n;
    EXPECT_NEAR(rec.scans[0].angles_rad.back(), c.fov_deg / 2 * kDeg, 1e-12) << c.n;
    EXPECT_NEAR(rec.headers[0].angle_step_rad, c.step_deg * kDeg, 1e-12) << c.n;
  }
}

TEST(Lms2xxParser, OtherCountsNeedAGivenStep) {
  const Bytes f = B0Frame(50, std::vector<std::uint16_t>(50, 250));
  Recorder rec;
  Lms2xxParser inferring(Params(), rec.Callbacks());
  inferring.Feed(f.data(), f.size());
  EXPECT_TRUE(rec.scans.empty());
  EXPECT_EQ(rec.begun, 0);
  EXPECT_EQ(inferring.diagnostics().malformed, 1);
  EXPECT_EQ(inferring.diagnostics().telegrams, 1);

  Lms2xxParserParams p = Params();
  p.angle_step_rad = 2 * kDeg;
  Lms2xxParser given(p, rec.Callbacks());
  given.Feed(f.data(), f.size());
  ASSERT_EQ(rec.scans.size(), 1u);
  EXPECT_NEAR(rec.scans[0].angles_rad.front(), -49 * kDeg, 1e-12);  // centred: ±49 · 1°·2/2
  EXPECT_NEAR(rec.scans[0].ranges_m[0], 2.5, 1e-12);
}

TEST(Lms2xxParser, PartialScanRasterShiftsTheAngles) {
  // Bits 11-12: raster 2 -> +0.5°; bit 13: partial scan.
  const Bytes f = B0Frame(181 | (2 << 11) | (1 << 13), std::vector<std::uint16_t>(181, 100));
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  parser.Feed(f.data(), f.size());
  ASSERT_EQ(rec.scans.size(), 1u);
  EXPECT_NEAR(rec.scans[0].angles_rad.front(), -89.5 * kDeg, 1e-12);
}

TEST(Lms2xxParser, SpecialRangeCodesAndFlags) {
  const std::vector<std::uint16_t> values{0x1FF7, 0x1FFF, 0x1FFE, 0x1FFD,        0x1FFB, 0x1FFA,
                                          0x1FF8, 0,      1234,   0xE000 | 1234, 0x1FF6};
  Lms2xxParserParams p = Params(Lms2xxUnit::kMillimetre);
  p.angle_step_rad = kDeg;
  Recorder rec;
  Lms2xxParser parser(p, rec.Callbacks());
  const Bytes f = B0Frame(static_cast<std::uint16_t>(values.size() | 0x4000), values);
  parser.Feed(f.data(), f.size());
  ASSERT_EQ(rec.scans.size(), 1u);
  const Scan& s = rec.scans[0];
  EXPECT_EQ(s.status[0], BeamStatus::kMaxRange);  // above the maximum range
  EXPECT_EQ(s.ranges_m[0], p.sensor.max_range_m);
  for (std::size_t i = 1; i <= 7; ++i) {
    EXPECT_EQ(s.status[i], BeamStatus::kNonPositive) << i;  // not valid, dazzle, ..., zero
    EXPECT_EQ(s.ranges_m[i], 0.0) << i;
  }
  EXPECT_TRUE(s.valid(8));
  EXPECT_NEAR(s.ranges_m[8], 1.234, 1e-12);
  EXPECT_NEAR(s.ranges_m[9], 1.234, 1e-12);        // flag bits 13-15 are ignored
  EXPECT_EQ(s.status[10], BeamStatus::kMaxRange);  // 8.182 m >= the sensor's 8 m
}

TEST(Lms2xxParser, IndexBytesBeforeTheStatusAreAccepted) {
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  const Bytes two = B0Frame(181, std::vector<std::uint16_t>(181, 300), {0x05, 0x07});
  const Bytes one = B0Frame(181, std::vector<std::uint16_t>(181, 300), {0x05});
  parser.Feed(Cat({two, one}).data(), two.size() + one.size());
  ASSERT_EQ(rec.scans.size(), 1u);
  EXPECT_EQ(rec.scans[0].size(), 181u);
  EXPECT_EQ(parser.diagnostics().malformed, 1);  // one extra byte: the count does not fit
}

TEST(Lms2xxParser, StatusBytesAreCountedByMeaning) {
  const Scan scan = MakeScan(181, 1.0 * kDeg, Lms2xxUnit::kCentimetre, 3);
  Bytes stream;
  for (const int status : {0x10, 0x11, 0x12, 0x12, 0x13, 0x14, 0x17, 0x52, 0x90}) {
    const Bytes f = Encode(scan, Lms2xxUnit::kCentimetre, static_cast<std::uint8_t>(status));
    stream.insert(stream.end(), f.begin(), f.end());
  }
  Bytes corrupt = Encode(scan, Lms2xxUnit::kCentimetre, 0x13);  // lost: not counted
  corrupt.back() ^= 0x01;
  stream.insert(stream.end(), corrupt.begin(), corrupt.end());
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  parser.Feed(stream.data(), stream.size());
  EXPECT_EQ(rec.scans.size(), 9u);  // delivered whatever the status says
  const navmap::live::Lms2xxStatusCounts& c = parser.status_counts();
  EXPECT_EQ(c.info, 1);
  EXPECT_EQ(c.warnings, 3);  // 0x12 twice, and 0x52
  EXPECT_EQ(c.errors, 1);
  EXPECT_EQ(c.fatal, 2);  // 0x14 and the reserved 0x17
  EXPECT_EQ(c.implausible, 1);
  EXPECT_EQ(c.pollution, 1);
  EXPECT_EQ(parser.last_status(), 0x90);
  EXPECT_EQ(parser.diagnostics().checksum_errors, 1);
}

TEST(Lms2xxParser, BadCountsAreMalformed) {
  const Bytes good =
      Encode(MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 6), Lms2xxUnit::kCentimetre);
  const Bytes bad_count = B0Frame(100, std::vector<std::uint16_t>(50, 300));  // says 100, has 50
  const Bytes zero = B0Frame(0, {});
  const Bytes reserved_unit = B0Frame(181 | 0x8000, std::vector<std::uint16_t>(181, 300));
  const Bytes too_short = FrameLms2xxTelegram(0x80, 0xB0, {0x10});  // no count word
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  const Bytes all = Cat({bad_count, zero, reserved_unit, too_short, good});
  parser.Feed(all.data(), all.size());
  EXPECT_EQ(rec.scans.size(), 1u);
  EXPECT_EQ(rec.begun, 1);
  EXPECT_EQ(parser.diagnostics().malformed, 4);
  EXPECT_EQ(parser.diagnostics().telegrams, 5);
  EXPECT_EQ(parser.diagnostics().errors(), 4);
  EXPECT_EQ(parser.diagnostics().garbage_bytes, 0);
  EXPECT_TRUE(rec.telegrams.empty());
}


TEST(Lms2xxParser, RejectsBadParamsNamingEachField) {
  Lms2xxParserParams p;
  p.address = 0x10;  // not a reply address
  p.angle_step_rad = -1.0;
  p.max_telegram_bytes = 4;
  p.sensor.max_range_m = 0.0;
  try {
    Lms2xxParser parser(p, {});
    FAIL();
  } catch (const navmap::InvalidArgument& e) {
    const std::string what = e.what();
    for (const char* field :
         {"Lms2xxParserParams.address = 16", "Lms2xxParserParams.angle_step_rad",
          "Lms2xxParserParams.max_telegram_bytes = 4", "Lms2xxParserParams.sensor.max_range_m"}) {
      EXPECT_NE(what.find(field), std::string::npos) << what;
    }
    EXPECT_EQ(e.violations().size(), 4u);
  }
  Lms2xxParserParams host;
  host.direction = Lms2xxDirection::kHostToSensor;
  host.address = 0x80;
  EXPECT_THROW(Lms2xxParser(host, {}), navmap::InvalidArgument);
  host.address = 0x00;
  EXPECT_NO_THROW(Lms2xxParser(host, {}));
}


}  // namespace
