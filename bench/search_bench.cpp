// The correlative search's cost (correlative_search.hpp), in its two parts: building the
// multi-resolution raster of the map's points over the region a scan can reach, and the branch
// and bound over the window. Simulated Hokuyo UTM-30LX scans (1081 beams, 30 m) in the room with
// boxes (short ranges), the L-shaped office and the sparse outdoor world (trunks and poles,
// buildings 20-50 m away); the map is the points of two earlier scans; windows from a small
// one (0.3 m, 0.1 rad: a turn with odometry) to the largest (2 m, 0.8 rad).

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "navmap/matching/correlative_search.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace {

struct Case {
  std::vector<Eigen::Vector2d> map_points;  ///< map frame
  std::vector<Eigen::Vector2d> scan_points; ///< sensor frame, SearchPoints of the scan
  navmap::Pose2 guess;                      ///< the window's centre
};

std::vector<Eigen::Vector2d> Points(const navmap::sim::World& world, const navmap::Pose2& T,
                                    std::uint64_t seed) {
  static const navmap::sim::Simulator simulator(navmap::sim::HokuyoUtm30lx());
  const navmap::Scan scan = simulator.Simulate(world, T, seed).scan;
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.valid(i)) out.push_back(scan.Point(i));
  }
  return out;
}

const Case& CaseOf(int world) {
  static std::vector<Case> cases;
  if (cases.empty()) {
    const std::vector<std::pair<navmap::sim::World, navmap::Pose2>> worlds = {
        {navmap::sim::RoomWithBoxesWorld(), navmap::Pose2(4.0, 1.5, 0.2)},
        {navmap::sim::LShapedOfficeWorld(), navmap::Pose2(3.0, 2.0, 0.3)},
        {navmap::sim::OutdoorWorld(navmap::sim::OutdoorWorldParams{}, 3), navmap::Pose2(0.0, 0.0, 0.5)}};
    for (const auto& [w, truth] : worlds) {
      Case c;
      std::uint64_t seed = 1;
      for (const navmap::Pose2& T : {truth * navmap::Pose2(-0.5, 0.0, 0.0), truth * navmap::Pose2(0.3, 0.2, 0.1)}) {
        for (const Eigen::Vector2d& p : Points(w, T, seed++)) c.map_points.push_back(T * p);
      }
      c.scan_points = navmap::SearchPoints(Points(w, truth, 42), navmap::CorrelativeSearchParams{});
      c.guess = truth * navmap::Pose2(0.2, -0.15, -0.05);
      cases.push_back(std::move(c));
    }
  }
  return cases[static_cast<std::size_t>(world)];
}

const char* kWorlds[] = {"room", "office", "outdoor"};

navmap::SearchWindow WindowOf(int k) {
  return k == 0 ? navmap::SearchWindow{0.3, 0.1} : k == 1 ? navmap::SearchWindow{1.0, 0.4}
                                                          : navmap::SearchWindow{2.0, 0.8};
}

void BM_Raster(benchmark::State& state) {
  const Case& c = CaseOf(static_cast<int>(state.range(0)));
  const navmap::SearchWindow window = WindowOf(static_cast<int>(state.range(1)));
  const navmap::CorrelativeSearchParams p;
  const Eigen::AlignedBox2d region = navmap::SearchRegion(c.scan_points, c.guess, window);
  for (auto _ : state) {
    const navmap::LikelihoodRaster raster(c.map_points, region, p.resolution_m, p.sigma_m,
                                          p.max_cells_per_side, navmap::SearchLevels(window, p.resolution_m));
    benchmark::DoNotOptimize(raster.At(0, 0, 0));
  }
  state.SetLabel(std::string(kWorlds[state.range(0)]));
}

void BM_Search(benchmark::State& state) {
  const Case& c = CaseOf(static_cast<int>(state.range(0)));
  const navmap::SearchWindow window = WindowOf(static_cast<int>(state.range(1)));
  const navmap::CorrelativeSearchParams p;
  const navmap::LikelihoodRaster raster(c.map_points, navmap::SearchRegion(c.scan_points, c.guess, window),
                                        p.resolution_m, p.sigma_m, p.max_cells_per_side,
                                        navmap::SearchLevels(window, p.resolution_m));
  navmap::SearchStats stats;
  for (auto _ : state) {
    const auto best = navmap::SearchPoses(raster, c.scan_points, c.guess, window, p, 1, &stats);
    benchmark::DoNotOptimize(best.data());
  }
  state.counters["lookups"] = static_cast<double>(stats.lookups);
  state.counters["angles"] = stats.angles;
  state.SetLabel(std::string(kWorlds[state.range(0)]) + (stats.exhausted ? ", exhausted" : ""));
}

}  // namespace

// Args: world (0 room, 1 office, 2 outdoor), window (0: 0.3 m / 0.1 rad, 1: 1 m / 0.4 rad,
// 2: 2 m / 0.8 rad).
BENCHMARK(BM_Raster)->ArgsProduct({{0, 1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Search)->ArgsProduct({{0, 1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
