/// @file
/// The correlative search: the raster's levels against their definition, the search against a
/// brute-force scoring of every pose of its grid, the true pose found from far away on simulated
/// scans with exact truth, the work bound, and inputs that give nothing to search.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/matching/correlative_search.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap {
namespace {

/// The valid points of a scan of `world` from `T_world_sensor` (sensor frame).
std::vector<Eigen::Vector2d> ScanPoints(const sim::World& world, const Pose2& T_world_sensor,
                                        std::uint64_t seed) {
  static const sim::Simulator simulator(sim::HokuyoUtm30lx());
  const Scan scan = simulator.Simulate(world, T_world_sensor, seed).scan;
  std::vector<Eigen::Vector2d> points;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.valid(i)) points.push_back(scan.Point(i));
  }
  return points;
}

/// The map: the points of scans from `poses`, in the world frame.
std::vector<Eigen::Vector2d> MapPoints(const sim::World& world, const std::vector<Pose2>& poses) {
  std::vector<Eigen::Vector2d> out;
  std::uint64_t seed = 1;
  for (const Pose2& T : poses) {
    for (const Eigen::Vector2d& p : ScanPoints(world, T, seed++)) out.push_back(T * p);
  }
  return out;
}

std::string Describe(const Pose2& T) {
  return std::to_string(T.x()) + " " + std::to_string(T.y()) + " " + std::to_string(T.theta());
}

TEST(LikelihoodRaster, LevelZeroIsTheKernelAndEachLevelTheMaximumOfItsBlock) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 40; ++i) points.emplace_back(u(rng), u(rng));
  const LikelihoodRaster raster(points, 0.05, 0.1, 1024, 5);
  ASSERT_EQ(raster.levels(), 5);
  EXPECT_DOUBLE_EQ(raster.resolution_m(), 0.05);
  // Each point's own cell holds the kernel's peak.
  for (const Eigen::Vector2d& p : points) {
    const auto c = raster.Cell(p);
    EXPECT_EQ(raster.At(0, c.x(), c.y()), 255);
  }
  // A cell farther than 3 sigma (plus the rounding to cell centres) from every point reads 0.
  for (long iy = 0; iy < raster.height(); iy += 7) {
    for (long ix = 0; ix < raster.width(); ix += 7) {
      const Eigen::Vector2d centre =
          raster.origin() + (Eigen::Vector2d(ix, iy).array() + 0.5).matrix() * raster.resolution_m();
      double nearest = 1e9;
      for (const Eigen::Vector2d& p : points) nearest = std::min(nearest, (p - centre).norm());
      if (nearest > 0.3 + 0.05 * std::sqrt(2.0)) {
        EXPECT_EQ(raster.At(0, ix, iy), 0) << ix << " " << iy;
      }
    }
  }
  // Level h: the maximum of level 0 over the 2^h x 2^h cells from the cell (0 outside).
  for (int h = 1; h < raster.levels(); ++h) {
    const long s = 1L << h;
    for (long iy = -2; iy < raster.height() + 2; iy += 5) {
      for (long ix = -2; ix < raster.width() + 2; ix += 5) {
        std::uint8_t expected = 0;
        for (long dy = 0; dy < s; ++dy) {
          for (long dx = 0; dx < s; ++dx) {
            expected = std::max(expected, ix >= 0 && iy >= 0 ? raster.At(0, ix + dx, iy + dy)
                                                             : std::uint8_t{0});
          }
        }
        if (ix < 0 || iy < 0) expected = 0;
        ASSERT_EQ(raster.At(h, ix, iy), expected) << "level " << h << " cell " << ix << " " << iy;
      }
    }
  }
}

TEST(LikelihoodRaster, AWideMapIsRasterisedCoarserWithinItsCellBound) {
  const std::vector<Eigen::Vector2d> points = {{0.0, 0.0}, {500.0, 20.0}};
  const LikelihoodRaster raster(points, 0.05, 0.1, 256, 3);
  EXPECT_LE(raster.width(), 258 + 4);  // the cell bound and the padding of 2^(3-1) cells
  EXPECT_LE(raster.height(), 258 + 4);
  EXPECT_GT(raster.resolution_m(), 1.9);
  EXPECT_EQ(raster.At(0, raster.Cell(points[1]).x(), raster.Cell(points[1]).y()), 255);
}

