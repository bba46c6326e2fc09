// The live path, timed: LMDscandata telegrams (CoLa A and B, EncodeLmdScandata) are fed into
// ColaParser the way they come out of a socket, in chunks (one beam's bytes per Feed call, or
// 1460-byte TCP segments); a successive segmenter (LT or SEF) takes every beam as it is handed
// over, and IncrementalMapper takes every completed scan.
//
// Three figures (docs/benchmarks.md, "Live path"):
//  1. Segment latency: for every segment emitted, the time it is returned by Push()/End() minus
//     the time the Feed() call that delivered its last beam's bytes started. The bytes are fed
//     back to back, so this is the CPU latency; a successive segmenter closes a segment only
//     when a later beam (or the scan end) comes, and the "wire" columns add the time the bytes
//     from the end of the segment's last beam (its chunk) to the end of the closing beam (its
//     chunk) take on the wire: 100 Mbit/s Ethernet; and, for information, a 500 kbaud serial
//     line (LMS2xx: 2 bytes per beam, 10 bits per byte, 3 bytes after the last beam).
//  2. Telegram end to pose: the time from the start of the Feed() call that delivers the
//     telegram's last byte to IncrementalMapper::Process() returning (default MapperParams,
//     odometry copied from the log's scan of the same index).
//  3. Throughput (Google Benchmark): CPU time per 1081-beam telegram, parse-only and
//     parse + streaming LT / SEF, and the fraction of one core that 50 telegrams a second take.
//
//   live_bench [--report=all|segments|poses|none] [--passes=N] [--no-bench] [benchmark flags]

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "navmap/live/cola.hpp"
#include "navmap/live/lms2xx.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/segmentation/lt.hpp"
#include "navmap/segmentation/sef.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using navmap::live::ColaProtocol;

constexpr std::size_t kTcpSegmentBytes = 1460;   // Ethernet MSS
constexpr double kEthernetBitsPerUs = 100.0;     // 100 Mbit/s
constexpr double kSerialUsPerByte = 10.0 / 0.5;  // 500 kbaud, 10 bits per byte
constexpr int kSerialBytesPerBeam = 2;           // LMS2xx measured values
constexpr int kSerialTailBytes = 3;              // LMS2xx status byte and CRC after the values
constexpr double kPlsUsPerByte = 10.0 / 0.0384;  // the paper's PLS at 38400 baud

