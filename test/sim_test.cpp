// Tests of the polygonal world and the scan simulator (line_metrics_test.cpp: the metric).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::sim {
namespace {

World Rectangle(double w, double h) {
  World world;
  world.AddRoom({{0, 0}, {w, 0}, {w, h}, {0, h}});  // walls 0 south, 1 east, 2 north, 3 west
  return world;
}

SimSensorParams NoiseFree(SimSensorParams p) {
  p.range_noise_m = p.far_range_noise_m = 0.0;
  return p;
}

/// The world moved by T_new_old (rooms and obstacles only).
World Moved(const World& world, const Pose2& T_new_old) {
  const auto move = [&](std::vector<Eigen::Vector2d> poly) {
    for (auto& v : poly) v = T_new_old * v;
    return poly;
  };
  World out;
  for (const auto& room : world.rooms()) out.AddRoom(move(room));
  for (const auto& obstacle : world.obstacles()) out.AddObstacle(move(obstacle));
  return out;
}

/// Brute force: the range of the nearest wall along the ray, world frame, every wall tested.
double NearestHit(const World& world, const Eigen::Vector2d& origin, double heading_rad) {
  const Eigen::Vector2d d(std::cos(heading_rad), std::sin(heading_rad));
  double best = std::numeric_limits<double>::infinity();
  for (const Wall& w : world.walls()) {
    // origin + t d = start + u e, solved by Cramer's rule.
    const Eigen::Vector2d e = w.end - w.start, b = w.start - origin;
    const double det = e.x() * d.y() - e.y() * d.x();
    if (std::abs(det) < 1e-15) continue;
    const double t = (e.x() * b.y() - e.y() * b.x()) / det;
    const double u = (d.x() * b.y() - d.y() * b.x()) / det;
    if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
  }
  return best;
}

bool HasField(const std::vector<Violation>& violations, const std::string& field) {
  for (const auto& v : violations) {
    if (v.field == field) return true;
  }
  return false;
}

TEST(World, BuildsWallsFromShapesWithIds) {
  World world = Rectangle(10, 8);
  world.AddBox({2, 2}, {3, 3});
  world.AddPolyline({{5, 5}, {6, 5}, {6, 6}});
  ASSERT_EQ(world.walls().size(), 10u);
  for (std::size_t i = 0; i < world.walls().size(); ++i) EXPECT_EQ(world.walls()[i].id, int(i));
  EXPECT_EQ(world.walls()[4].shape, 1);
  EXPECT_EQ(world.walls()[9].shape, 2);
  EXPECT_TRUE(world.IsFree({5, 2}, 0.5));
  EXPECT_FALSE(world.IsFree({2.5, 2.5}, 0.0));  // inside the box
  EXPECT_FALSE(world.IsFree({5, 7.8}, 0.5));    // too close to the north wall
  EXPECT_FALSE(world.IsFree({11, 2}, 0.0));     // outside the room
}

TEST(World, ReadyMadeWorldsHaveFreePosesFromWhichEveryBeamHitsAWall) {
  const Simulator sim(NoiseFree(SickPls()));  // 50 m reach: every world is closed
  for (const World& world : {RoomWithBoxesWorld(), LShapedOfficeWorld(), LongCorridorWorld()}) {
    const std::vector<Pose2> poses = SampleFreePoses(world, 20, 7, 0.3);
    ASSERT_EQ(poses.size(), 20u);
    for (const Pose2& pose : poses) {
      EXPECT_TRUE(world.IsFree(pose.translation(), 0.3));
      for (const BeamTruth& t : sim.Simulate(world, pose, 1).truth) ASSERT_GE(t.wall_id, 0);
    }
  }
}

TEST(World, RandomWorldIsReproducibleAndHasTurnedWalls) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const World a = RandomWorld({}, seed), b = RandomWorld({}, seed);
    ASSERT_EQ(a.walls().size(), b.walls().size());
    EXPECT_GE(a.obstacles().size(), 1u);
    bool turned = false;
    for (std::size_t i = 0; i < a.walls().size(); ++i) {
      EXPECT_EQ(a.walls()[i].start, b.walls()[i].start);
      const Eigen::Vector2d d = a.walls()[i].end - a.walls()[i].start;
      turned |= std::abs(d.x()) > 1e-6 && std::abs(d.y()) > 1e-6;
    }
    EXPECT_TRUE(turned);
    EXPECT_EQ(SampleFreePoses(a, 5, seed).size(), 5u);
  }
  EXPECT_NE(RandomWorld({}, 1).walls()[0].start, RandomWorld({}, 2).walls()[0].start);
}

