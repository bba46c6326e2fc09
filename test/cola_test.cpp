// CoLa A / CoLa B framing and LMDscandata decoding: round trips with the encoder, byte-at-a-time
// feeding, faults (checksum, garbage, truncation, lost connection), a bounded fuzz loop.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/live/cola.hpp"

namespace {

using navmap::Scan;
using navmap::SensorModel;
using navmap::live::StreamCallbacks;
using navmap::live::ColaParser;
using navmap::live::ColaParserParams;
using navmap::live::ColaProtocol;
using navmap::live::EncodeLmdScandata;
using navmap::live::LmdEncodeParams;

using navmap::kPi;

Scan MakeScan(int beams, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> r(0.3, 30.0);
  SensorModel sensor;
  sensor.max_range_m = 40.0;
  std::vector<double> ranges(static_cast<std::size_t>(beams));
  for (double& x : ranges) x = r(rng);
  ranges[3] = 0.0;   // no return
  ranges[5] = 50.0;  // beyond max range
  // 0.5° steps, as real scanners (the telegram carries angles in 1/10000°).
  return Scan::FromUniform(-kPi / 2, kPi / 360, ranges, sensor);
}

struct Recorder {
  std::vector<Scan> scans;
  std::vector<std::pair<int, double>> beams;  // streamed (index, range)
  int begun = 0, aborted = 0;
  std::vector<std::string> telegrams;
  StreamCallbacks Callbacks() {
    StreamCallbacks cb;
    cb.on_scan_begin = [this](const navmap::live::ScanHeader&) { ++begun; };
    cb.on_beam = [this](int i, double range_m, double) { beams.emplace_back(i, range_m); };
    cb.on_scan = [this](Scan&& s, const navmap::live::ScanHeader&) {
      scans.push_back(std::move(s));
    };
    cb.on_scan_aborted = [this](const char*) { ++aborted; };
    cb.on_telegram = [this](const std::string& t) { telegrams.push_back(t); };
    return cb;
  }
};

ColaParserParams Params(ColaProtocol protocol) {
  ColaParserParams p;
  p.protocol = protocol;
  p.sensor.max_range_m = 40.0;
  return p;
}

std::string Encode(const Scan& scan, ColaProtocol protocol, std::uint32_t counter = 7) {
  LmdEncodeParams e;
  e.protocol = protocol;
  e.scan_counter = counter;
  e.time_us = 1234567;
  const auto bytes = EncodeLmdScandata(scan, e);
  return {bytes.begin(), bytes.end()};
}

void ExpectSameScan(const Scan& a, const Scan& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.valid(i), b.valid(i)) << "beam " << i;
    if (a.valid(i)) {
      EXPECT_NEAR(a.ranges_m[i], b.ranges_m[i], 0.0006) << "beam " << i;
    }
    EXPECT_NEAR(a.angles_rad[i], b.angles_rad[i], 1e-6) << "beam " << i;
  }
}

class ColaBoth : public ::testing::TestWithParam<ColaProtocol> {};

TEST_P(ColaBoth, RoundTripWholeTelegram) {
  const Scan scan = MakeScan(181, 1);
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  parser.Feed(Encode(scan, GetParam()));
  ASSERT_EQ(rec.scans.size(), 1u);
  ExpectSameScan(scan, rec.scans[0]);
  EXPECT_NEAR(rec.scans[0].stamp_s, 1.234567, 1e-9);
  EXPECT_NEAR(rec.scans[0].sensor.angular_resolution_rad, kPi / 360, 1e-9);
  EXPECT_EQ(parser.diagnostics().scans, 1);
  EXPECT_EQ(parser.diagnostics().errors(), 0);
  EXPECT_EQ(parser.diagnostics().garbage_bytes, 0);
  EXPECT_EQ(rec.beams.size(), 181u);
}

TEST_P(ColaBoth, OneByteAtATimeEmitsBeamsBeforeTheTelegramEnds) {
  const Scan scan = MakeScan(100, 2);
  const std::string bytes = Encode(scan, GetParam());
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  std::size_t first_beam_at = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    parser.Feed(bytes.substr(i, 1));
    if (first_beam_at == 0 && !rec.beams.empty()) first_beam_at = i;
    if (rec.beams.size() == 50) {
      EXPECT_TRUE(rec.scans.empty());
    }
  }
  ASSERT_EQ(rec.scans.size(), 1u);
  ExpectSameScan(scan, rec.scans[0]);
  EXPECT_GT(first_beam_at, 0u);
  EXPECT_LT(first_beam_at, bytes.size() / 2) << "beams must stream, not wait for the end";
}

