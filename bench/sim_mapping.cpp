// sim_mapping: IncrementalMapper on simulated worlds with exact truth, scored with the relations
// metric against the truth, next to the corrupted odometry it was given.
//
//   sim_mapping [--keyframes] [--sick]
//
// For each world: a seeded drive through free space (steps of at most 0.2 m and 0.1 rad, scans
// 0.1 s apart, places revisited), Hokuyo UTM-30LX scans (one seed per scan), the odometry
// corrupted as bench/corrupt_log does (navmap/eval/odometry_noise.hpp, default model) and also
// exact, IncrementalMapper with default MapperParams on both, and the relations of the truth
// (navmap/eval/reference_relations.hpp: consecutive pairs plus revisits). The long corridor also
// runs with 2 % scale-biased odometry and reports the along-axis, cross-axis and heading errors.
// With --keyframes the drives are five times longer and only their keyframes are mapped: the
// scans where the robot has moved 1 m or turned 0.5 rad since the last one (GMapping's
// linearUpdate and angularUpdate, as in the corrected logs of ../shared/data), with their own
// stamps; the odometry is corrupted and the relations are made over the keyframes. With --sick
// the scanner is the corrected logs' SICK LMS 2xx instead of the Hokuyo: 361 beams over 180 deg,
// sigma 1 cm, 80 m, no echo written as the 81.91 m code.
// Prints one markdown table. Everything is seeded: the figures are the same on every run; only
// the times vary.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "navmap/eval/odometry_noise.hpp"
#include "navmap/matching/loop_closure.hpp"
#include "navmap/eval/reference_relations.hpp"
#include "navmap/eval/relations.hpp"
#include "navmap/eval/trajectory.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace {

namespace eval = navmap::eval;
namespace sim = navmap::sim;
using navmap::Pose2;
using Points = std::vector<Eigen::Vector2d>;

constexpr double kStepM = 0.2;        // longest step per scan
constexpr double kMaxTurnRad = 0.1;   // largest turn per scan
constexpr double kScanDtS = 0.1;      // time between scans
constexpr int kMaxScans = 500;        // scans of a random tour
constexpr double kClearanceM = 0.45;  // least distance of the drive from any wall
constexpr double kRadToDeg = 180.0 / navmap::kPi;
constexpr double kKeyframeM = 1.0;      // --keyframes: a keyframe after this distance ...
constexpr double kKeyframeRad = 0.5;    // ... or this turn since the last one
constexpr int kKeyframeDriveScale = 5;  // --keyframes: drives this many times longer

// ---- The drive -------------------------------------------------------------------------------

/// True when the straight segment a-b keeps `clearance_m` from every wall (checked every 5 cm).
bool SegmentFree(const sim::World& world, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                 double clearance_m) {
  const int n = 1 + static_cast<int>((b - a).norm() / 0.05);
  for (int i = 0; i <= n; ++i) {
    if (!world.IsFree(a + (b - a) * (static_cast<double>(i) / n), clearance_m)) return false;
  }
  return true;
}

/// A seeded random walk over a graph of free points (edges: straight segments in free space,
/// 1-8 m long), never going straight back unless it must. In a room a few hundred scans long,
/// it passes the same places again.
Points RandomTour(const sim::World& world, std::uint64_t seed, int legs) {
  Points nodes;
  for (const Pose2& p : sim::SampleFreePoses(world, 40, seed, kClearanceM + 0.15)) {
    nodes.push_back(p.translation());
  }
  std::vector<std::vector<std::size_t>> next(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    for (std::size_t j = i + 1; j < nodes.size(); ++j) {
      const double d = (nodes[j] - nodes[i]).norm();
      if (d < 1.0 || d > 8.0 || !SegmentFree(world, nodes[i], nodes[j], kClearanceM)) continue;
      next[i].push_back(j);
      next[j].push_back(i);
    }
  }
  if (nodes.empty()) throw navmap::Error("sim_mapping: no free space in the world");
  std::size_t at = 0;
  for (std::size_t i = 1; i < nodes.size(); ++i) {
    if (next[i].size() > next[at].size()) at = i;
  }
  std::mt19937_64 rng(seed);
  Points tour{nodes[at]};
  std::size_t from = at;
  for (int leg = 0; leg < legs && !next[at].empty(); ++leg) {
    std::vector<std::size_t> options = next[at];
    if (options.size() > 1) options.erase(std::remove(options.begin(), options.end(), from),
                                           options.end());
    from = at;
    at = options[eval::UniformIndex(rng, options.size())];
    tour.push_back(nodes[at]);
  }
  if (tour.size() < 2) throw navmap::Error("sim_mapping: no free path through the world");
  return tour;
}