TEST(World, RandomWorldParamsValidateNamesEachField) {
  RandomWorldParams p;
  p.min_room_size_m = 1.0;
  p.max_room_size_m = 0.5;
  p.min_obstacles = -1;
  p.max_obstacles = -2;
  p.min_obstacle_size_m = 0.0;
  p.max_obstacle_size_m = -1.0;
  p.gap_m = -1.0;
  p.chamfer_probability = 2.0;
  const auto v = p.Validate();
  EXPECT_EQ(v.size(), 8u);
  for (const char* f :
       {"min_room_size_m", "max_room_size_m", "min_obstacles", "max_obstacles",
        "min_obstacle_size_m", "max_obstacle_size_m", "gap_m", "chamfer_probability"}) {
    EXPECT_TRUE(HasField(v, std::string("RandomWorldParams.") + f)) << f;
  }
  EXPECT_THROW(RandomWorld(p, 1), InvalidArgument);
}

TEST(World, OpenAreaIsFreeGroundWithoutWalls) {
  World world;
  world.AddOpenArea({{-5, -5}, {5, -5}, {5, 5}, {-5, 5}});
  world.AddBox({2, 2}, {3, 3});
  EXPECT_EQ(world.walls().size(), 4u);  // the box only
  EXPECT_EQ(world.walls()[0].shape, 1);
  EXPECT_TRUE(world.rooms().empty());
  ASSERT_EQ(world.open_areas().size(), 1u);
  EXPECT_TRUE(world.IsFree({0, 0}, 0.3));
  EXPECT_FALSE(world.IsFree({2.5, 2.5}, 0.0));  // inside the box
  EXPECT_FALSE(world.IsFree({6, 0}, 0.0));      // outside the open area
  const auto [lo, hi] = world.RoomBounds();
  EXPECT_EQ(lo, Eigen::Vector2d(-5, -5));
  EXPECT_EQ(hi, Eigen::Vector2d(5, 5));
  const std::vector<Pose2> poses = SampleFreePoses(world, 20, 3);
  ASSERT_EQ(poses.size(), 20u);
  for (const Pose2& pose : poses) EXPECT_TRUE(world.IsFree(pose.translation(), 0.3));
  // Nothing beyond: the beams that miss the box get no echo.
  const SimulatedScan s = Simulator(SickPls()).Simulate(world, Pose2(0, 0, 0.8), 1);
  long echoes = 0;
  for (const BeamTruth& t : s.truth) echoes += t.echo;
  EXPECT_GT(echoes, 0);
  EXPECT_LT(echoes, 100);
}

