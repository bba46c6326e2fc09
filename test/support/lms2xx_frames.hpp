#pragma once
// What the LMS2xx telegram tests share: simulated and hand-made scans, their telegrams, frames
// built by hand, a recorder of the parser's callbacks, chunked feeding and scan comparison.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/live/lms2xx.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap_test::lms2xx {

using navmap::BeamStatus;
using navmap::Scan;
using navmap::SensorModel;
using navmap::live::EncodeLms2xxMeasurement;
using navmap::live::FrameLms2xxTelegram;
using navmap::live::Lms2xxDirection;
using navmap::live::Lms2xxEncodeParams;
using navmap::live::Lms2xxParser;
using navmap::live::Lms2xxParserParams;
using navmap::live::Lms2xxUnit;
using navmap::live::ScanHeader;
using navmap::live::StreamCallbacks;
using Bytes = std::vector<std::uint8_t>;

using navmap::kDeg;
using navmap::kPi;

inline double UnitM(Lms2xxUnit unit) { return unit == Lms2xxUnit::kCentimetre ? 0.01 : 0.001; }
// Longest range the unit can carry in 13 bits (with a margin), used as the sensor's max range.
inline double MaxRangeM(Lms2xxUnit unit) { return unit == Lms2xxUnit::kCentimetre ? 40.0 : 8.0; }

// A simulated SICK PLS scan (361 beams, 0.5°) of a room, with a few invalid beams.
inline Scan SimulatedScan(Lms2xxUnit unit, std::uint64_t seed) {
  navmap::sim::SimSensorParams p = navmap::sim::SickPls();
  p.max_range_m = MaxRangeM(unit);
  p.dropout_probability = 0.05;
  const navmap::sim::Simulator simulator(p);
  Scan scan =
      simulator.Simulate(navmap::sim::RoomWithBoxesWorld(), navmap::Pose2(5.0, 4.0, 0.3), seed)
          .scan;
  scan.ranges_m[7] = 0.0;  // no return
  scan.ranges_m[9] = std::nan("");
  scan.Classify();
  return scan;
}

// A hand-made scan of `beams` beams centred on the forward axis, `step_rad` apart.
inline Scan MakeScan(int beams, double step_rad, Lms2xxUnit unit, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> r(0.2, MaxRangeM(unit) - 0.5);
  SensorModel sensor;
  sensor.max_range_m = MaxRangeM(unit);
  std::vector<double> ranges(static_cast<std::size_t>(beams));
  for (double& x : ranges) x = r(rng);
  if (beams > 5) {
    ranges[3] = 0.0;                    // no return
    ranges[5] = MaxRangeM(unit) + 1.0;  // beyond max range
  }
  return Scan::FromUniform(-0.5 * (beams - 1) * step_rad, step_rad, ranges, sensor);
}

inline Bytes Encode(const Scan& scan, Lms2xxUnit unit, std::uint8_t status = 0x10) {
  Lms2xxEncodeParams e;
  e.unit = unit;
  e.status = status;
  return EncodeLms2xxMeasurement(scan, e);
}

inline Bytes Cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// A measurement reply built by hand: count word, values, extra bytes, status.
inline Bytes B0Frame(std::uint16_t word, const std::vector<std::uint16_t>& values,
                     Bytes extra = {}) {
  Bytes data{static_cast<std::uint8_t>(word & 0xFF), static_cast<std::uint8_t>(word >> 8)};
  for (std::uint16_t v : values) {
    data.push_back(static_cast<std::uint8_t>(v & 0xFF));
    data.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  data.insert(data.end(), extra.begin(), extra.end());
  data.push_back(0x10);
  return FrameLms2xxTelegram(0x80, 0xB0, data);
}

struct Recorder {
  std::vector<Scan> scans;
  std::vector<ScanHeader> headers;
  std::vector<std::pair<int, double>> beams;  // streamed (index, range)
  int begun = 0, aborted = 0;
  std::vector<std::string> telegrams;
  StreamCallbacks Callbacks() {
    StreamCallbacks cb;
    cb.on_scan_begin = [this](const ScanHeader& h) {
      ++begun;
      headers.push_back(h);
    };
    cb.on_beam = [this](int i, double range_m, double) { beams.emplace_back(i, range_m); };
    cb.on_scan = [this](Scan&& s, const ScanHeader&) { scans.push_back(std::move(s)); };
    cb.on_scan_aborted = [this](const char*) { ++aborted; };
    cb.on_telegram = [this](const std::string& t) { telegrams.push_back(t); };
    return cb;
  }
};

inline Lms2xxParserParams Params(Lms2xxUnit unit = Lms2xxUnit::kCentimetre) {
  Lms2xxParserParams p;
  p.sensor.max_range_m = MaxRangeM(unit);
  return p;
}

inline void FeedChunks(Lms2xxParser& parser, const Bytes& bytes, std::mt19937& rng,
                       unsigned max_chunk) {
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - i, rng() % max_chunk + 1);
    parser.Feed(bytes.data() + i, n);
    i += n;
  }
}

inline void ExpectSameScan(const Scan& sent, const Scan& got, double unit_m) {
  ASSERT_EQ(sent.size(), got.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(sent.valid(i), got.valid(i)) << "beam " << i;
    if (sent.valid(i)) {
      EXPECT_NEAR(sent.ranges_m[i], got.ranges_m[i], unit_m / 2 + 1e-9) << "beam " << i;
    }
    EXPECT_NEAR(sent.angles_rad[i], got.angles_rad[i], 1e-9) << "beam " << i;
  }
}

inline std::string Hex(const Bytes& b) {
  std::string out;
  char buf[4];
  for (std::uint8_t x : b) {
    std::snprintf(buf, sizeof buf, "%02X ", x);
    out += buf;
  }
  if (!out.empty()) out.pop_back();
  return out;
}

}  // namespace navmap_test::lms2xx
