// Segmentation speed: real 361-beam SICK scans (the embedded MRPT log and, when ../shared is
// present, mit-csail) and simulated 1081-beam Hokuyo scans. Each iteration segments one scan
// (pre-processing, segmentation and refit: the paper's t_total), cycling through the log.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace {

std::vector<navmap::Scan> ReadAll(const std::string& path) {
  std::vector<navmap::Scan> scans;
  try {
    auto reader = navmap::io::OpenLog(path);
    navmap::Scan scan;
    while (reader->Next(scan)) scans.push_back(scan);
  } catch (const navmap::Error&) {
    // absent optional data: the benchmark reports it
  }
  return scans;
}

const std::vector<navmap::Scan>& Sena() {
  static const auto scans = ReadAll(NAVMAP_DATA_DIR "/sena_telecom_one_loop.rawlog");
  return scans;
}
const std::vector<navmap::Scan>& MitCsail() {
  static const auto scans = ReadAll(NAVMAP_SHARED_DATA_DIR "/mit-csail/mit-csail.clf");
  return scans;
}
const std::vector<navmap::Scan>& Hokuyo() {
  static const auto scans = [] {
    std::vector<navmap::Scan> out;
    const navmap::sim::Simulator sim(navmap::sim::HokuyoUtm30lx());
    for (std::uint64_t w = 1; w <= 10; ++w) {
      const auto world = navmap::sim::RandomWorld(navmap::sim::RandomWorldParams{}, w);
      for (const auto& pose : navmap::sim::SampleFreePoses(world, 20, w)) {
        out.push_back(sim.Simulate(world, pose, w).scan);
      }
    }
    return out;
  }();
  return scans;
}

void Run(benchmark::State& state, const std::vector<navmap::Scan>& scans, navmap::Algorithm a) {
  if (scans.empty()) {
    state.SkipWithError("log not available");
    return;
  }
  navmap::SegmenterParams p;
  p.algorithm = a;
  navmap::Segmenter seg(p);
  navmap::SegmentationResult result;
  std::size_t i = 0;
  long segments = 0;
  for (auto _ : state) {
    seg.Run(scans[i], result);
    benchmark::DoNotOptimize(result.segments.data());
    segments += static_cast<long>(result.segments.size());
    if (++i == scans.size()) i = 0;
  }
  state.counters["segments/scan"] =
      static_cast<double>(segments) / static_cast<double>(state.iterations());
  state.counters["beams"] = static_cast<double>(scans.front().size());
}

void BM_Sena361(benchmark::State& s, navmap::Algorithm a) { Run(s, Sena(), a); }
void BM_MitCsail361(benchmark::State& s, navmap::Algorithm a) { Run(s, MitCsail(), a); }
void BM_Hokuyo1081(benchmark::State& s, navmap::Algorithm a) { Run(s, Hokuyo(), a); }

}  // namespace

BENCHMARK_CAPTURE(BM_Sena361, sef, navmap::Algorithm::kSef);
BENCHMARK_CAPTURE(BM_Sena361, lt, navmap::Algorithm::kLt);
BENCHMARK_CAPTURE(BM_Sena361, iepf, navmap::Algorithm::kIepf);
BENCHMARK_CAPTURE(BM_MitCsail361, sef, navmap::Algorithm::kSef);
BENCHMARK_CAPTURE(BM_MitCsail361, lt, navmap::Algorithm::kLt);
BENCHMARK_CAPTURE(BM_MitCsail361, iepf, navmap::Algorithm::kIepf);
BENCHMARK_CAPTURE(BM_Hokuyo1081, sef, navmap::Algorithm::kSef);
BENCHMARK_CAPTURE(BM_Hokuyo1081, lt, navmap::Algorithm::kLt);
BENCHMARK_CAPTURE(BM_Hokuyo1081, iepf, navmap::Algorithm::kIepf);

BENCHMARK_MAIN();