TEST(World, OutdoorWorldIsReproducibleSparseAndKeepsItsDistances) {
  const OutdoorWorldParams params;
  const double h = 0.5 * params.pose_area_size_m;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const World a = OutdoorWorld(params, seed), b = OutdoorWorld(params, seed);
    ASSERT_EQ(a.walls().size(), b.walls().size());
    for (std::size_t i = 0; i < a.walls().size(); ++i) {
      EXPECT_EQ(a.walls()[i].start, b.walls()[i].start);
    }
    EXPECT_TRUE(a.rooms().empty());
    ASSERT_EQ(a.open_areas().size(), 1u);
    int buildings = 0, trees = 0, poles = 0;
    for (const auto& poly : a.obstacles()) {
      const double side_m = (poly[1] - poly[0]).norm();
      if (poly.size() == 8) {  // a trunk: an octagon within the radius limits, off the area
        ++trees;
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        for (const auto& v : poly) c += v / 8.0;
        EXPECT_GE((poly[0] - c).norm(), params.min_trunk_radius_m - 1e-9);
        EXPECT_LE((poly[0] - c).norm(), params.max_trunk_radius_m + 1e-9);
        EXPECT_LE(c.norm(), params.clutter_radius_m);
        EXPECT_GE(c.cwiseAbs().maxCoeff(), h + params.gap_m);
      } else if (side_m < 1.0) {
        ++poles;
        EXPECT_NEAR(side_m, params.pole_size_m, 1e-9);
      } else {  // a building: its nearest point within the distance band
        ++buildings;
        const double nearest_m = detail::PolygonDistance(Eigen::Vector2d::Zero(), poly);
        EXPECT_GE(nearest_m, params.min_building_distance_m);
        EXPECT_LE(nearest_m, params.max_building_distance_m);
        EXPECT_GE(side_m, params.min_building_size_m - 1e-9);
        EXPECT_LE(side_m, params.max_building_size_m + 1e-9);
      }
    }
    EXPECT_GE(buildings, params.min_buildings);
    EXPECT_LE(buildings, params.max_buildings);
    EXPECT_EQ(trees, params.num_trees);
    EXPECT_EQ(poles, params.num_poles);
    EXPECT_EQ(a.walls().size(), std::size_t(4 * buildings + 8 * trees + 4 * poles));
    const std::vector<Pose2> poses = SampleFreePoses(a, 5, seed);
    ASSERT_EQ(poses.size(), 5u);
    SimSensorParams sensor = SickPls();
    sensor.max_range_m = 80.0;
    const SimulatedScan s = Simulator(sensor).Simulate(a, poses[0], seed);
    long echoes = 0;
    for (const BeamTruth& t : s.truth) echoes += t.echo;
    EXPECT_GT(echoes, 0);                      // buildings and trunks in sight
    EXPECT_LT(echoes, long(s.truth.size()));  // and open space
  }
  EXPECT_NE(OutdoorWorld(params, 1).walls()[0].start, OutdoorWorld(params, 2).walls()[0].start);
}

TEST(World, OutdoorWorldParamsValidateNamesEachField) {
  OutdoorWorldParams p;
  p.pose_area_size_m = -1.0;
  p.min_buildings = -1;
  p.max_buildings = -2;
  p.min_building_distance_m = -5.0;
  p.max_building_distance_m = -10.0;
  p.min_building_size_m = 0.0;
  p.max_building_size_m = -1.0;
  p.num_trees = -1;
  p.min_trunk_radius_m = 0.0;
  p.max_trunk_radius_m = -1.0;
  p.num_poles = -1;
  p.pole_size_m = 0.0;
  p.clutter_radius_m = 0.0;
  p.gap_m = -1.0;
  const auto v = p.Validate();
  EXPECT_EQ(v.size(), 14u);
  for (const char* f :
       {"pose_area_size_m", "min_buildings", "max_buildings", "min_building_distance_m",
        "max_building_distance_m", "min_building_size_m", "max_building_size_m", "num_trees",
        "min_trunk_radius_m", "max_trunk_radius_m", "num_poles", "pole_size_m",
        "clutter_radius_m", "gap_m"}) {
    EXPECT_TRUE(HasField(v, std::string("OutdoorWorldParams.") + f)) << f;
  }
  OutdoorWorldParams close;
  close.min_building_distance_m = 7.0;  // inside the default 10 m pose area's corners
  try {
    (void)OutdoorWorld(close, 1);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("OutdoorWorldParams.min_building_distance_m"), std::string::npos);
    EXPECT_NE(what.find("half the diagonal of the pose area"), std::string::npos);
  }
}

