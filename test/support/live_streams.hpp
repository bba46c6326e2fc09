#pragma once
// Helpers of the live parsers' hostile-input tests (live_resync_test.cpp, live_limits_test.cpp).

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/live/cola.hpp"
#include "navmap/live/lms2xx.hpp"

namespace navmap_test {

using navmap::Scan;
using navmap::live::ColaParser;
using navmap::live::ColaParserParams;
using navmap::live::ColaProtocol;
using navmap::live::Lms2xxParser;
using navmap::live::Lms2xxParserParams;
using Bytes = std::vector<std::uint8_t>;
using SteadyClock = std::chrono::steady_clock;

using navmap::kPi;

// The 8 bytes of ../shared/repro/colab_resync_pattern_64KiB.bin, repeated: every 8 bytes a
// CoLa B header with a 1 MiB length (the default limit), which swallows the next 131072 headers.
inline Bytes ColaBResyncPattern(std::size_t bytes) {
  const std::uint8_t unit[8] = {0x02, 0x02, 0x02, 0x02, 0x00, 0x10, 0x00, 0x00};
  Bytes out(bytes);
  for (std::size_t i = 0; i < bytes; ++i) out[i] = unit[i % 8];
  return out;
}

struct Counts {
  int scans = 0, begun = 0, aborted = 0;
  std::vector<Scan> got;
  navmap::live::StreamCallbacks Callbacks() {
    navmap::live::StreamCallbacks cb;
    cb.on_scan_begin = [this](const navmap::live::ScanHeader&) { ++begun; };
    cb.on_scan_aborted = [this](const char*) { ++aborted; };
    cb.on_scan = [this](Scan&& s, const navmap::live::ScanHeader&) {
      ++scans;
      got.push_back(std::move(s));
    };
    return cb;
  }
};

// Feeds `bytes` in 4 KiB chunks (as navmap_live reads them); returns the seconds it took.
template <typename Parser>
double FeedTimed(Parser& parser, const Bytes& bytes) {
  const auto t0 = SteadyClock::now();
  for (std::size_t i = 0; i < bytes.size(); i += 4096)
    parser.Feed(bytes.data() + i, std::min<std::size_t>(4096, bytes.size() - i));
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

inline Scan SomeScan(int beams) {
  navmap::SensorModel sensor;
  sensor.max_range_m = 40.0;
  std::vector<double> ranges(static_cast<std::size_t>(beams));
  for (std::size_t i = 0; i < ranges.size(); ++i) ranges[i] = 1.0 + 0.01 * static_cast<double>(i);
  return Scan::FromUniform(-kPi / 2, kPi / 360, ranges, sensor);
}

inline Bytes EncodeCola(const Scan& scan, ColaProtocol protocol) {
  navmap::live::LmdEncodeParams e;
  e.protocol = protocol;
  return navmap::live::EncodeLmdScandata(scan, e);
}

}  // namespace navmap_test
