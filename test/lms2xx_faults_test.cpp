// SICK LMS2xx binary telegrams under faults (CRC, truncation, cut frames, garbage, ACK/NAK, bad
// counts, oversized lengths), host requests and answers, and a bounded seeded fuzz loop.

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

TEST(Lms2xxFaults, BadCrcDropsTheScanAndTheNextFrameIsFound) {
  Bytes bad = Encode(MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 7), Lms2xxUnit::kCentimetre);
  bad.back() ^= 0x5A;
  const Scan next = MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 8);
  const Bytes good = Encode(next, Lms2xxUnit::kCentimetre);
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  parser.Feed(Cat({bad, good}).data(), bad.size() + good.size());
  ASSERT_EQ(rec.scans.size(), 1u);
  ExpectSameScan(next, rec.scans[0], 0.01);
  EXPECT_EQ(rec.begun, 2);
  EXPECT_EQ(rec.aborted, 1);
  const auto& d = parser.diagnostics();
  EXPECT_EQ(d.checksum_errors, 1);
  EXPECT_EQ(d.errors(), 1);
  EXPECT_EQ(d.aborted_scans, 1);
  EXPECT_EQ(d.garbage_bytes, static_cast<long>(bad.size()));  // its bytes, re-scanned
}

TEST(Lms2xxFaults, CorruptDataByteLosesOnlyItsFrame) {
  const Scan scan = MakeScan(361, 0.5 * kDeg, Lms2xxUnit::kCentimetre, 9);
  Bytes bad = Encode(scan, Lms2xxUnit::kCentimetre);
  bad[300] ^= 0x01;
  const Bytes good = Encode(scan, Lms2xxUnit::kCentimetre);
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  const Bytes all = Cat({good, bad, good});
  parser.Feed(all.data(), all.size());
  EXPECT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(parser.diagnostics().checksum_errors, 1);
  EXPECT_EQ(parser.diagnostics().errors(), 1);
}

TEST(Lms2xxFaults, FrameCutInTheMiddleThenGoodOnesAreDelivered) {
  // A cut frame's length swallows the start of the next frame: a checksum error, after which
  // its bytes are re-scanned and the next frames are found.
  const Scan a = MakeScan(361, 0.5 * kDeg, Lms2xxUnit::kCentimetre, 10);
  const Scan b = MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 11);
  const Bytes fa = Encode(a, Lms2xxUnit::kCentimetre);
  const Bytes fb = Encode(b, Lms2xxUnit::kCentimetre);
  for (const std::size_t cut : {std::size_t{6}, fa.size() / 2, fa.size() - 3}) {
    const Bytes stream = Cat({Bytes(fa.begin(), fa.begin() + static_cast<long>(cut)), fb, fb, fa});
    for (unsigned max_chunk : {1U, 64U, 100000U}) {
      Recorder rec;
      Lms2xxParser parser(Params(), rec.Callbacks());
      std::mt19937 rng(cut);
      FeedChunks(parser, stream, rng, max_chunk);
      ASSERT_EQ(rec.scans.size(), 3u) << "cut at " << cut << ", chunks " << max_chunk;
      ExpectSameScan(b, rec.scans[0], 0.01);
      ExpectSameScan(b, rec.scans[1], 0.01);
      ExpectSameScan(a, rec.scans[2], 0.01);
      EXPECT_EQ(parser.diagnostics().checksum_errors, 1);
      EXPECT_EQ(parser.diagnostics().errors(), 1);
      EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(cut));
      // Cut before its count word is complete, the first frame never begins a scan.
      EXPECT_EQ(rec.begun, cut >= 7 ? 4 : 3);
      EXPECT_EQ(rec.aborted, cut >= 7 ? 1 : 0);
    }
  }
}

TEST(Lms2xxFaults, ResetTruncatesTheFrameInProgress) {
  const Scan scan = MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 12);
  const Bytes f = Encode(scan, Lms2xxUnit::kCentimetre);
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  parser.Feed(f.data(), 2 * f.size() / 3);
  parser.Reset();
  EXPECT_TRUE(rec.scans.empty());
  EXPECT_EQ(rec.aborted, 1);
  EXPECT_EQ(parser.diagnostics().truncated, 1);
  EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(2 * f.size() / 3));
  parser.Feed(f.data(), 3);  // a header in progress is garbage, not a frame
  parser.Reset();
  EXPECT_EQ(parser.diagnostics().truncated, 1);
  parser.Reset();  // idle: nothing happens
  parser.Feed(f.data(), f.size());
  ASSERT_EQ(rec.scans.size(), 1u);
  ExpectSameScan(scan, rec.scans[0], 0.01);
  EXPECT_EQ(parser.diagnostics().errors(), 1);
  EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(2 * f.size() / 3 + 3));
}