TEST(Simulator, NoiseFreeRangesMatchTheHandComputedRoom) {
  const Simulator sim(NoiseFree(SickPls()));
  const SimulatedScan s = sim.Simulate(Rectangle(10, 8), Pose2(4, 3, 0), 1);
  ASSERT_EQ(s.scan.size(), 361u);
  EXPECT_NEAR(s.scan.ranges_m[0], 3.0, 1e-12);                    // -90 deg: south wall
  EXPECT_NEAR(s.scan.ranges_m[90], 3.0 * std::sqrt(2.0), 1e-12);  // -45 deg
  EXPECT_NEAR(s.scan.ranges_m[180], 6.0, 1e-12);                  // 0 deg: east wall
  EXPECT_NEAR(s.scan.ranges_m[270], 5.0 * std::sqrt(2.0), 1e-12); // 45 deg: north wall
  EXPECT_NEAR(s.scan.ranges_m[360], 5.0, 1e-12);                  // 90 deg
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.scan.size(); ++i) {
    const double c = std::cos(s.scan.angles_rad[i]), sn = std::sin(s.scan.angles_rad[i]);
    const double east = c > 0 ? 6.0 / c : inf, north = sn > 0 ? 5.0 / sn : inf;
    const double south = sn < 0 ? -3.0 / sn : inf;
    const double expected = std::min({east, north, south});
    EXPECT_NEAR(s.scan.ranges_m[i], expected, 1e-9 * expected) << "beam " << i;
    EXPECT_EQ(s.truth[i].true_range_m, s.scan.ranges_m[i]);
    EXPECT_TRUE(s.scan.valid(i));
    EXPECT_EQ(s.truth[i].wall_id, expected == east ? 1 : (expected == north ? 2 : 0));
  }
}

TEST(Simulator, TrueHitsLieOnTheirWallAndAreTheNearest) {
  const Simulator sim(HokuyoUtm30lx());
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const World world = RandomWorld({}, seed);
    for (const Pose2& pose : SampleFreePoses(world, 5, seed)) {
      const SimulatedScan s = sim.Simulate(world, pose, seed);
      for (std::size_t i = 0; i < s.truth.size(); ++i) {
        if (s.truth[i].wall_id < 0) continue;
        const Wall& w = world.walls()[static_cast<std::size_t>(s.truth[i].wall_id)];
        const Eigen::Vector2d p_world = pose * s.TruePoint(i);
        ASSERT_LT(detail::PointSegmentDistance(p_world, w.start, w.end), 1e-9) << "beam " << i;
        const double heading_rad = pose.theta() + s.scan.angles_rad[i];
        EXPECT_NEAR(NearestHit(world, pose.translation(), heading_rad), s.truth[i].true_range_m,
                    1e-9);
      }
    }
  }
}

TEST(Simulator, MovingWorldAndSensorTogetherChangesNothing) {
  const Simulator sim(NoiseFree(HokuyoUtm30lx()));
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const World world = RandomWorld({}, seed);
    const Pose2 T_new_old(3.0 * double(seed) - 10.0, 2.5, 0.7 * double(seed));
    const World moved = Moved(world, T_new_old);
    for (const Pose2& pose : SampleFreePoses(world, 3, seed)) {
      const SimulatedScan a = sim.Simulate(world, pose, 1);
      const SimulatedScan b = sim.Simulate(moved, T_new_old * pose, 1);
      for (std::size_t i = 0; i < a.scan.size(); ++i) {
        EXPECT_NEAR(a.scan.ranges_m[i], b.scan.ranges_m[i], 1e-9) << "beam " << i;
      }
    }
  }
}

TEST(Simulator, TurningTheSensorByWholeBeamsShiftsTheHitPoints) {
  SimSensorParams p = NoiseFree(SickPls());
  const Simulator sim(p);
  const World world = RoomWithBoxesWorld();
  const int k = 40;
  const Pose2 pose(4.0, 4.5, 0.3), turned(4.0, 4.5, 0.3 + k * p.angle_increment_rad);
  const SimulatedScan a = sim.Simulate(world, pose, 1), b = sim.Simulate(world, turned, 1);
  for (std::size_t i = 0; i + k < a.scan.size(); ++i) {
    const Eigen::Vector2d pa = pose * a.TruePoint(i + k), pb = turned * b.TruePoint(i);
    EXPECT_LT((pa - pb).norm(), 1e-9) << "beam " << i;
    EXPECT_EQ(a.truth[i + k].wall_id, b.truth[i].wall_id);
  }
}