double Us(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

// ---- Data ---------------------------------------------------------------------------------

struct Dataset {
  std::string name;
  std::vector<navmap::Scan> scans;
  std::string missing;  // why it is absent, if it is
};

Dataset ReadLog(const std::string& name, const std::string& path) {
  Dataset d{name, {}, {}};
  try {
    auto reader = navmap::io::OpenLog(path);
    navmap::Scan scan;
    while (reader->Next(scan)) d.scans.push_back(scan);
  } catch (const navmap::Error& e) {
    d.missing = e.what();
  }
  if (d.scans.empty() && d.missing.empty()) d.missing = path + ": no scans";
  return d;
}

// 1081-beam Hokuyo UTM-30LX scans of the L-shaped office (pillars, a partition, an octagonal
// column) from 50 free poses, with the accuracy tests' dropouts and mixed pixels.
Dataset HokuyoOffice() {
  navmap::sim::SimSensorParams sensor = navmap::sim::HokuyoUtm30lx();
  sensor.dropout_probability = 0.002;
  sensor.mixed_pixel_probability = 0.3;
  const navmap::sim::Simulator sim(sensor);
  const navmap::sim::World world = navmap::sim::LShapedOfficeWorld();
  Dataset d{"simulated Hokuyo UTM-30LX, L-shaped office (1081 beams)", {}, {}};
  std::uint64_t seed = 1;
  for (const navmap::Pose2& pose : navmap::sim::SampleFreePoses(world, 50, 7)) {
    d.scans.push_back(sim.Simulate(world, pose, seed).scan);
    d.scans.back().stamp_s = 0.025 * static_cast<double>(seed++);  // 40 Hz
  }
  return d;
}

const Dataset& Hokuyo() {
  static const Dataset d = HokuyoOffice();
  return d;
}
const Dataset& MitCsail() {
  static const Dataset d = ReadLog("mit-csail (real SICK, 361 beams)",
                                   NAVMAP_SHARED_DATA_DIR "/mit-csail/mit-csail.clf");
  return d;
}
const Dataset& Sena() {
  static const Dataset d = ReadLog("SENA, shipped (real SICK, 361 beams)",
                                   NAVMAP_DATA_DIR "/sena_telecom_one_loop.rawlog");
  return d;
}

// ---- Telegrams and chunks -----------------------------------------------------------------

enum class Chunking { kBeam, kTcp };
const char* ToString(Chunking c) { return c == Chunking::kBeam ? "1 beam" : "1460 B"; }

// One encoded telegram and where its bytes are cut into Feed() calls.
struct Telegram {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> beam_end;   // one past the byte at which beam i is handed over
  std::vector<std::size_t> chunk_end;  // one past the last byte of each Feed() chunk
  std::vector<int> chunk_of_beam;      // the chunk that completes beam i
};

// Where the parser hands over each beam: fed byte by byte, beam i comes at byte beam_end[i]-1.
std::vector<std::size_t> BeamEnds(const std::vector<std::uint8_t>& bytes, ColaProtocol protocol) {
  std::vector<std::size_t> ends;
  std::size_t offset = 0;
  navmap::live::ColaParserParams pp;
  pp.protocol = protocol;
  navmap::live::StreamCallbacks cb;
  cb.on_beam = [&](int, double, double) { ends.push_back(offset + 1); };
  navmap::live::ColaParser parser(pp, cb);
  for (; offset < bytes.size(); ++offset) parser.Feed(&bytes[offset], 1);
  return ends;
}

void Cut(Telegram& t, Chunking chunking) {
  t.chunk_end.clear();
  if (chunking == Chunking::kBeam) {
    t.chunk_end = t.beam_end;
    if (t.chunk_end.empty() || t.chunk_end.back() != t.bytes.size()) {
      t.chunk_end.push_back(t.bytes.size());
    }
  } else {
    for (std::size_t end = kTcpSegmentBytes; end < t.bytes.size(); end += kTcpSegmentBytes) {
      t.chunk_end.push_back(end);
    }
    t.chunk_end.push_back(t.bytes.size());
  }
  t.chunk_of_beam.clear();
  for (const std::size_t end : t.beam_end) {
    const auto it = std::lower_bound(t.chunk_end.begin(), t.chunk_end.end(), end);
    t.chunk_of_beam.push_back(static_cast<int>(it - t.chunk_end.begin()));
  }
}

std::vector<Telegram> Encode(const Dataset& d, ColaProtocol protocol, Chunking chunking) {
  std::vector<Telegram> out;
  const double stamp0_s = d.scans.empty() ? 0.0 : d.scans.front().stamp_s;
  std::uint32_t counter = 0;
  for (const navmap::Scan& scan : d.scans) {
    navmap::live::LmdEncodeParams ep;
    ep.protocol = protocol;
    ep.telegram_counter = ep.scan_counter = counter++;
    ep.time_us = static_cast<std::uint32_t>(std::llround((scan.stamp_s - stamp0_s) * 1e6));
    Telegram t;
    t.bytes = navmap::live::EncodeLmdScandata(scan, ep);
    t.beam_end = BeamEnds(t.bytes, protocol);
    Cut(t, chunking);
    out.push_back(std::move(t));
  }
  return out;
}

// Feeds one telegram chunk by chunk; `feed_start[c]` is when the Feed() of chunk c began.
void FeedTelegram(navmap::live::ColaParser& parser, const Telegram& t,
                  std::vector<Clock::time_point>& feed_start) {
  feed_start.resize(t.chunk_end.size());
  std::size_t begin = 0;
  for (std::size_t c = 0; c < t.chunk_end.size(); ++c) {
    feed_start[c] = Clock::now();
    parser.Feed(t.bytes.data() + begin, t.chunk_end[c] - begin);
    begin = t.chunk_end[c];
  }
}

// ---- Statistics ---------------------------------------------------------------------------

struct Percentiles {
  double p50 = 0, p95 = 0, p99 = 0, max = 0;
};

// Nearest-rank percentiles.
Percentiles Summarise(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto rank = [&v](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
  };
  p.p50 = rank(0.50);
  p.p95 = rank(0.95);
  p.p99 = rank(0.99);
  p.max = v.back();
  return p;
}

std::string Row(const Percentiles& p, const char* format = "%.2f") {
  std::string out;
  for (const double v : {p.p50, p.p95, p.p99, p.max}) {
    char buf[32];
    std::snprintf(buf, sizeof buf, format, v);
    out += out.empty() ? buf : std::string(" / ") + buf;
  }
  return out;
}

// "median M, mean A, P % >= 10": of lead times [ms].
std::string LeadRow(const std::vector<double>& lead_ms) {
  if (lead_ms.empty()) return "–";
  double sum = 0.0;
  long early = 0;
  for (const double v : lead_ms) {
    sum += v;
    early += v >= 10.0 ? 1 : 0;
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.0f, %.0f, %.0f %%", Summarise(lead_ms).p50,
                sum / static_cast<double>(lead_ms.size()),
                100.0 * static_cast<double>(early) / static_cast<double>(lead_ms.size()));
  return buf;
}

// ---- 1. Segment latency -------------------------------------------------------------------

struct SegmentLatencies {
  std::vector<double> cpu_us, ethernet_us, serial_us;
  std::vector<double> cpu_at_end_us;  // of the segments closed by the scan end, not a later beam
  // How long before the telegram's end each segment is available over the PLS's 38400 baud
  // line [ms]: the wire time of the LMS2xx bytes after its closing beam, less the CPU latency.
  std::vector<double> pls_lead_ms;
};

// A segment as it came out: its last beam, the beam that closed it, when; at_end: closed by
// End() at the scan's last beam rather than by a beam that broke it.
struct Emitted {
  int last_beam;
  int closing_beam;
  Clock::time_point t;
  bool at_end = false;
};

void Account(const Telegram& t, const std::vector<Emitted>& emitted,
             const std::vector<Clock::time_point>& feed_start, SegmentLatencies& out) {
  for (const Emitted& e : emitted) {
    const auto last_chunk =
        static_cast<std::size_t>(t.chunk_of_beam[static_cast<std::size_t>(e.last_beam)]);
    const double cpu = Us(e.t - feed_start[last_chunk]);
    const bool at_end = e.at_end;
    const std::size_t closing_end = t.chunk_end[static_cast<std::size_t>(
        t.chunk_of_beam[static_cast<std::size_t>(e.closing_beam)])];
    const double wire_bytes = static_cast<double>(closing_end - t.chunk_end[last_chunk]);
    const int serial_bytes = kSerialBytesPerBeam * (e.closing_beam - e.last_beam);
    out.cpu_us.push_back(cpu);
    out.ethernet_us.push_back(cpu + wire_bytes * 8.0 / kEthernetBitsPerUs);
    out.serial_us.push_back(cpu + static_cast<double>(serial_bytes) * kSerialUsPerByte);
    const auto beams = static_cast<int>(t.chunk_of_beam.size());
    const int bytes_after = kSerialBytesPerBeam * (beams - 1 - e.closing_beam) + kSerialTailBytes;
    out.pls_lead_ms.push_back((static_cast<double>(bytes_after) * kPlsUsPerByte - cpu) * 1e-3);
    if (at_end) out.cpu_at_end_us.push_back(cpu);
  }
}

// Parser -> successive segmenter; every telegram `passes` times after one untimed pass.
template <class Segmenter>
SegmentLatencies MeasureSegments(const std::vector<Telegram>& telegrams, ColaProtocol protocol,
                                 const navmap::SensorModel& sensor, int passes) {
  Segmenter segmenter;
  std::vector<Emitted> emitted;
  navmap::live::StreamCallbacks cb;
  int beams = 0;
  cb.on_scan_begin = [&](const navmap::live::ScanHeader& h) {
    segmenter.Begin(h.sensor);
    beams = h.beams;
  };
  // As navmap_live does: the header gives the beam count, so the last beam ends the scan's
  // segmentation at once, before the telegram's tail has arrived.
  cb.on_beam = [&](int i, double range_m, double angle_rad) {
    if (auto s = segmenter.Push(range_m, angle_rad)) {
      emitted.push_back({s->last_beam, i, Clock::now()});
      benchmark::DoNotOptimize(*s);
    }
    if (i + 1 == beams) {
      while (auto s = segmenter.End()) {
        emitted.push_back({s->last_beam, i, Clock::now(), true});
        benchmark::DoNotOptimize(*s);
      }
    }
  };
  navmap::live::ColaParserParams pp;
  pp.protocol = protocol;
  pp.sensor = sensor;
  navmap::live::ColaParser parser(pp, cb);
  SegmentLatencies out;
  std::vector<Clock::time_point> feed_start;
  for (int pass = 0; pass <= passes; ++pass) {
    for (const Telegram& t : telegrams) {
      emitted.clear();
      FeedTelegram(parser, t, feed_start);
      if (pass > 0) Account(t, emitted, feed_start, out);
    }
  }
  return out;
}

void SegmentReport(int passes) {
  std::printf("\n## Segment latency [µs]: median / p95 / p99 / max\n\n");
  std::printf(
      "CPU: segment returned by Push()/End() - start of the Feed() that delivered its "
      "last beam (bytes back to back).\n");
  std::printf(
      "Ethernet: CPU + wire time (100 Mbit/s) of the bytes from the segment's last beam "
      "(its chunk) to the closing beam (its chunk).\n");
  std::printf(
      "Serial: CPU + 500 kbaud time of the LMS2xx bytes between them (2 B/beam, 10 bit/B; "
      "3 B after the last beam).\n");
  std::printf("At scan end: CPU latency of the segments closed by the end of the scan alone.\n");
  std::printf(
      "PLS lead [ms]: how long before its telegram has ended a segment is available over the "
      "paper's 38400 baud PLS line: median, mean, share of the segments at least 10 ms early "
      "(batch segmentation has none before the end).\n\n");
  std::printf(
      "| data | seg | CoLa | chunk | segments (at scan end) | CPU | Ethernet | serial "
      "| CPU at scan end | PLS lead [ms] |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Dataset* d : {&Hokuyo(), &MitCsail(), &Sena()}) {
    if (d->scans.empty()) {
      std::printf("| %s | skipped: %s |\n", d->name.c_str(), d->missing.c_str());
      continue;
    }
    const int n = d == &Hokuyo() ? 20 * passes : passes;
    for (const ColaProtocol protocol : {ColaProtocol::kColaB, ColaProtocol::kColaA}) {
      for (const Chunking chunking : {Chunking::kBeam, Chunking::kTcp}) {
        const std::vector<Telegram> telegrams = Encode(*d, protocol, chunking);
        const navmap::SensorModel& sensor = d->scans.front().sensor;
        for (const bool lt : {true, false}) {
          const SegmentLatencies r =
              lt ? MeasureSegments<navmap::LtSegmenter>(telegrams, protocol, sensor, n)
                 : MeasureSegments<navmap::SefSegmenter>(telegrams, protocol, sensor, n);
          // The serial view needs beams that come one by one, as they do over CoLa B.
          const bool serial = protocol == ColaProtocol::kColaB && chunking == Chunking::kBeam;
          std::printf("| %s | %s | %s | %s | %zu (%zu) | %s | %s | %s | %s | %s |\n",
                      d->name.c_str(), lt ? "LT" : "SEF", navmap::live::ToString(protocol),
                      ToString(chunking), r.cpu_us.size(), r.cpu_at_end_us.size(),
                      Row(Summarise(r.cpu_us)).c_str(), Row(Summarise(r.ethernet_us)).c_str(),
                      serial ? Row(Summarise(r.serial_us), "%.0f").c_str() : "–",
                      Row(Summarise(r.cpu_at_end_us)).c_str(),
                      serial ? LeadRow(r.pls_lead_ms).c_str() : "–");
        }
      }
    }
  }
}

// ---- 2. Telegram end to corrected pose ----------------------------------------------------

struct PoseLatencies {
  std::vector<double> total_us, process_us;
  long scans = 0;
};

// Parser -> IncrementalMapper (default params) over the whole log, once.
PoseLatencies MeasurePoses(const Dataset& d, const std::vector<Telegram>& telegrams,
                           ColaProtocol protocol) {
  navmap::IncrementalMapper mapper;
  PoseLatencies out;
  std::size_t index = 0;
  std::vector<Clock::time_point> feed_start;
  navmap::live::StreamCallbacks cb;
  cb.on_scan = [&](navmap::Scan&& scan, const navmap::live::ScanHeader&) {
    scan.T_odom_robot = d.scans[index].T_odom_robot;  // the telegram carries no odometry
    const Clock::time_point t0 = Clock::now();
    const navmap::StepResult step = mapper.Process(scan);
    const Clock::time_point t1 = Clock::now();
    benchmark::DoNotOptimize(step);
    out.total_us.push_back(Us(t1 - feed_start.back()));  // the last chunk ends the telegram
    out.process_us.push_back(Us(t1 - t0));
    ++out.scans;
  };
  navmap::live::ColaParserParams pp;
  pp.protocol = protocol;
  pp.sensor = d.scans.front().sensor;
  pp.T_robot_sensor = d.scans.front().T_robot_sensor;
  navmap::live::ColaParser parser(pp, cb);
  for (index = 0; index < telegrams.size(); ++index)
    FeedTelegram(parser, telegrams[index], feed_start);
  return out;
}

void PoseReport() {
  std::printf("\n## Telegram end to corrected pose [ms]: median / p95 / p99 / max\n\n");
  std::printf(
      "From the start of the Feed() that delivers the telegram's last byte to "
      "IncrementalMapper::Process() returning; Process alone in the last column.\n\n");
  std::printf("| data | CoLa | chunk | scans | end to pose | Process() alone |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const Dataset* d : {&MitCsail(), &Sena()}) {
    if (d->scans.empty()) {
      std::printf("| %s | skipped: %s |\n", d->name.c_str(), d->missing.c_str());
      continue;
    }
    for (const ColaProtocol protocol : {ColaProtocol::kColaB, ColaProtocol::kColaA}) {
      for (const Chunking chunking : {Chunking::kTcp, Chunking::kBeam}) {
        const PoseLatencies r = MeasurePoses(*d, Encode(*d, protocol, chunking), protocol);
        const auto ms = [](std::vector<double> v) {
          for (double& x : v) x *= 1e-3;
          return Row(Summarise(std::move(v)), "%.3f");
        };
        std::printf("| %s | %s | %s | %ld of %zu | %s | %s |\n", d->name.c_str(),
                    navmap::live::ToString(protocol), ToString(chunking), r.scans, d->scans.size(),
                    ms(r.total_us).c_str(), ms(r.process_us).c_str());
      }
    }
  }
}

// ---- 3. Throughput (Google Benchmark) -----------------------------------------------------

enum class Stream { kNone, kLt, kSef };

const std::vector<Telegram>& HokuyoTelegrams(ColaProtocol protocol, Chunking chunking) {
  static const std::vector<Telegram> t[2][2] = {
      {Encode(Hokuyo(), ColaProtocol::kColaA, Chunking::kBeam),
       Encode(Hokuyo(), ColaProtocol::kColaA, Chunking::kTcp)},
      {Encode(Hokuyo(), ColaProtocol::kColaB, Chunking::kBeam),
       Encode(Hokuyo(), ColaProtocol::kColaB, Chunking::kTcp)}};
  return t[protocol == ColaProtocol::kColaB][chunking == Chunking::kTcp];
}

navmap::live::StreamCallbacks StreamTo(Stream stream, navmap::LtSegmenter& lt,
                                       navmap::SefSegmenter& sef, long& segments) {
  navmap::live::StreamCallbacks cb;
  const auto count = [&segments](std::optional<navmap::Segment> s) {
    if (!s) return;
    benchmark::DoNotOptimize(*s);
    ++segments;
  };
  if (stream == Stream::kLt) {
    cb.on_scan_begin = [&lt](const navmap::live::ScanHeader& h) { lt.Begin(h.sensor); };
    cb.on_beam = [&lt, count](int, double r, double a) { count(lt.Push(r, a)); };
  } else if (stream == Stream::kSef) {
    cb.on_scan_begin = [&sef](const navmap::live::ScanHeader& h) { sef.Begin(h.sensor); };
    cb.on_beam = [&sef, count](int, double r, double a) { count(sef.Push(r, a)); };
  }
  cb.on_scan = [stream, &lt, &sef, count](navmap::Scan&& scan, const navmap::live::ScanHeader&) {
    if (stream == Stream::kLt) {
      while (auto s = lt.End()) count(s);
    }
    if (stream == Stream::kSef) {
      while (auto s = sef.End()) count(s);
    }
    benchmark::DoNotOptimize(scan.ranges_m.data());
  };
  return cb;
}

// Each iteration feeds one 1081-beam telegram, cycling through the simulated scans.
void BM_Telegram1081(benchmark::State& state, ColaProtocol protocol, Chunking chunking,
                     Stream stream) {
  const std::vector<Telegram>& telegrams = HokuyoTelegrams(protocol, chunking);
  navmap::LtSegmenter lt;
  navmap::SefSegmenter sef;
  long segments = 0;
  navmap::live::ColaParserParams pp;
  pp.protocol = protocol;
  pp.sensor = Hokuyo().scans.front().sensor;
  navmap::live::ColaParser parser(pp, StreamTo(stream, lt, sef, segments));
  std::size_t i = 0;
  for (auto _ : state) {
    const Telegram& t = telegrams[i];
    std::size_t begin = 0;
    for (const std::size_t end : t.chunk_end) {
      parser.Feed(t.bytes.data() + begin, end - begin);
      begin = end;
    }
    if (++i == telegrams.size()) i = 0;
  }
  if (parser.diagnostics().scans != static_cast<long>(state.iterations())) {
    state.SkipWithError("a telegram did not parse");
  }
  const auto iterations = static_cast<double>(state.iterations());
  state.counters["bytes/scan"] = static_cast<double>(parser.diagnostics().bytes) / iterations;
  state.counters["segments/scan"] = static_cast<double>(segments) / iterations;
  // CPU time x 50: the CPU seconds that one second of telegrams at 50 Hz takes (printed with
  // an "s" unit; 1 ms = 0.1 % of one core).
  state.counters["cpu@50Hz"] = benchmark::Counter(
      1.0 / 50.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

#define NAVMAP_LIVE_BENCH(name, protocol, chunking, stream)                            \
  BENCHMARK_CAPTURE(BM_Telegram1081, name, ColaProtocol::protocol, Chunking::chunking, \
                    Stream::stream)
NAVMAP_LIVE_BENCH(cola_b_tcp_parse_only, kColaB, kTcp, kNone);
NAVMAP_LIVE_BENCH(cola_b_tcp_lt, kColaB, kTcp, kLt);
NAVMAP_LIVE_BENCH(cola_b_tcp_sef, kColaB, kTcp, kSef);
NAVMAP_LIVE_BENCH(cola_a_tcp_parse_only, kColaA, kTcp, kNone);
NAVMAP_LIVE_BENCH(cola_a_tcp_lt, kColaA, kTcp, kLt);
NAVMAP_LIVE_BENCH(cola_a_tcp_sef, kColaA, kTcp, kSef);
NAVMAP_LIVE_BENCH(cola_b_beam_parse_only, kColaB, kBeam, kNone);
NAVMAP_LIVE_BENCH(cola_b_beam_lt, kColaB, kBeam, kLt);
NAVMAP_LIVE_BENCH(cola_a_beam_parse_only, kColaA, kBeam, kNone);
NAVMAP_LIVE_BENCH(cola_a_beam_lt, kColaA, kBeam, kLt);
#undef NAVMAP_LIVE_BENCH

// The serial path: each iteration feeds one 361-beam LMS2xx measured-value telegram (cm) of the
// shipped SENA log, whole, with or without a streaming LT.
void BM_Lms2xx361(benchmark::State& state, Stream stream) {
  static const std::vector<std::vector<std::uint8_t>> telegrams = [] {
    std::vector<std::vector<std::uint8_t>> out;
    for (const navmap::Scan& s : Sena().scans) {
      out.push_back(navmap::live::EncodeLms2xxMeasurement(s, navmap::live::Lms2xxEncodeParams{}));
    }
    return out;
  }();
  navmap::LtSegmenter lt;
  navmap::SefSegmenter sef;
  long segments = 0;
  navmap::live::Lms2xxParserParams pp;
  pp.sensor = Sena().scans.front().sensor;
  navmap::live::Lms2xxParser parser(pp, StreamTo(stream, lt, sef, segments));
  std::size_t i = 0;
  for (auto _ : state) {
    parser.Feed(telegrams[i].data(), telegrams[i].size());
    if (++i == telegrams.size()) i = 0;
  }
  if (parser.diagnostics().scans != static_cast<long>(state.iterations())) {
    state.SkipWithError("a telegram did not parse");
  }
  state.counters["segments/scan"] =
      static_cast<double>(segments) / static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(BM_Lms2xx361, parse_only, Stream::kNone);
BENCHMARK_CAPTURE(BM_Lms2xx361, lt, Stream::kLt);

// ---- main ---------------------------------------------------------------------------------

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

double ClockCostNs() {
  constexpr int kCalls = 1000000;
  const Clock::time_point t0 = Clock::now();
  for (int i = 0; i < kCalls; ++i) benchmark::DoNotOptimize(Clock::now());
  return Us(Clock::now() - t0) * 1e3 / kCalls;
}

struct Options {
  std::string report = "all";
  int passes = 5;
  bool bench = true;
};

// Takes our flags out of argv, leaving Google Benchmark's.
Options ParseOptions(int& argc, char** argv) {
  Options o;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--report=", 0) == 0)
      o.report = a.substr(9);
    else if (a.rfind("--passes=", 0) == 0)
      o.passes = std::max(1, std::atoi(a.c_str() + 9));
    else if (a == "--no-bench")
      o.bench = false;
    else
      argv[kept++] = argv[i];
  }
  argc = kept;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = ParseOptions(argc, argv);
  if (o.report != "none") {
    std::printf("live_bench: load average %s; steady_clock::now() costs %.1f ns\n",
                LoadAverage().c_str(), ClockCostNs());
    if (o.report == "all" || o.report == "segments") SegmentReport(o.passes);
    if (o.report == "all" || o.report == "poses") PoseReport();
    std::printf("\nload average after the report: %s\n\n", LoadAverage().c_str());
    std::fflush(stdout);
  }
  if (!o.bench) return 0;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