TEST_P(ColaBoth, RandomChunksEqualWhole) {
  std::mt19937 rng(3);
  std::string stream;
  std::vector<Scan> sent;
  for (int k = 0; k < 5; ++k) {
    sent.push_back(MakeScan(50 + 10 * k, static_cast<std::uint32_t>(10 + k)));
    stream += Encode(sent.back(), GetParam(), static_cast<std::uint32_t>(k));
  }
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  for (std::size_t i = 0; i < stream.size();) {
    const std::size_t n = std::min<std::size_t>(stream.size() - i, rng() % 97 + 1);
    parser.Feed(stream.substr(i, n));
    i += n;
  }
  ASSERT_EQ(rec.scans.size(), sent.size());
  for (std::size_t k = 0; k < sent.size(); ++k) ExpectSameScan(sent[k], rec.scans[k]);
}

TEST_P(ColaBoth, GarbageBetweenTelegramsIsCounted) {
  const Scan scan = MakeScan(60, 4);
  const std::string garbage = "hello\x01\xff world";
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  parser.Feed(garbage + Encode(scan, GetParam()) + garbage + Encode(scan, GetParam()));
  EXPECT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(parser.diagnostics().garbage_bytes, 2 * static_cast<long>(garbage.size()));
}

TEST_P(ColaBoth, TruncatedTelegramAbortsItsScanOnly) {
  const Scan scan = MakeScan(80, 5);
  const std::string whole = Encode(scan, GetParam());
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  if (GetParam() == ColaProtocol::kColaA) {
    // A new STX interrupts the first telegram.
    parser.Feed(whole.substr(0, whole.size() / 2) + whole);
  } else {
    // The connection is lost in the middle of a telegram, then a new one comes.
    parser.Feed(whole.substr(0, whole.size() / 2));
    parser.Reset();
    parser.Feed(whole);
  }
  EXPECT_EQ(rec.scans.size(), 1u);
  EXPECT_EQ(rec.aborted, 1);
  EXPECT_EQ(rec.begun, 2);
  EXPECT_EQ(parser.diagnostics().truncated, 1);
  EXPECT_EQ(parser.diagnostics().aborted_scans, 1);
}

TEST_P(ColaBoth, ConnectionDroppedMidTelegram) {
  const std::string whole = Encode(MakeScan(80, 6), GetParam());
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  parser.Feed(whole.substr(0, 2 * whole.size() / 3));
  parser.Reset();
  EXPECT_TRUE(rec.scans.empty());
  EXPECT_EQ(rec.aborted, 1);
  EXPECT_EQ(parser.diagnostics().truncated, 1);
  parser.Feed(whole);
  EXPECT_EQ(rec.scans.size(), 1u);
}

TEST_P(ColaBoth, OtherTelegramsAreDelivered) {
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  const auto reply = navmap::live::FrameTelegram(GetParam(), "sEA LMDscandata 1");
  parser.Feed(reply.data(), reply.size());
  ASSERT_EQ(rec.telegrams.size(), 1u);
  EXPECT_EQ(rec.telegrams[0], "sEA LMDscandata 1");
  EXPECT_EQ(parser.diagnostics().other_telegrams, 1);
}

TEST_P(ColaBoth, FuzzRandomBytesNeverCrash) {
  const auto seed = static_cast<std::uint32_t>(std::random_device{}());
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const std::string good = Encode(MakeScan(40, 7), GetParam());
  Recorder rec;
  ColaParser parser(Params(GetParam()), rec.Callbacks());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  long rounds = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    std::string chunk(rng() % 300, '\0');
    for (char& c : chunk) {
      // Bias towards framing bytes, hex digits and spaces so the decoder is exercised deeply.
      const unsigned k = rng() % 8;
      c = k == 0   ? '\x02'
          : k == 1 ? ' '
          : k == 2 ? "0123456789ABCDEF"[rng() % 16]
                   : static_cast<char>(rng() % 256);
    }
    if (rng() % 4 == 0) {  // a good telegram with flipped bytes
      chunk = good;
      for (int f = 0; f < 3; ++f) chunk[rng() % chunk.size()] = static_cast<char>(rng() % 256);
    }
    parser.Feed(chunk);
    if (rng() % 16 == 0) parser.Reset();
    ++rounds;
  }
  parser.Reset();
  parser.Feed(good);  // the parser still works
  EXPECT_GE(rec.scans.size(), 1u);
  EXPECT_EQ(rec.begun, static_cast<int>(rec.scans.size()) + rec.aborted) << rounds << " rounds";
  for (const Scan& s : rec.scans) EXPECT_EQ(s.ranges_m.size(), s.angles_rad.size());
}

