// Tests of negative evidence: beams through map segments and segments contradicted by scans.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "evidence.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/sim/world.hpp"
#include "support/map_fixtures.hpp"

namespace navmap {
namespace {

using test::Mapper;
using test::Synthetic;

// ---- rays through segments ----

TEST(MapEvidence, RayCrossingGivesTheRangeAndThePositionAlongTheSegment) {
  const Eigen::Vector2d o(0.0, 0.0), d(1.0, 0.0);
  double u = -1.0;
  EXPECT_NEAR(map_detail::RayCrossing(o, d, Synthetic({2.0, -1.0}, {2.0, 3.0}), u), 2.0, 1e-12);
  EXPECT_NEAR(u, 0.25, 1e-12);
  EXPECT_LT(map_detail::RayCrossing(o, d, Synthetic({-2.0, -1.0}, {-2.0, 1.0}), u), 0.0);  // behind
  EXPECT_LT(map_detail::RayCrossing(o, d, Synthetic({2.0, 0.5}, {2.0, 1.0}), u), 0.0);  // beside
  EXPECT_LT(map_detail::RayCrossing(o, d, Synthetic({1.0, 0.0}, {3.0, 0.0}), u), 0.0);  // along
}

TEST(MapEvidence, AWellObservedSegmentOutlivesAFewContradictingScans) {
  NavMap map;
  const Segment wall = Synthetic({5.0, 3.5}, {5.0, 5.0});
  for (int i = 0; i < 3; ++i) ASSERT_EQ(map.Insert({wall}, Scan(), Pose2()).skipped, 0);
  ASSERT_EQ(map.segments().size(), 1u);
  ASSERT_EQ(map.segments()[0].observations, 3);
  // Beams from (2, 4.25) through the wall, hitting 3 m beyond it.
  Scan scan;
  scan.sensor.max_range_m = 30.0;
  for (int i = -5; i <= 5; ++i) {
    scan.ranges_m.push_back(6.0);
    scan.angles_rad.push_back(0.01 * i);
    scan.status.push_back(BeamStatus::kValid);
  }
  // A segment goes when more than observations + 1 scans contradict it: here the fifth.
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(map.Insert({}, scan, Pose2(2.0, 4.25, 0.0)).removed, 0) << "scan " << k;
  }
  EXPECT_EQ(map.segments().size(), 1u);
  EXPECT_EQ(map.Insert({}, scan, Pose2(2.0, 4.25, 0.0)).removed, 1);
  EXPECT_TRUE(map.segments().empty());
}

// ---- mapped worlds ----

TEST(NavMap, SegmentsThatBeamsPassThroughAreRemoved) {
  const sim::World world = sim::RoomWithBoxesWorld();
  Mapper m;
  m.Insert(world, Pose2(2.0, 4.5, 0.0), 1);
  const std::size_t real = m.map.segments().size();
  const InsertStats fake = m.map.Insert({Synthetic({5.0, 3.5}, {5.0, 5.0})}, Scan(), Pose2());
  ASSERT_EQ(fake.added, 1);
  int removed = 0;
  for (int i = 0; i < 4; ++i)
    removed +=
        m.Insert(world, Pose2(2.0 + 0.05 * i, 4.5, 0.05 * i), 10 + static_cast<std::uint64_t>(i))
            .removed;
  EXPECT_EQ(removed, 1);
  std::vector<int> near;
  m.map.SegmentsNear({5.0, 4.25}, 0.3, near);
  EXPECT_TRUE(near.empty());
  EXPECT_LE(m.map.segments().size(), real + 2);
}

}  // namespace
}  // namespace navmap
