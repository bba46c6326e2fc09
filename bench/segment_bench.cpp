// Segmentation speed: real 361-beam SICK scans (the embedded MRPT log and, when ../shared is
// present, mit-csail) and simulated 1081-beam Hokuyo scans. Each iteration segments one scan
// (pre-processing, segmentation and refit: the paper's t_total), cycling through the log.
//
// Each log also has a "pass" benchmark, the physical limit: one pass over the same scans that
// turns the valid ranges into x, y (cos/sin table cached and checked against the scan's angles,
// as the pre-processor does) and accumulates the least-squares sums n, Σx, Σy, Σxx, Σyy, Σxy.
// Every segmenter has to do at least this much. After the runs a table gives each segmenter's
// time as a multiple of the pass's (the lowest time of each benchmark, over repetitions).

#include <benchmark/benchmark.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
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

/// The least-squares sums of a scan's valid points.
struct Sums {
  double n = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
};

/// The physical limit: ranges to points and their sums, in one pass. The cos/sin table is kept
/// while the scans' angles have its bits (checked in the same pass, as ScanPreprocessor does).
class PhysicalLimit {
 public:
  Sums Run(const navmap::Scan& scan) {
    if (scan.angles_rad.size() == angles_.size()) {
      Sums s;
      if (Pass(scan, true, s)) return s;
    }
    angles_ = scan.angles_rad;
    cos_sin_.resize(angles_.size());
    for (std::size_t i = 0; i < angles_.size(); ++i) {
      cos_sin_[i] = {std::cos(angles_[i]), std::sin(angles_[i])};
    }
    Sums s;
    Pass(scan, false, s);
    return s;
  }

 private:
  // The sums; with `check`, false if the scan's angles differ from the table's.
  bool Pass(const navmap::Scan& scan, bool check, Sums& out) const {
    const std::size_t n = scan.size();
    const double* r = scan.ranges_m.data();
    const navmap::BeamStatus* status = scan.status.data();
    const double* angles = scan.angles_rad.data();
    const Eigen::Vector2d* cs = cos_sin_.data();
    Eigen::Vector2d s = Eigen::Vector2d::Zero(), ss = Eigen::Vector2d::Zero();
    double sxy = 0.0, count = 0.0;
    std::uint64_t differ = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const bool valid = status[i] == navmap::BeamStatus::kValid;
      const Eigen::Vector2d p = (valid ? r[i] : 0.0) * cs[i];
      s += p;
      ss += p.cwiseProduct(p);
      sxy += p.x() * p.y();
      count += valid ? 1.0 : 0.0;
      if (check) differ |= Bits(angles[i]) ^ Bits(angles_[i]);
    }
    out = {count, s.x(), s.y(), ss.x(), ss.y(), sxy};
    return differ == 0;
  }
  static std::uint64_t Bits(double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  }

  std::vector<double> angles_;
  std::vector<Eigen::Vector2d> cos_sin_;
};

void Pass(benchmark::State& state, const std::vector<navmap::Scan>& scans) {
  if (scans.empty()) {
    state.SkipWithError("log not available");
    return;
  }
  PhysicalLimit pass;
  std::size_t i = 0;
  for (auto _ : state) {
    Sums s = pass.Run(scans[i]);
    benchmark::DoNotOptimize(s);
    if (++i == scans.size()) i = 0;
  }
  state.counters["beams"] = static_cast<double>(scans.front().size());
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
void BM_Sena361_pass(benchmark::State& s) { Pass(s, Sena()); }
void BM_MitCsail361_pass(benchmark::State& s) { Pass(s, MitCsail()); }
void BM_Hokuyo1081_pass(benchmark::State& s) { Pass(s, Hokuyo()); }

/// The console report, and the lowest CPU time per iteration [µs] of each benchmark.
class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred || r.run_type != Run::RT_Iteration) continue;
      const double us = r.GetAdjustedCPUTime() * ToMicroseconds(r.time_unit);
      std::string name = r.run_name.function_name;  // "BM_MitCsail361/lt", "BM_MitCsail361_pass"
      if (!r.run_name.args.empty()) name += "/" + r.run_name.args;
      const auto it = best_us_.find(name);
      if (it == best_us_.end() || us < it->second) best_us_[name] = us;
    }
  }
  /// Each segmenter as a multiple of its log's pass, for the logs that have both.
  void PrintMultiples() const {
    bool header = false;
    for (const char* log : {"BM_Sena361", "BM_MitCsail361", "BM_Hokuyo1081"}) {
      const auto pass = best_us_.find(std::string(log) + "_pass");
      if (pass == best_us_.end() || !(pass->second > 0.0)) continue;
      if (!header) {
        std::printf("\n%-16s %10s  %-18s %-18s %-18s\n", "log", "pass [us]", "SEF [us] (x pass)",
                    "LT [us] (x pass)", "IEPF [us] (x pass)");
        header = true;
      }
      std::printf("%-16s %10.3f", log + 3, pass->second);
      for (const char* alg : {"sef", "lt", "iepf"}) {
        const auto it = best_us_.find(std::string(log) + "/" + alg);
        if (it == best_us_.end()) {
          std::printf("  %-18s", "-");
        } else {
          char cell[32];
          std::snprintf(cell, sizeof cell, "%.3f (%.1fx)", it->second, it->second / pass->second);
          std::printf("  %-18s", cell);
        }
      }
      std::printf("\n");
    }
  }

 private:
  static double ToMicroseconds(benchmark::TimeUnit unit) {
    switch (unit) {
      case benchmark::kNanosecond: return 1e-3;
      case benchmark::kMicrosecond: return 1.0;
      case benchmark::kMillisecond: return 1e3;
      case benchmark::kSecond: return 1e6;
    }
    return 1.0;
  }
  std::map<std::string, double> best_us_;
};

}  // namespace

BENCHMARK(BM_Sena361_pass);
BENCHMARK_CAPTURE(BM_Sena361, sef, navmap::Algorithm::kSef);
BENCHMARK_CAPTURE(BM_Sena361, lt, navmap::Algorithm::kLt);
BENCHMARK_CAPTURE(BM_Sena361, iepf, navmap::Algorithm::kIepf);
BENCHMARK(BM_MitCsail361_pass);
BENCHMARK_CAPTURE(BM_MitCsail361, sef, navmap::Algorithm::kSef);
BENCHMARK_CAPTURE(BM_MitCsail361, lt, navmap::Algorithm::kLt);
BENCHMARK_CAPTURE(BM_MitCsail361, iepf, navmap::Algorithm::kIepf);
BENCHMARK(BM_Hokuyo1081_pass);
BENCHMARK_CAPTURE(BM_Hokuyo1081, sef, navmap::Algorithm::kSef);
BENCHMARK_CAPTURE(BM_Hokuyo1081, lt, navmap::Algorithm::kLt);
BENCHMARK_CAPTURE(BM_Hokuyo1081, iepf, navmap::Algorithm::kIepf);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintMultiples();
  benchmark::Shutdown();
  return 0;
}