/// Drives through `waypoints`: turns towards the next one by at most kMaxTurnRad per scan
/// (on the spot while more than 0.2 rad off), else steps kStepM towards it. Stamps k * kScanDtS.
/// Throws navmap::Error if the drive leaves free space (a tour that cuts a corner).
eval::Trajectory Drive(const sim::World& world, const Points& waypoints, int max_scans) {
  Eigen::Vector2d p = waypoints.at(0);
  const Eigen::Vector2d d0 = waypoints.at(1) - p;
  double heading = std::atan2(d0.y(), d0.x());
  eval::Trajectory truth{{0.0, Pose2(p.x(), p.y(), heading)}};
  std::size_t target = 1;
  while (target < waypoints.size() && static_cast<int>(truth.size()) < max_scans) {
    const Eigen::Vector2d d = waypoints[target] - p;
    if (d.norm() < 0.1) {
      ++target;
      continue;
    }
    const double error = navmap::WrapAngle(std::atan2(d.y(), d.x()) - heading);
    const double turn = std::clamp(error, -kMaxTurnRad, kMaxTurnRad);
    heading = navmap::WrapAngle(heading + turn);
    const double forward = std::abs(error - turn) > 0.2 ? 0.0 : std::min(kStepM, d.norm());
    p += forward * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    if (!world.IsFree(p, 0.5 * kClearanceM)) {
      throw navmap::Error("sim_mapping: the drive left free space");
    }
    truth.push_back({static_cast<double>(truth.size()) * kScanDtS, Pose2(p.x(), p.y(), heading)});
  }
  return truth;
}

/// The keyframes of a drive: its first pose, then every pose 1 m or 0.5 rad from the last
/// keyframe (kKeyframeM, kKeyframeRad).
eval::Trajectory Keyframes(const eval::Trajectory& drive) {
  eval::Trajectory out{drive.at(0)};
  for (std::size_t k = 1; k < drive.size(); ++k) {
    const Pose2 step = out.back().T_world_robot.Between(drive[k].T_world_robot);
    if (step.translation().norm() >= kKeyframeM || std::abs(step.theta()) >= kKeyframeRad) {
      out.push_back(drive[k]);
    }
  }
  return out;
}

// ---- Mapping and scoring ---------------------------------------------------------------------

struct Run {
  eval::Trajectory estimate;
  double median_ms = 0.0;  // segmentation + correlation + map update per scan
};

bool g_close_loops = false;  // --close-loops: the poses of LoopCloser over the mapper's

Run Map(const std::vector<navmap::Scan>& scans, const eval::Trajectory& odometry) {
  navmap::IncrementalMapper mapper;  // default MapperParams
  navmap::LoopCloser closer(mapper.params());
  Run run;
  std::vector<double> ms;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    navmap::Scan scan = scans[k];
    scan.T_odom_robot = odometry[k].T_world_robot;
    const navmap::StepResult step = mapper.Process(scan);
    run.estimate.push_back({scan.stamp_s, step.T_map_robot});
    ms.push_back(step.t_segment_ms + step.t_match_ms + step.t_map_ms);
    if (g_close_loops) closer.Add(scan, step, &mapper.segments());
  }
  if (g_close_loops) {
    const std::vector<navmap::Pose2> closed = closer.Close();
    for (std::size_t k = 0; k < closed.size(); ++k) run.estimate[k].T_world_robot = closed[k];
  }
  std::nth_element(ms.begin(), ms.begin() + static_cast<long>(ms.size() / 2), ms.end());
  run.median_ms = ms[ms.size() / 2];
  return run;
}