TEST(Lms2xxFaults, GarbageAndStxBytesBetweenFrames) {
  const Bytes f = Encode(MakeScan(101, kDeg, Lms2xxUnit::kCentimetre, 13), Lms2xxUnit::kCentimetre);
  // Noise, then false starts: STX + bad address, STX + reply address + request command, STX
  // STX, and an STX right before the real one.
  const Bytes garbage{0x41, 0xFF, 0x00, 0x02, 0x41, 0x02, 0x80, 0x05,
                      0x00, 0x20, 0x02, 0x02, 0x13, 0x10, 0x02};
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  const Bytes all = Cat({garbage, f, garbage, f, garbage});
  parser.Feed(all.data(), all.size());
  EXPECT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(parser.diagnostics().errors(), 0);
  // The final STX is still a candidate.
  EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(3 * garbage.size() - 1));
  parser.Reset();
  EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(3 * garbage.size()));
  EXPECT_EQ(parser.diagnostics().truncated, 0);
}

TEST(Lms2xxFaults, OversizedLengthIsCountedAndSkipped) {
  const Bytes f =
      Encode(MakeScan(361, 0.5 * kDeg, Lms2xxUnit::kCentimetre, 14), Lms2xxUnit::kCentimetre);
  const Bytes huge{0x02, 0x80, 0xFF, 0x7F, 0xB0, 0x01, 0x02};  // length 32767
  const Bytes empty{0x02, 0x80, 0x01, 0x00, 0xB0};             // shorter than command + status
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  const Bytes all = Cat({huge, f, empty, f});
  parser.Feed(all.data(), all.size());
  EXPECT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(parser.diagnostics().oversized, 2);
  EXPECT_EQ(parser.diagnostics().errors(), 2);
  EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(huge.size() + empty.size()));

  Lms2xxParserParams small = Params();
  small.max_telegram_bytes = 400;  // the 732-byte frame is too long
  Lms2xxParser limited(small, rec.Callbacks());
  limited.Feed(f.data(), f.size());
  EXPECT_EQ(limited.diagnostics().oversized, 1);
  EXPECT_EQ(limited.diagnostics().scans, 0);
}

TEST(Lms2xxFaults, AckNakAndOtherRepliesAreCounted) {
  const Bytes f = Encode(MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 15), Lms2xxUnit::kCentimetre);
  const Bytes reply = navmap::live::Lms2xxModeChangeReply();
  const Bytes all = Cat({{0x06}, reply, f, {0x15}, f, {0x06}});
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  parser.Feed(all.data(), all.size());
  EXPECT_EQ(rec.scans.size(), 2u);
  ASSERT_EQ(rec.telegrams.size(), 1u);
  EXPECT_EQ(rec.telegrams[0], std::string("\xA0\x00\x10", 3));  // command, data, status
  const auto& d = parser.diagnostics();
  EXPECT_EQ(d.other_telegrams, 4);  // ACK, A0, NAK, ACK
  EXPECT_EQ(d.telegrams, 6);
  EXPECT_EQ(d.garbage_bytes, 0);
  EXPECT_EQ(d.errors(), 0);
}

TEST(Lms2xxFaults, OnlyTheConfiguredAddressIsAccepted) {
  Scan scan = MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 16);
  Lms2xxEncodeParams e;
  e.address = 0x81;
  const Bytes unit1 = EncodeLms2xxMeasurement(scan, e);
  const Bytes unit0 = Encode(scan, Lms2xxUnit::kCentimetre);
  Lms2xxParserParams p = Params();
  p.address = 0x81;
  Recorder rec;
  Lms2xxParser parser(p, rec.Callbacks());
  const Bytes all = Cat({unit0, unit1});
  parser.Feed(all.data(), all.size());
  EXPECT_EQ(rec.scans.size(), 1u);
  // The other unit's frame is noise; its 0x06 / 0x15 bytes read as ACK / NAK.
  const auto& d = parser.diagnostics();
  EXPECT_EQ(d.garbage_bytes + d.other_telegrams, static_cast<long>(unit0.size()));
  EXPECT_EQ(d.errors(), 0);
}