TEST(Simulator, VisibleWallsAreMaximalAndSplitAtOcclusions) {
  World world = Rectangle(10, 8);
  world.AddBox({6.0, 3.5}, {6.5, 4.5});  // in front of the east wall (id 1)
  const SimulatedScan s = Simulator(NoiseFree(SickPls())).Simulate(world, Pose2(2, 4, 0), 1);
  std::vector<const VisibleWall*> east;
  std::vector<int> covered(s.truth.size(), 0);
  for (const VisibleWall& v : s.visible_walls) {
    if (v.wall_id == 1) east.push_back(&v);
    EXPECT_EQ(v.num_beams, v.last_beam - v.first_beam + 1);
    EXPECT_EQ(v.num_valid_beams, v.num_beams);
    EXPECT_EQ(v.start, s.TruePoint(std::size_t(v.first_beam)));
    EXPECT_EQ(v.end, s.TruePoint(std::size_t(v.last_beam)));
    for (int i = v.first_beam; i <= v.last_beam; ++i) {
      EXPECT_EQ(s.truth[std::size_t(i)].wall_id, v.wall_id);
      ++covered[std::size_t(i)];
    }
    if (v.first_beam > 0) {
      EXPECT_NE(s.truth[std::size_t(v.first_beam - 1)].wall_id, v.wall_id);
    }
    if (v.last_beam + 1 < int(s.truth.size())) {
      EXPECT_NE(s.truth[std::size_t(v.last_beam + 1)].wall_id, v.wall_id);
    }
    EXPECT_LT(v.line.Distance(v.start), 1e-9);
    EXPECT_LT(v.line.Distance(v.end), 1e-9);
    EXPECT_LT(v.line.SignedDistance({0, 0}), 0.0);  // normal away from the sensor
  }
  for (int c : covered) EXPECT_EQ(c, 1);
  ASSERT_EQ(east.size(), 2u);
  EXPECT_LT(east[0]->last_beam, east[1]->first_beam);
  for (const VisibleWall* v : east) {
    EXPECT_NEAR(v->line.alpha(), 0.0, 1e-12);
    EXPECT_NEAR(v->line.rho(), 8.0, 1e-12);
  }
}

TEST(Simulator, DropoutsAppearAtTheRequestedRateAndAreInvalid) {
  for (SimSensorParams p : {SickPls(), HokuyoUtm30lx()}) {
    SCOPED_TRACE(p.name);
    const Simulator clean(p);
    p.dropout_probability = 0.1;
    const Simulator sim(p);
    const World world = RoomWithBoxesWorld();
    long hits = 0, dropouts = 0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      SCOPED_TRACE("seed " + std::to_string(seed));
      const Pose2 pose = SampleFreePoses(world, 1, seed)[0];
      const SimulatedScan s = sim.Simulate(world, pose, seed);
      EXPECT_EQ(s.visible_walls.size(), clean.Simulate(world, pose, seed).visible_walls.size());
      for (std::size_t i = 0; i < s.truth.size(); ++i) {
        if (s.truth[i].wall_id < 0) continue;
        ++hits;
        if (!s.truth[i].dropout) continue;
        ++dropouts;
        EXPECT_FALSE(s.scan.valid(i));
        EXPECT_EQ(s.truth[i].echo_wall_id(), -1);
        EXPECT_EQ(s.scan.status[i], p.no_echo == NoEchoReading::kZero ? BeamStatus::kNonPositive
                                                                     : BeamStatus::kMaxRange);
      }
      long valid_on_walls = 0, valid_in_portions = 0;
      for (std::size_t i = 0; i < s.truth.size(); ++i) valid_on_walls += s.scan.valid(i);
      for (const VisibleWall& v : s.visible_walls) valid_in_portions += v.num_valid_beams;
      EXPECT_EQ(valid_in_portions, valid_on_walls);  // dropouts do not count
    }
    EXPECT_NEAR(double(dropouts) / double(hits), 0.1, 0.02);
  }
}