struct Scores {
  eval::RelationsResult local, all;
};

Scores Score(const eval::Trajectory& trajectory, const eval::ReferenceRelations& relations) {
  std::vector<eval::Relation> all = relations.local;
  all.insert(all.end(), relations.revisits.begin(), relations.revisits.end());
  return {eval::EvaluateRelations(trajectory, relations.local),
          eval::EvaluateRelations(trajectory, all)};
}

std::string MeanPair(const eval::RelationsResult& r) {
  char text[64];
  std::snprintf(text, sizeof text, "%.3f / %.3f", r.translational_m.mean, r.rotational_deg.mean);
  return text;
}

/// Errors of `estimate` against `truth` in the world frame, whose x is the corridor's axis:
/// the along-axis error at the far end (the truth's largest x) and at the end, the largest
/// |along-axis|, |cross-axis| and |heading| errors.
struct AxisErrors {
  double far_along_m = 0.0, final_along_m = 0.0;
  double max_along_m = 0.0, max_cross_m = 0.0, max_heading_deg = 0.0;
};

AxisErrors Axis(const eval::Trajectory& estimate, const eval::Trajectory& truth) {
  AxisErrors e;
  double far_x = -1e300;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Pose2& a = estimate[k].T_world_robot;
    const Pose2& b = truth[k].T_world_robot;
    if (b.x() > far_x) {
      far_x = b.x();
      e.far_along_m = a.x() - b.x();
    }
    e.final_along_m = a.x() - b.x();
    e.max_along_m = std::max(e.max_along_m, std::abs(a.x() - b.x()));
    e.max_cross_m = std::max(e.max_cross_m, std::abs(a.y() - b.y()));
    e.max_heading_deg = std::max(e.max_heading_deg,
                                 std::abs(navmap::WrapAngle(a.theta() - b.theta())) * kRadToDeg);
  }
  return e;
}

double PathLength(const eval::Trajectory& t) {
  double length_m = 0.0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    length_m += (t[k].T_world_robot.translation() - t[k - 1].T_world_robot.translation()).norm();
  }
  return length_m;
}

// ---- The worlds ------------------------------------------------------------------------------

struct Case {
  std::string name;
  sim::World world;
  Points waypoints;
  int max_scans = kMaxScans;
  double target_ratio = 0.25;  // navmap's all-relations error / the odometry's, at most; 0: none
  std::uint64_t seed = 1;
  bool corridor = false;
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  const auto tour = [&cases](std::string name, sim::World world, double target,
                             std::uint64_t seed) {
    Points waypoints = RandomTour(world, seed, 400);
    cases.push_back({std::move(name), std::move(world), std::move(waypoints), kMaxScans, target,
                     seed, false});
  };
  tour("room with boxes", sim::RoomWithBoxesWorld(), 0.25, 1);
  tour("L-shaped office", sim::LShapedOfficeWorld(), 0.25, 2);
  // Out along the axis and back, on the centre line.
  cases.push_back({"long corridor", sim::LongCorridorWorld(),
                   {{1.0, 1.2}, {39.0, 1.2}, {1.0, 1.2}}, 1000, 0.25, 3, true});
  // Not a target world: a 100 m corridor without recesses, driven in its middle 38 m, so that
  // the end walls stay beyond the scanner's 30 m and nothing observes the axis.
  sim::World plain;
  plain.AddRoom({{0.0, 0.0}, {100.0, 0.0}, {100.0, 2.4}, {0.0, 2.4}});
  cases.push_back({"plain corridor (100 m, no recesses)", std::move(plain),
                   {{31.0, 1.2}, {69.0, 1.2}, {31.0, 1.2}}, 1000, 0.0, 5, true});
  tour("outdoor (seed 1)", sim::OutdoorWorld(sim::OutdoorWorldParams{}, 1), 0.5, 4);
  for (std::uint64_t s = 1; s <= 4; ++s) {
    tour("random world (seed " + std::to_string(s) + ")",
         sim::RandomWorld(sim::RandomWorldParams{}, s), 0.25, 10 + s);
  }
  return cases;
}