TEST(LikelihoodRaster, RefusesAResolutionOrSigmaThatIsNotPositiveAndFinite) {
  const std::vector<Eigen::Vector2d> points = {{0.0, 0.0}};
  EXPECT_THROW(LikelihoodRaster(points, 0.0, 0.1, 1024, 3), InvalidArgument);
  EXPECT_THROW(LikelihoodRaster(points, 0.05, std::nan(""), 1024, 3), InvalidArgument);
  EXPECT_THROW(LikelihoodRaster(points, 0.05, 0.1, 1024, 0), InvalidArgument);
  EXPECT_THROW(LikelihoodRaster(points, 0.05, 0.1, 1024, 17), InvalidArgument);
}

// Branch and bound returns the best pose of its grid: the same score as scoring every pose.
TEST(CorrelativeSearch, BranchAndBoundFindsTheBruteForceBest) {
  const sim::World world = sim::LShapedOfficeWorld();
  const Pose2 truth(3.0, 2.0, 0.3);
  const LikelihoodRaster raster(MapPoints(world, {truth}), 0.05, 0.1, 1024, 6);
  CorrelativeSearchParams params;
  params.min_score = 0.01;
  const std::vector<Eigen::Vector2d> points =
      SearchPoints(ScanPoints(world, Pose2(3.2, 1.9, 0.35), 99), params);
  const Pose2 centre(3.0, 2.0, 0.3);
  const SearchWindow window{0.4, 0.08};
  SearchStats stats;
  const std::vector<ScoredPose> best = SearchPoses(raster, points, centre, window, params, 1, &stats);
  ASSERT_EQ(best.size(), 1u);
  EXPECT_FALSE(stats.exhausted);
  // Every pose of the grid, scored directly on level 0.
  const double res = raster.resolution_m();
  const int half_angles = (stats.angles - 1) / 2;
  double r_max = res;
  for (const Eigen::Vector2d& p : points) r_max = std::max(r_max, p.norm());
  const double step_rad = std::acos(1.0 - res * res / (2.0 * r_max * r_max));
  double brute = 0.0;
  const long cells = static_cast<long>(std::ceil(window.linear_m / res));
  for (int a = -half_angles; a <= half_angles; ++a) {
    for (long ox = -cells; ox <= cells; ++ox) {
      for (long oy = -cells; oy <= cells; ++oy) {
        const Pose2 T(centre.x(), centre.y(), centre.theta() + a * step_rad);
        long sum = 0;
        for (const Eigen::Vector2d& p : points) {
          const auto c = raster.Cell(T * p);
          sum += raster.At(0, c.x() + ox, c.y() + oy);
        }
        brute = std::max(brute, static_cast<double>(sum) / (255.0 * static_cast<double>(points.size())));
      }
    }
  }
  EXPECT_DOUBLE_EQ(best[0].score, brute);
  // Far fewer reads than scoring every pose.
  const double every = static_cast<double>(stats.angles) * std::pow(2.0 * static_cast<double>(cells) + 1.0, 2) *
                       static_cast<double>(points.size());
  EXPECT_LT(static_cast<double>(stats.lookups), 0.2 * every) << stats.lookups << " of " << every;
}

// The pose of a scan is found from 1.2 m and 25 degrees away, in three simulated worlds, to
// within a cell and a heading step or two: inside the Ceres refinement's first gate.
TEST(CorrelativeSearch, FindsTheTruePoseFromFarAwayInSimulatedWorlds) {
  struct Case {
    const char* name;
    sim::World world;
    Pose2 truth;
  };
  const std::vector<Case> cases = {
      {"room with boxes", sim::RoomWithBoxesWorld(), Pose2(4.0, 1.5, 0.2)},
      {"L-shaped office", sim::LShapedOfficeWorld(), Pose2(3.0, 2.0, 0.3)},
      {"outdoor", sim::OutdoorWorld(sim::OutdoorWorldParams{}, 3), Pose2(0.0, 0.0, 0.5)},
  };
  for (const Case& c : cases) {
    const std::vector<Pose2> mapped = {c.truth * Pose2(-0.5, 0.0, 0.0), c.truth * Pose2(0.3, 0.2, 0.1)};
    CorrelativeSearchParams params;
    const LikelihoodRaster raster(MapPoints(c.world, mapped), params.resolution_m, params.sigma_m,
                                  params.max_cells_per_side, SearchLevels({1.5, 0.5}, params.resolution_m));
    const std::vector<Eigen::Vector2d> points = SearchPoints(ScanPoints(c.world, c.truth, 42), params);
    const Pose2 guess = c.truth * Pose2(0.9, -0.8, -0.44);
    SearchStats stats;
    const std::vector<ScoredPose> best =
        SearchPoses(raster, points, guess, {1.5, 0.5}, params, 3, &stats);
    ASSERT_FALSE(best.empty()) << c.name;
    const Pose2 error = c.truth.Between(best[0].T_map_sensor);
    EXPECT_LT(error.translation().norm(), 0.1) << c.name << ": " << Describe(best[0].T_map_sensor)
                                               << " score " << best[0].score;
    EXPECT_LT(std::abs(error.theta()), 0.02) << c.name << ": " << Describe(best[0].T_map_sensor);
    EXPECT_GT(best[0].score, 0.5) << c.name;
    EXPECT_FALSE(stats.exhausted) << c.name << ": " << stats.lookups << " reads";
    for (std::size_t k = 1; k < best.size(); ++k) EXPECT_LE(best[k].score, best[k - 1].score);
  }
}