TEST(Simulator, MixedPixelsAppearAtDepthJumpsBetweenTheSurfaces) {
  SimSensorParams p = NoiseFree(SickPls());
  p.mixed_pixel_probability = 0.5;
  const Simulator sim(p);
  const World world = RoomWithBoxesWorld();
  long candidates = 0, mixed = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimulatedScan s = sim.Simulate(world, SampleFreePoses(world, 1, seed)[0], seed);
    for (std::size_t i = 0; i < s.truth.size(); ++i) {
      const double r = s.truth[i].true_range_m, reading = s.scan.ranges_m[i];
      bool jump = false, between = false;
      for (std::size_t j : {i - 1, i + 1}) {
        if (j >= s.truth.size()) continue;  // i - 1 wraps for i = 0
        const double rj = s.truth[j].true_range_m;
        if (std::abs(rj - r) < p.mixed_pixel_min_jump_m) continue;
        jump = true;
        between |= reading > std::min(r, rj) && reading < std::max(r, rj);
      }
      candidates += jump;
      mixed += s.truth[i].mixed_pixel;
      if (!s.truth[i].mixed_pixel) continue;
      EXPECT_TRUE(jump) << "beam " << i;
      EXPECT_TRUE(between) << "beam " << i;
    }
  }
  ASSERT_GT(candidates, 200);
  EXPECT_NEAR(double(mixed) / double(candidates), 0.5, 0.07);
}

TEST(Simulator, NoiseIsGaussianWithTheModelSigmaAndReproducible) {
  const Simulator sim(HokuyoUtm30lx());
  const World world = RoomWithBoxesWorld();
  const Pose2 pose(5, 4, 0.2);
  EXPECT_EQ(sim.Simulate(world, pose, 3).scan.ranges_m, sim.Simulate(world, pose, 3).scan.ranges_m);
  EXPECT_NE(sim.Simulate(world, pose, 3).scan.ranges_m, sim.Simulate(world, pose, 4).scan.ranges_m);
  double sum2 = 0.0;
  long n = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const SimulatedScan s = sim.Simulate(world, pose, seed);
    for (std::size_t i = 0; i < s.truth.size(); ++i) {
      if (s.truth[i].true_range_m > 10.0) continue;
      const double e = s.scan.ranges_m[i] - s.truth[i].true_range_m;
      sum2 += e * e;
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / double(n)), 0.01, 0.001);
}

TEST(Simulator, PresetsHaveTheStatedGeometry) {
  const SimSensorParams sick = SickPls(), hokuyo = HokuyoUtm30lx();
  EXPECT_TRUE(sick.Validate().empty());
  EXPECT_TRUE(hokuyo.Validate().empty());
  EXPECT_EQ(sick.num_beams, 361);
  EXPECT_NEAR((sick.num_beams - 1) * sick.angle_increment_rad, 180 * kDeg, 1e-12);
  EXPECT_NEAR(sick.angle_increment_rad, 0.5 * kDeg, 1e-15);
  EXPECT_EQ(sick.min_range_m, 0.07);
  EXPECT_EQ(sick.max_range_m, 50.0);
  EXPECT_EQ(sick.SigmaAt(40.0), 0.05);
  EXPECT_EQ(hokuyo.num_beams, 1081);
  EXPECT_NEAR((hokuyo.num_beams - 1) * hokuyo.angle_increment_rad, 270 * kDeg, 1e-12);
  EXPECT_NEAR(hokuyo.angle_increment_rad, 0.25 * kDeg, 1e-15);
  EXPECT_EQ(hokuyo.min_range_m, 0.1);
  EXPECT_EQ(hokuyo.max_range_m, 30.0);
  EXPECT_EQ(hokuyo.SigmaAt(9.0), 0.01);
  EXPECT_EQ(hokuyo.SigmaAt(11.0), 0.03);
  const SimulatedScan s = Simulator(hokuyo).Simulate(LongCorridorWorld(), Pose2(1, 1.2, 0), 1);
  ASSERT_EQ(s.scan.size(), 1081u);
  EXPECT_NEAR(s.scan.angles_rad.front(), -135 * kDeg, 1e-12);
  EXPECT_NEAR(s.scan.angles_rad.back(), 135 * kDeg, 1e-12);
  EXPECT_EQ(s.scan.sensor.max_range_m, 30.0);
  EXPECT_EQ(s.scan.source, "sim:Hokuyo UTM-30LX");
  EXPECT_EQ(s.truth[540].wall_id, -1);  // 39 m of corridor ahead: beyond 30 m, no echo
  EXPECT_EQ(s.scan.status[540], BeamStatus::kNonPositive);
}