TEST(Lms2xxRequests, HostToSensorStreamIsDecoded) {
  Lms2xxParserParams p;
  p.direction = Lms2xxDirection::kHostToSensor;  // default address: broadcast 0x00
  Recorder rec;
  Lms2xxParser parser(p, rec.Callbacks());
  const Bytes status_request = FrameLms2xxTelegram(0x00, 0x31);
  const Bytes all = Cat({{0x06, 0x02},
                         navmap::live::Lms2xxRequestContinuous(),
                         {0x02, 0x80},
                         status_request,
                         navmap::live::Lms2xxModeChangeReply(),
                         navmap::live::Lms2xxRequestStop()});
  std::mt19937 rng(1);
  FeedChunks(parser, all, rng, 3);
  ASSERT_EQ(rec.telegrams.size(), 3u);
  using navmap::live::ClassifyLms2xxRequest;
  using navmap::live::Lms2xxRequest;
  EXPECT_EQ(ClassifyLms2xxRequest(rec.telegrams[0]), Lms2xxRequest::kStartContinuous);
  EXPECT_EQ(ClassifyLms2xxRequest(rec.telegrams[1]), Lms2xxRequest::kOther);
  EXPECT_EQ(rec.telegrams[1], "\x31");
  EXPECT_EQ(ClassifyLms2xxRequest(rec.telegrams[2]), Lms2xxRequest::kStop);
  EXPECT_EQ(parser.diagnostics().other_telegrams, 3);
  EXPECT_EQ(parser.diagnostics().scans, 0);
  // ACK, a stray STX, STX + reply address and the whole reply frame are garbage here.
  EXPECT_EQ(parser.diagnostics().garbage_bytes, static_cast<long>(4 + 9));
  EXPECT_EQ(parser.diagnostics().errors(), 0);

  p.address = navmap::live::kLms2xxAnyAddress;  // requests to any unit, e.g. unit 5
  Recorder any;
  Lms2xxParser any_unit(p, any.Callbacks());
  const Bytes stop5 = navmap::live::Lms2xxRequestStop(0x05);
  any_unit.Feed(stop5.data(), stop5.size());
  ASSERT_EQ(any.telegrams.size(), 1u);
  EXPECT_EQ(ClassifyLms2xxRequest(any.telegrams[0]), Lms2xxRequest::kStop);
}

TEST(Lms2xxRequests, SpeedRequestsRoundTripAndOthersAreRefused) {
  using navmap::live::Lms2xxRequest;
  const std::pair<unsigned, std::uint8_t> speeds[] = {
      {9600, 0x42}, {19200, 0x41}, {38400, 0x40}, {500000, 0x48}};
  for (const auto& [baud, mode] : speeds) {
    SCOPED_TRACE(baud);
    const Bytes frame = navmap::live::Lms2xxRequestBaud(baud);
    ASSERT_EQ(frame.size(), 8u);
    EXPECT_EQ(frame[4], 0x20);
    EXPECT_EQ(frame[5], mode);
    // An intact request frame, as the scanner's side reads it.
    Lms2xxParserParams p;
    p.direction = Lms2xxDirection::kHostToSensor;
    Recorder rec;
    Lms2xxParser parser(p, rec.Callbacks());
    parser.Feed(frame.data(), frame.size());
    ASSERT_EQ(rec.telegrams.size(), 1u);
    EXPECT_EQ(parser.diagnostics().errors(), 0);
    EXPECT_EQ(navmap::live::ClassifyLms2xxRequest(rec.telegrams[0]), Lms2xxRequest::kSetBaud);
    EXPECT_EQ(navmap::live::Lms2xxRequestedBaud(rec.telegrams[0]), baud);
    EXPECT_TRUE(navmap::live::IsLms2xxBaud(baud));
  }
  EXPECT_FALSE(navmap::live::IsLms2xxBaud(115200));
  EXPECT_EQ(navmap::live::Lms2xxRequestedBaud("\x20\x24"), 0u);
  EXPECT_EQ(navmap::live::Lms2xxRequestedBaud(std::string_view("\x20\x42\x00", 3)), 0u);
  try {
    (void)navmap::live::Lms2xxRequestBaud(115200);
    FAIL() << "no error for 115200 baud";
  } catch (const navmap::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("115200 baud: the scanner knows 9600, 19200, 38400 and "
                                         "500000"),
              std::string::npos)
        << e.what();
  }
}

TEST(Lms2xxAnswer, AModeChangeAnswerIsCompleteWithItsReplyFrame) {
  using navmap::live::kLms2xxAck;
  using navmap::live::kLms2xxNak;
  using navmap::live::Lms2xxIsModeChangeAnswer;
  using navmap::live::Lms2xxModeChangeReply;
  const std::vector<std::uint8_t> reply = Lms2xxModeChangeReply();
  std::vector<std::uint8_t> answer{0x00, 0xFF, kLms2xxAck};  // noise, then the ACK
  for (const std::uint8_t b : reply) {
    EXPECT_FALSE(Lms2xxIsModeChangeAnswer(answer)) << answer.size();
    answer.push_back(b);
  }
  EXPECT_TRUE(Lms2xxIsModeChangeAnswer(answer));
  answer[answer.size() - 2] ^= 0x01;  // a bad CRC: not the answer
  EXPECT_FALSE(Lms2xxIsModeChangeAnswer(answer));
  EXPECT_TRUE(Lms2xxIsModeChangeAnswer({0x42, kLms2xxNak}));  // refused
  EXPECT_FALSE(Lms2xxIsModeChangeAnswer({}));
}