/// The corrected logs' scanner (--sick): a SICK LMS 2xx in cm mode.
sim::SimSensorParams SickLms() {
  sim::SimSensorParams p = sim::SickPls();
  p.name = "SICK LMS 2xx";
  p.max_range_m = 80.0;
  p.range_noise_m = p.far_range_noise_m = 0.01;
  p.no_echo = sim::NoEchoReading::kCode;
  p.no_echo_code_m = 81.91;
  return p;
}

std::vector<navmap::Scan> SimulateScans(const Case& c, const eval::Trajectory& truth,
                                        const sim::SimSensorParams& scanner) {
  const sim::Simulator simulator(scanner);
  std::vector<navmap::Scan> scans;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const std::uint64_t seed = c.seed * 1000003 + k;
    navmap::Scan scan = simulator.Simulate(c.world, truth[k].T_world_robot, seed).scan;
    scan.stamp_s = truth[k].stamp_s;
    scans.push_back(std::move(scan));
  }
  return scans;
}

// ---- The table -------------------------------------------------------------------------------

/// One line of the table: a world run with one odometry.
void PrintRow(const std::string& world, const std::string& odometry_name, std::size_t scans,
              const eval::ReferenceRelations& relations, const Scores& odometry,
              const Scores& navmap, double median_ms, const std::string& corridor,
              const std::string& verdict) {
  const double odo = odometry.all.translational_m.mean;
  char ratio[32] = "–";
  if (odo > 1e-9) std::snprintf(ratio, sizeof ratio, "%.3f", navmap.all.translational_m.mean / odo);
  std::printf("| %s | %s | %zu / %zu | %s | %s | %s | %s | %s | %.3f | %s | %s |\n",
              world.c_str(), odometry_name.c_str(), scans, relations.revisits.size(),
              MeanPair(odometry.local).c_str(), MeanPair(odometry.all).c_str(),
              MeanPair(navmap.local).c_str(),
              MeanPair(navmap.all).c_str(), ratio, median_ms, corridor.c_str(), verdict.c_str());
}