TEST(Simulator, ValidateNamesEachBrokenField) {
  SimSensorParams p;
  p.num_beams = 0;
  p.start_angle_rad = 7.0;
  p.angle_increment_rad = -1.0;
  p.min_range_m = -1.0;
  p.max_range_m = std::numeric_limits<double>::quiet_NaN();
  p.range_noise_m = -1.0;
  p.far_range_m = 0.0;
  p.far_range_noise_m = -1.0;
  p.dropout_probability = 1.5;
  p.mixed_pixel_probability = -0.5;
  p.mixed_pixel_min_jump_m = 0.0;
  const auto v = p.Validate();
  EXPECT_EQ(v.size(), 11u);
  for (const char* f :
       {"num_beams", "start_angle_rad", "angle_increment_rad", "min_range_m", "max_range_m",
        "range_noise_m", "far_range_m", "far_range_noise_m", "dropout_probability",
        "mixed_pixel_probability", "mixed_pixel_min_jump_m"}) {
    EXPECT_TRUE(HasField(v, std::string("SimSensorParams.") + f)) << f;
  }
  SimSensorParams wide = SickPls();
  wide.angle_increment_rad = 1.0 * kDeg;  // 360 deg over 360 intervals is fine, 361 is not
  wide.num_beams = 362;
  try {
    Simulator sim(wide);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("SimSensorParams.angle_increment_rad"), std::string::npos);
  }
  wide.num_beams = 361;
  EXPECT_NO_THROW(Simulator{wide});
}

TEST(Simulator, NoEchoCodeIsWrittenAndClassifiedByTheStatedMaxRange) {
  SimSensorParams p = SickPls();
  p.max_range_m = 20.0;  // the corridor's far end (39 m) is out of reach
  p.no_echo = NoEchoReading::kCode;
  p.no_echo_code_m = 81.91;
  p.dropout_probability = 0.05;
  const Simulator sim(p);
  SimulatedScan s = sim.Simulate(LongCorridorWorld(), Pose2(1, 1.2, 0), 1);
  EXPECT_EQ(s.scan.sensor.max_range_m, 20.0);
  long no_echo = 0, dropouts = 0;
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    if (s.truth[i].echo) {
      EXPECT_TRUE(s.scan.valid(i)) << "beam " << i;
      EXPECT_LT(s.scan.ranges_m[i], p.max_range_m) << "beam " << i;
      continue;
    }
    ++no_echo;
    dropouts += s.truth[i].dropout;
    EXPECT_EQ(s.scan.ranges_m[i], 81.91) << "beam " << i;
    EXPECT_EQ(s.scan.status[i], BeamStatus::kMaxRange) << "beam " << i;
  }
  EXPECT_EQ(s.truth[180].wall_id, -1);  // straight down the corridor
  EXPECT_GT(dropouts, 0);
  EXPECT_GT(no_echo, dropouts);
  // A log that does not state the range hands the code on as a reading.
  s.scan.sensor.max_range_m = std::numeric_limits<double>::infinity();
  s.scan.Classify();
  for (std::size_t i = 0; i < s.truth.size(); ++i) EXPECT_TRUE(s.scan.valid(i)) << "beam " << i;
  // The default stays max range.
  EXPECT_EQ(SimSensorParams{}.no_echo, NoEchoReading::kMaxRange);
}

TEST(Simulator, ValidateRejectsANoEchoCodeInsideTheRange) {
  SimSensorParams p = SickPls();
  p.no_echo_code_m = 10.0;  // below max range, but not used: fine
  EXPECT_TRUE(p.Validate().empty());
  p.no_echo = NoEchoReading::kCode;
  for (const double code : {10.0, std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN()}) {
    p.no_echo_code_m = code;
    const auto v = p.Validate();
    ASSERT_EQ(v.size(), 1u) << code;
    EXPECT_EQ(v[0].field, "SimSensorParams.no_echo_code_m");
    EXPECT_EQ(v[0].rule, "must be finite and >= max_range_m when no_echo is kCode");
  }
  p.no_echo_code_m = p.max_range_m;
  EXPECT_TRUE(p.Validate().empty());
  p.no_echo_code_m = 1.0;
  try {
    Simulator sim(p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("SimSensorParams.no_echo_code_m"), std::string::npos);
  }
}

/// A ground-truth portion from p to q (sensor frame) with `points` valid beams.
}  // namespace
}  // namespace navmap::sim
