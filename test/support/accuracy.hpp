#pragma once
// Precision and recall of a segmenter against simulated ground truth (Nguyen et al. 2005
// metric, navmap/sim/line_metrics.hpp), over seeded random worlds and the ready-made ones.

#include <cstdint>
#include <string>
#include <vector>

#include "navmap/segmentation/segmenter.hpp"
#include "navmap/sim/line_metrics.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::test {

struct AccuracyCase {
  int random_worlds = 10;      ///< seeded random worlds (seeds 1..N)
  int poses_per_world = 10;    ///< scans per world
  double dropout_probability = 0.002;
  double mixed_pixel_probability = 0.3;
};

/// The worlds used: the three ready-made ones and `random_worlds` seeded random ones.
inline std::vector<sim::World> AccuracyWorlds(int random_worlds) {
  std::vector<sim::World> worlds = {sim::RoomWithBoxesWorld(), sim::LShapedOfficeWorld(),
                                    sim::LongCorridorWorld()};
  for (int w = 1; w <= random_worlds; ++w) {
    worlds.push_back(sim::RandomWorld(sim::RandomWorldParams{}, static_cast<std::uint64_t>(w)));
  }
  return worlds;
}

/// Runs `params` on every simulated scan and accumulates the line matches.
inline sim::LineMatchResult EvaluateAccuracy(const SegmenterParams& params,
                                             sim::SimSensorParams sensor, const AccuracyCase& c,
                                             const sim::LineMatchParams& match = {}) {
  sensor.dropout_probability = c.dropout_probability;
  sensor.mixed_pixel_probability = c.mixed_pixel_probability;
  const sim::Simulator simulator(sensor);
  Segmenter segmenter(params);
  sim::LineMatchResult total;
  int scan_index = 0;
  const std::vector<sim::World> worlds = AccuracyWorlds(c.random_worlds);
  for (std::size_t w = 0; w < worlds.size(); ++w) {
    const auto poses = sim::SampleFreePoses(worlds[w], c.poses_per_world, 500 + w);
    for (const Pose2& pose : poses) {
      const sim::SimulatedScan s = simulator.Simulate(worlds[w], pose, 77 * w + static_cast<std::uint64_t>(scan_index));
      const SegmentationResult r = segmenter.Run(s.scan);
      total.Accumulate(sim::MatchLines(r.segments, s.visible_walls, match), scan_index++);
    }
  }
  return total;
}

}  // namespace navmap::test