void RunCase(const Case& c, bool keyframes, const sim::SimSensorParams& scanner) {
  const eval::Trajectory truth =
      keyframes ? Keyframes(Drive(c.world, c.waypoints, kKeyframeDriveScale * c.max_scans))
                : Drive(c.world, c.waypoints, c.max_scans);
  const std::vector<navmap::Scan> scans = SimulateScans(c, truth, scanner);
  eval::ReferenceRelationsParams rp;
  rp.revisit_min_dt_s = 10.0;  // drives of 40-100 s: revisits after at least 100 scans
  const eval::ReferenceRelations relations = eval::MakeReferenceRelations(truth, rp);

  eval::OdometryNoiseParams noise;  // bench/corrupt_log's model
  noise.seed = c.seed;
  const eval::Trajectory corrupted = eval::CorruptOdometry(truth, noise);
  const Scores odo = Score(corrupted, relations);
  const Run noisy = Map(scans, corrupted);
  const Scores nav = Score(noisy.estimate, relations);
  const double ratio = nav.all.translational_m.mean / odo.all.translational_m.mean;
  char verdict[64] = "no target";
  if (c.target_ratio > 0.0) {
    std::snprintf(verdict, sizeof verdict, "%s (<= %.2fx)",
                  ratio <= c.target_ratio ? "met" : "**missed**", c.target_ratio);
  }
  PrintRow(c.name, "corrupted", truth.size(), relations, odo, nav, noisy.median_ms, "–", verdict);

  const Run exact = Map(scans, truth);
  const Scores nav_exact = Score(exact.estimate, relations);
  std::string corridor = "–", exact_verdict = "–";
  if (c.corridor) {
    const AxisErrors e = Axis(exact.estimate, truth);
    const double length_m = PathLength(truth);
    char text[160];
    std::snprintf(text, sizeof text,
                  "along-axis drift: final %.4f m, max %.4f m = %.4f %% of %.1f m",
                  e.final_along_m, e.max_along_m, 100.0 * e.max_along_m / length_m, length_m);
    corridor = text;
    exact_verdict =
        e.max_along_m <= 0.001 * length_m ? "met (<= 0.1 %)" : "**missed** (<= 0.1 %)";
    if (c.target_ratio <= 0.0) exact_verdict = "no target";
  }
  PrintRow(c.name, "exact", truth.size(), relations, Score(truth, relations), nav_exact,
           exact.median_ms, corridor, exact_verdict);
  if (!c.corridor) return;

  eval::OdometryNoiseParams biased;  // only a 2 % scale error
  biased.alpha1 = biased.alpha2 = biased.alpha3 = biased.alpha4 = 0.0;
  biased.scale_error = 0.02;
  biased.heading_drift_rad_per_m = 0.0;
  const eval::Trajectory scaled = eval::CorruptOdometry(truth, biased);
  const Run run = Map(scans, scaled);
  const AxisErrors e = Axis(run.estimate, truth), o = Axis(scaled, truth);
  char text[320];
  std::snprintf(text, sizeof text,
                "along-axis error at the far end: navmap %.3f m, odometry %.3f m (at the end: "
                "%.3f, %.3f m); max cross-axis: navmap %.3f m, odometry %.3f m; max heading: "
                "navmap %.3f deg, odometry %.3f deg",
                e.far_along_m, o.far_along_m, e.final_along_m, o.final_along_m, e.max_cross_m,
                o.max_cross_m, e.max_heading_deg, o.max_heading_deg);
  const bool follows_axis =
      std::abs(e.far_along_m - o.far_along_m) <= 0.1 * std::abs(o.far_along_m);
  const bool holds_scan = e.max_cross_m <= 0.05 && e.max_heading_deg <= 0.5;
  const std::string v = std::string("axis follows odometry: ") +
                        (follows_axis ? "met" : "**missed**") +
                        "; cross-axis and heading: " + (holds_scan ? "met" : "**missed**");
  PrintRow(c.name, "2 % scale", truth.size(), relations, Score(scaled, relations),
           Score(run.estimate, relations), run.median_ms, text, v);
}

}  // namespace

int main(int argc, char** argv) {
  bool keyframes = false, sick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--keyframes") {
      keyframes = true;
    } else if (a == "--sick") {
      sick = true;
    } else if (a == "--close-loops") {
      g_close_loops = true;
    } else {
      std::fprintf(stderr,
                   "sim_mapping: unknown option '%s'\n"
                   "usage: sim_mapping [--keyframes] [--sick] [--close-loops]\n",
                   argv[i]);
      return 2;
    }
  }
  const sim::SimSensorParams scanner = sick ? SickLms() : sim::HokuyoUtm30lx();
  try {
    std::printf(
        "| world | odometry | scans / revisits | odometry local [m / deg] "
        "| odometry all [m / deg] | navmap local [m / deg] | navmap all [m / deg] "
        "| navmap / odometry, all (translation) | median ms per scan | corridor | target |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Case& c : Cases()) {
      RunCase(c, keyframes, scanner);
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sim_mapping: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