// Random bytes mixed with valid, corrupted and cut frames, command replies and Reset()s. Every
// frame fed intact is delivered (a failed candidate's bytes are re-scanned), every byte and
// telegram is accounted for, nothing crashes.
TEST(Lms2xxFuzz, RandomBytesAndFramesAccountingIsExact) {
  const std::uint32_t seed = 20240611;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const std::vector<Scan> scans{MakeScan(181, kDeg, Lms2xxUnit::kCentimetre, 30),
                                MakeScan(101, kDeg, Lms2xxUnit::kCentimetre, 31)};
  const std::vector<Bytes> frames{Encode(scans[0], Lms2xxUnit::kCentimetre),
                                  Encode(scans[1], Lms2xxUnit::kCentimetre)};
  const Bytes reply = navmap::live::Lms2xxModeChangeReply();
  const Bytes filler(1100, 0x00);  // longer than any candidate: completes a pending one
  Recorder rec;
  Lms2xxParser parser(Params(), rec.Callbacks());
  std::vector<std::size_t> expected;  // which scan each intact frame carries, in order
  long intact_bytes = 0;              // bytes of frames fed intact (scans and replies)
  long resets_mid_frame = 0;
  const auto feed = [&](const Bytes& b) { FeedChunks(parser, b, rng, 64); };
  for (int round = 0; round < 2000; ++round) {
    const auto kind = rng() % 10;
    const Bytes& frame = frames[rng() % frames.size()];
    if (kind < 4) {  // noise, biased towards framing bytes
      Bytes noise(rng() % 200);
      for (std::uint8_t& b : noise) {
        const std::uint8_t special[] = {0x02, 0x80, 0xB0, 0x06, 0x15};
        const auto k = rng() % 10;
        b = k < 5 ? special[k] : static_cast<std::uint8_t>(rng());
      }
      feed(noise);
    } else if (kind < 6) {  // an intact frame
      expected.push_back(static_cast<std::size_t>(&frame - frames.data()));
      intact_bytes += static_cast<long>(frame.size());
      feed(frame);
    } else if (kind == 6) {  // a frame with flipped bytes
      Bytes bad = frame;
      for (int f = 0; f < 3; ++f)
        bad[rng() % bad.size()] ^= static_cast<std::uint8_t>(1 + rng() % 255);
      feed(bad);
    } else if (kind == 7) {  // a command reply
      intact_bytes += static_cast<long>(reply.size());
      feed(reply);
    } else if (kind == 8) {  // a frame cut short
      feed(Bytes(frame.begin(), frame.begin() + static_cast<long>(rng() % frame.size())));
    } else {  // the connection is lost in the middle of a frame
      feed(filler);
      feed(Bytes(frame.begin(), frame.begin() + 5 + static_cast<long>(rng() % (frame.size() - 6))));
      parser.Reset();
      ++resets_mid_frame;
    }
    if (rng() % 32 == 0) {  // lost connection, after the pending candidates have completed
      feed(filler);
      parser.Reset();
    }
  }
  feed(filler);
  parser.Reset();

  const auto& d = parser.diagnostics();
  ASSERT_EQ(rec.scans.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    ASSERT_EQ(rec.scans[k].ranges_m.size(), scans[expected[k]].size()) << "scan " << k;
    ExpectSameScan(scans[expected[k]], rec.scans[k], 0.01);
  }
  EXPECT_EQ(rec.begun, static_cast<int>(rec.scans.size()) + rec.aborted);
  EXPECT_EQ(d.aborted_scans, rec.aborted);
  EXPECT_EQ(d.scans, static_cast<long>(rec.scans.size()));
  EXPECT_EQ(d.truncated, resets_mid_frame);
  EXPECT_EQ(d.telegrams, d.scans + d.other_telegrams + d.malformed);
  EXPECT_EQ(d.malformed, 0);  // no random candidate passed its CRC with this seed
  // Every byte: garbage, an intact frame, or an ACK/NAK (random 0x06 / 0x15 bytes).
  const long acks = d.other_telegrams - static_cast<long>(rec.telegrams.size());
  for (const std::string& t : rec.telegrams) EXPECT_EQ(t, std::string("\xA0\x00\x10", 3));
  EXPECT_EQ(d.bytes, d.garbage_bytes + intact_bytes + acks);
  EXPECT_GT(d.checksum_errors, 100);
  EXPECT_GT(d.oversized, 10);
  EXPECT_GT(acks, 100);
  EXPECT_GT(rec.aborted, 100);
}


}  // namespace