TEST(CorrelativeSearch, StopsAtItsWorkBoundWithTheBestFoundSoFar) {
  const sim::World world = sim::RoomWithBoxesWorld();
  const Pose2 truth(4.0, 1.5, 0.2);
  CorrelativeSearchParams params;
  const LikelihoodRaster raster(MapPoints(world, {truth}), 0.05, 0.1, 1024, 7);
  const std::vector<Eigen::Vector2d> points = SearchPoints(ScanPoints(world, truth, 5), params);
  for (const int bound : {1000, 20000}) {
    params.max_lookups = bound;
    SearchStats stats;
    const std::vector<ScoredPose> best = SearchPoses(raster, points, truth, {1.5, 0.6}, params, 1, &stats);
    EXPECT_TRUE(stats.exhausted) << bound;
    EXPECT_LE(stats.lookups, static_cast<std::size_t>(bound));
    for (const ScoredPose& s : best) EXPECT_GE(s.score, params.min_score);
  }
}

TEST(CorrelativeSearch, NothingToSearchGivesNoPose) {
  CorrelativeSearchParams params;
  const LikelihoodRaster empty({}, 0.05, 0.1, 1024, 4);
  const std::vector<Eigen::Vector2d> points = {{1.0, 0.0}, {0.0, 1.0}, {-1.0, 0.0}};
  EXPECT_TRUE(SearchPoses(empty, points, Pose2(), {0.5, 0.2}, params, 1).empty());
  const LikelihoodRaster raster(points, 0.05, 0.1, 1024, 4);
  EXPECT_TRUE(SearchPoses(raster, {}, Pose2(), {0.5, 0.2}, params, 1).empty());
  EXPECT_TRUE(SearchPoses(raster, points, Pose2(std::nan(""), 0.0, 0.0), {0.5, 0.2}, params, 1).empty());
  // Points beyond any raster (and not finite ones, which SearchPoints drops) read nothing.
  const std::vector<Eigen::Vector2d> far = SearchPoints({{1e12, 0.0}, {std::nan(""), 1.0}}, params);
  EXPECT_EQ(far.size(), 1u);
  EXPECT_TRUE(SearchPoses(raster, far, Pose2(), {0.5, 0.2}, params, 1).empty());
}

TEST(CorrelativeSearch, SearchPointsAreSpacedAndBounded) {
  CorrelativeSearchParams params;
  std::vector<Eigen::Vector2d> line;
  for (int i = 0; i < 2000; ++i) line.emplace_back(0.01 * i, 2.0);
  params.point_spacing_m = 0.1;
  params.max_points = 1000;
  const std::vector<Eigen::Vector2d> spaced = SearchPoints(line, params);
  EXPECT_GE(spaced.size(), 180u);  // every 10th or 11th point, as the sums round
  EXPECT_LE(spaced.size(), 200u);
  for (std::size_t k = 1; k < spaced.size(); ++k) EXPECT_GE((spaced[k] - spaced[k - 1]).norm(), 0.1 - 1e-9);
  params.max_points = 50;
  EXPECT_EQ(SearchPoints(line, params).size(), 50u);
}

TEST(CorrelativeSearch, ParamsValidateNamesEveryBrokenRule) {
  CorrelativeSearchParams params;
  EXPECT_TRUE(params.Validate().empty());
  params.resolution_m = 0.0;
  params.max_window_m = 0.1;  // below min_window_m
  params.min_score = 1.5;
  params.max_lookups = 10;
  const std::vector<Violation> v = params.Validate();
  ASSERT_EQ(v.size(), 4u);
  std::string all;
  for (const Violation& x : v) all += x.field + ";";
  EXPECT_NE(all.find("resolution_m"), std::string::npos) << all;
  EXPECT_NE(all.find("max_window_m"), std::string::npos) << all;
  EXPECT_NE(all.find("min_score"), std::string::npos) << all;
  EXPECT_NE(all.find("max_lookups"), std::string::npos) << all;
}

}  // namespace
}  // namespace navmap
