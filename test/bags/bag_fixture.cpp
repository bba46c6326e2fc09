// The C++ side of the bag test fixtures: it dumps a log's scans as navmap reads them (no
// sensor-model resolution) for test/bags/make_bags.py, which writes them into ROS bags with
// the rosbags and mcap packages, and it writes the simulated CARMEN log those tests replay.
//
//   navmap_bag_fixture dump LOG OUT.jsonl
//   navmap_bag_fixture simulate OUT.log      (and OUT.truth.tum, the true robot poses)
//
// One JSON object per scan: stamp [s], angle_min / angle_max [rad] (the first and last beam),
// range_min / range_max [m] (null: not stated), ranges [m] (null where not finite), status
// (BeamStatus), odom [x, y, theta] or null, sensor [x, y, theta].

#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include "navmap/geometry/angles.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace {

using navmap::kPi;

std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string PoseJson(const navmap::Pose2& T) {
  return "[" + Num(T.x()) + ", " + Num(T.y()) + ", " + Num(T.theta()) + "]";
}

int Dump(const std::string& log, const std::string& out_path) {
  navmap::io::ReaderOptions options;
  options.strict = true;
  const navmap::io::LogFormat format = navmap::io::DetectFormat(log);
  auto reader = format == navmap::io::LogFormat::kCarmen ? navmap::io::OpenRawCarmenLog(log, options)
                                                          : navmap::io::OpenRawMrptRawlog(log, options);
  std::ofstream out(out_path);
  navmap::Scan scan;
  long n = 0;
  while (reader->Next(scan)) {
    out << "{\"stamp\": " << Num(scan.stamp_s) << ", \"angle_min\": " << Num(scan.angles_rad.front())
        << ", \"angle_max\": " << Num(scan.angles_rad.back())
        << ", \"range_min\": " << (scan.sensor.min_range_m > 0 ? Num(scan.sensor.min_range_m) : "null")
        << ", \"range_max\": " << Num(scan.sensor.max_range_m) << ", \"ranges\": [";
    for (std::size_t i = 0; i < scan.size(); ++i) out << (i ? ", " : "") << Num(scan.ranges_m[i]);
    out << "], \"status\": [";
    for (std::size_t i = 0; i < scan.size(); ++i) out << (i ? ", " : "") << static_cast<int>(scan.status[i]);
    out << "], \"odom\": " << (scan.T_odom_robot ? PoseJson(*scan.T_odom_robot) : "null")
        << ", \"sensor\": " << PoseJson(scan.T_robot_sensor) << "}\n";
    ++n;
  }
  std::cerr << "navmap_bag_fixture: " << n << " scans of " << log << " in " << out_path << "\n";
  return out ? 0 : 1;
}

// A 14 m x 9 m hall with a central block and pillars; 150 scans around an ellipse, SICK PLS
// (361 beams over 180 deg, sigma 5 cm), readings in mm, odometry with 3 % and 1 deg noise.
int Simulate(const std::string& out_path) {
  navmap::sim::World world;
  world.AddRoom({{0, 0}, {14, 0}, {14, 9}, {0, 9}});
  world.AddBox(Eigen::Vector2d(6.0, 3.8), Eigen::Vector2d(8.0, 5.2));
  world.AddBox(navmap::Pose2(11.5, 1.2, 0.5), 0.6, 0.6);
  const navmap::sim::Simulator simulator(navmap::sim::SickPls());
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::ofstream out(out_path);
  std::ofstream truth_out(out_path + ".truth.tum");
  out << "# simulated hall, written by navmap_bag_fixture\n";
  navmap::Pose2 odom, last;
  const int steps = 150;
  for (int k = 0; k < steps; ++k) {
    const double a = 2 * kPi * k / 100.0;
    const navmap::Pose2 truth(7.0 + 4.5 * std::cos(a), 4.5 + 2.8 * std::sin(a), a + kPi / 2);
    if (k == 0) {
      odom = truth;
    } else {
      const navmap::Pose2 u = last.Between(truth);
      const double d = u.translation().norm();
      odom = odom * navmap::Pose2(u.x() + 0.03 * d * noise(rng), u.y() + 0.03 * d * noise(rng),
                                  u.theta() + 0.0175 * noise(rng));
    }
    last = truth;
    const navmap::sim::SimulatedScan s = simulator.Simulate(world, truth, 100 + static_cast<std::uint64_t>(k));
    char buf[64];
    out << "FLASER " << s.scan.size();
    for (std::size_t i = 0; i < s.scan.size(); ++i) {
      const double r = s.scan.valid(i) ? s.scan.ranges_m[i] : 81.91;
      std::snprintf(buf, sizeof(buf), " %.3f", r);
      out << buf;
    }
    std::snprintf(buf, sizeof(buf), " %.6f %.6f %.6f", odom.x(), odom.y(), odom.theta());
    out << buf << buf;
    std::snprintf(buf, sizeof(buf), " %.6f host %.6f\n", 1000.0 + 0.1 * k, 1000.0 + 0.1 * k);
    out << buf;
    char tum[160];
    std::snprintf(tum, sizeof(tum), "%.6f %.9f %.9f 0 0 0 %.12f %.12f\n", 1000.0 + 0.1 * k, truth.x(),
                  truth.y(), std::sin(truth.theta() / 2), std::cos(truth.theta() / 2));
    truth_out << tum;
  }
  return out && truth_out ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "dump" && argc == 4) return Dump(argv[2], argv[3]);
    if (mode == "simulate" && argc == 3) return Simulate(argv[2]);
    std::cerr << "usage: navmap_bag_fixture dump LOG OUT.jsonl | simulate OUT.log\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "navmap_bag_fixture: " << e.what() << "\n";
    return 1;
  }
}