INSTANTIATE_TEST_SUITE_P(Protocols, ColaBoth,
                         ::testing::Values(ColaProtocol::kColaA, ColaProtocol::kColaB),
                         [](const auto& param_info) {
                           return param_info.param == ColaProtocol::kColaA ? "ColaA" : "ColaB";
                         });

TEST(ColaB, BadChecksumIsCountedAndTheScanDropped) {
  std::string bad = Encode(MakeScan(60, 8), ColaProtocol::kColaB);
  bad.back() = static_cast<char>(bad.back() ^ 0x5A);
  const std::string good = Encode(MakeScan(60, 9), ColaProtocol::kColaB);
  Recorder rec;
  ColaParser parser(Params(ColaProtocol::kColaB), rec.Callbacks());
  parser.Feed(bad + good);
  EXPECT_EQ(rec.scans.size(), 1u);
  EXPECT_EQ(rec.aborted, 1);
  EXPECT_EQ(parser.diagnostics().checksum_errors, 1);
}

TEST(ColaB, CutFrameLosesOnlyItselfTheSwallowedNextOneIsFound) {
  const std::string cut = Encode(MakeScan(60, 10), ColaProtocol::kColaB);
  const std::string good = Encode(MakeScan(60, 11), ColaProtocol::kColaB);
  Recorder rec;
  ColaParser parser(Params(ColaProtocol::kColaB), rec.Callbacks());
  // The cut frame's length reaches far into the good one: without a resync both are lost.
  for (char c : cut.substr(0, cut.size() / 2) + good + good) parser.Feed(std::string(1, c));
  EXPECT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(parser.diagnostics().checksum_errors, 1);
  EXPECT_EQ(rec.aborted, 1);
  ExpectSameScan(MakeScan(60, 11), rec.scans.at(0));
}

TEST(ColaB, StrayStxBeforeAFrameAndImpossibleLengthsResync) {
  const std::string good = Encode(MakeScan(30, 12), ColaProtocol::kColaB);
  Recorder rec;
  ColaParser parser(Params(ColaProtocol::kColaB), rec.Callbacks());
  // A fifth STX makes the first length byte 0x02: an impossible length, then the real frame.
  parser.Feed(std::string("\x02") + good + std::string("\x02\x02\x02\x02\xff\xff\xff\xff") + good);
  EXPECT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(parser.diagnostics().oversized, 2);
  EXPECT_GE(parser.diagnostics().garbage_bytes, 1);
}

TEST(ColaA, KnownSickTelegramDecodes) {
  // A real-style LMS1xx telegram: start angle -45° (0xFFF92230), step 0.5° (0x1388), 5 beams.
  const std::string t =
      "\x02sRA LMDscandata 1 1 89A27F 0 0 343 347 27477BA9 2747813B 0 0 7 0 0 1388 168 0 1 DIST1 "
      "3F800000 00000000 FFF92230 1388 5 3E8 7D0 0 BB8 FA0 0 0 0 0 0 0\x03";
  Recorder rec;
  ColaParser parser(Params(ColaProtocol::kColaA), rec.Callbacks());
  parser.Feed(t);
  ASSERT_EQ(rec.scans.size(), 1u);
  const Scan& s = rec.scans[0];
  ASSERT_EQ(s.size(), 5u);
  EXPECT_NEAR(s.angles_rad[0], -135.0 * kPi / 180, 1e-9);
  EXPECT_NEAR(s.angles_rad[1] - s.angles_rad[0], 0.5 * kPi / 180, 1e-9);
  EXPECT_NEAR(s.ranges_m[0], 1.0, 1e-12);
  EXPECT_NEAR(s.ranges_m[4], 4.0, 1e-12);
  EXPECT_FALSE(s.valid(2));
}

TEST(ColaA, MalformedFieldIsCounted) {
  Recorder rec;
  ColaParser parser(Params(ColaProtocol::kColaA), rec.Callbacks());
  parser.Feed("\x02sSN LMDscandata 1 1 XYZ\x03");
  EXPECT_EQ(parser.diagnostics().malformed, 1);
  EXPECT_TRUE(rec.scans.empty());
}

TEST(ColaParser, RejectsBadParamsNamingTheField) {
  ColaParserParams p;
  p.max_beams = 0;
  try {
    ColaParser parser(p, {});
    FAIL();
  } catch (const navmap::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("ColaParserParams.max_beams"), std::string::npos);
  }
}

TEST(Encoder, EmptyScanThrows) {
  EXPECT_THROW(EncodeLmdScandata(Scan{}, {}), navmap::InvalidArgument);
}

}  // namespace
