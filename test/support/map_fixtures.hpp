#pragma once
// Fixtures of the navigation map's tests: a mapper fed by the simulator and IEPF, the map of the
// room-with-boxes world from 300 true poses (built once per test program), synthetic segments.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "navmap/map/nav_map.hpp"
#include "navmap/segmentation/iepf.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::test {

inline sim::SimSensorParams NoiseFree(sim::SimSensorParams p) {
  p.range_noise_m = p.far_range_noise_m = 0.0;
  return p;
}

/// Scans of `world` from `poses` (true poses), segmented by IEPF and inserted.
struct Mapper {
  explicit Mapper(sim::SimSensorParams sensor = sim::SickPls(), MapParams params = {})
      : simulator(sensor), map(params) {}

  InsertStats Insert(const sim::World& world, const Pose2& pose, std::uint64_t seed) {
    last = simulator.Simulate(world, pose, seed);
    segments = segmenter.Run(last.scan).segments;
    return map.Insert(segments, last.scan, pose);
  }
  void InsertAll(const sim::World& world, const std::vector<Pose2>& poses, std::uint64_t seed) {
    for (std::size_t i = 0; i < poses.size(); ++i) Insert(world, poses[i], seed + i);
  }

  sim::Simulator simulator;
  IepfSegmenter segmenter;
  NavMap map;
  sim::SimulatedScan last;
  std::vector<Segment> segments;
};

inline double WallDistance(const sim::Wall& w, const Eigen::Vector2d& p) {
  return sim::detail::PointSegmentDistance(p, w.start, w.end);
}
/// Distance of p from the nearest wall of the world.
inline double NearestWall(const sim::World& world, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const sim::Wall& w : world.walls()) best = std::min(best, WallDistance(w, p));
  return best;
}


/// The map of RoomWithBoxesWorld from 300 true poses (built once).
struct RoomMap {
  sim::World world = sim::RoomWithBoxesWorld();
  std::vector<Pose2> poses = sim::SampleFreePoses(world, 300, 7);
  std::vector<sim::SimulatedScan> scans;
  Mapper mapper;
  RoomMap() {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      mapper.Insert(world, poses[i], 100 + i);
      scans.push_back(mapper.last);
    }
  }
};
inline const RoomMap& Room() {
  static const RoomMap room;
  return room;
}

/// A segment from a to b of 20 points that indexes no beam: the map spreads its points over it.
inline Segment Synthetic(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  Segment s;
  s.line = Line::Through(a, b);
  s.start = a;
  s.end = b;
  s.num_points = 20;
  s.first_beam = s.last_beam = 0;  // the scan has no beams: the map spreads points over it
  return s;
}

}  // namespace navmap::test
