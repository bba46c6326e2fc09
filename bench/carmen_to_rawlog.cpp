// carmen_to_rawlog: converts a laser log (CARMEN or MRPT, read with navmap::io::OpenLog) into an
// MRPT rawlog in the actions + sensory frames layout, keeping the log's own timestamps.
//
// MRPT 2.5.8's carmen2rawlog stamps every observation with the conversion time, which breaks
// icp-slam's pose extrapolation; this tool exists for bench/compare_icp_slam.
//
//   carmen_to_rawlog LOG OUT.rawlog [--stamps STAMPS.txt]
//
// For every scan it writes one CActionCollection holding a CActionRobotMovement2D (the odometry
// increment since the previous scan, zero for the first scan or without odometry; Gaussian
// motion model with MRPT's defaults) and one CSensoryFrame holding a CObservation2DRangeScan
// (every beam, right to left, aperture from the first to the last beam, the log's maxRange, a
// validity flag per beam). Both carry the scan's stamp (mrpt::Clock::fromDouble). So the k-th
// entry icp-slam processes is the k-th scan, and --stamps writes the k-th stamp on line k.
// OUT ending in .gz is gzip-compressed.
//
// Exit codes: 0 ok, 1 runtime error, 2 usage, 3 unreadable input.

#include <mrpt/core/Clock.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <optional>
#include <string>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"

namespace {

constexpr int kExitOk = 0, kExitRuntime = 1, kExitUsage = 2, kExitInput = 3;

struct Options {
  std::string log, rawlog, stamps;
};

struct Counts {
  long scans = 0;
  long without_odometry = 0;  ///< scans written with a zero odometry increment
  long invalid_beams = 0;
  long beams = 0;
};

[[noreturn]] void UsageError(const std::string& what) {
  std::fprintf(stderr,
               "carmen_to_rawlog: error: %s\n"
               "usage: carmen_to_rawlog LOG OUT.rawlog [--stamps STAMPS.txt]\n",
               what.c_str());
  std::exit(kExitUsage);
}

Options ParseArgs(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--stamps") {
      if (i + 1 >= argc) UsageError("--stamps needs a value");
      o.stamps = argv[++i];
    } else if (a.size() > 1 && a[0] == '-') {
      UsageError("unknown option " + a);
    } else if (o.log.empty()) {
      o.log = a;
    } else if (o.rawlog.empty()) {
      o.rawlog = a;
    } else {
      UsageError("unexpected argument " + a);
    }
  }
  if (o.rawlog.empty()) UsageError("expected LOG and OUT.rawlog");
  return o;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// The range scan of `scan`: beams right to left over [angles.front(), angles.back()], the
/// centre of that fan as the yaw of the sensor on the robot.
mrpt::obs::CObservation2DRangeScan::Ptr ToMrpt(const navmap::Scan& scan, Counts& counts) {
  auto obs = mrpt::obs::CObservation2DRangeScan::Create();
  const std::size_t n = scan.size();
  const double first = n > 0 ? scan.angles_rad.front() : 0.0;
  const double last = n > 0 ? scan.angles_rad.back() : 0.0;
  obs->aperture = static_cast<float>(last - first);
  obs->rightToLeft = true;
  obs->maxRange = static_cast<float>(scan.sensor.max_range_m);
  obs->stdError = static_cast<float>(scan.sensor.range_noise_m);
  const navmap::Pose2 T_robot_fan =
      scan.T_robot_sensor * navmap::Pose2(0.0, 0.0, 0.5 * (first + last));
  obs->sensorPose =
      mrpt::poses::CPose3D(T_robot_fan.x(), T_robot_fan.y(), 0.0, T_robot_fan.theta(), 0.0, 0.0);
  obs->sensorLabel = scan.source.empty() ? std::string("LASER") : scan.source;
  obs->timestamp = mrpt::Clock::fromDouble(scan.stamp_s);
  obs->resizeScan(n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool valid = scan.valid(i);
    const double r = scan.ranges_m[i];
    // An invalid beam keeps its range when it is a number MRPT can hold, else maxRange.
    obs->setScanRange(
        i, static_cast<float>(std::isfinite(r) && r > 0.0 ? r : scan.sensor.max_range_m));
    obs->setScanRangeValidity(i, valid);
    counts.invalid_beams += valid ? 0 : 1;
  }
  counts.beams += static_cast<long>(n);
  return obs;
}

/// The odometry increment since the previous scan, as an action stamped with the scan's time.
mrpt::obs::CActionCollection Movement(const navmap::Scan& scan,
                                      const std::optional<navmap::Pose2>& T_odom_previous,
                                      Counts& counts) {
  navmap::Pose2 T_previous_current;  // zero increment without odometry
  if (scan.T_odom_robot && T_odom_previous) {
    T_previous_current = T_odom_previous->Between(*scan.T_odom_robot);
  } else if (!scan.T_odom_robot) {
    ++counts.without_odometry;
  }
  mrpt::obs::CActionRobotMovement2D movement;
  movement.computeFromOdometry(mrpt::poses::CPose2D(T_previous_current.x(), T_previous_current.y(),
                                                    T_previous_current.theta()),
                               mrpt::obs::CActionRobotMovement2D::TMotionModelOptions());
  movement.timestamp = mrpt::Clock::fromDouble(scan.stamp_s);
  mrpt::obs::CActionCollection actions;
  actions.insert(movement);
  return actions;
}

int Run(const Options& o) {
  const auto reader = navmap::io::OpenLog(o.log);
  std::unique_ptr<mrpt::io::CStream> out;
  if (EndsWith(o.rawlog, ".gz")) {
    auto gz = std::make_unique<mrpt::io::CFileGZOutputStream>();
    if (!gz->open(o.rawlog)) throw navmap::Error(o.rawlog + ": cannot open for writing");
    out = std::move(gz);
  } else {
    auto plain = std::make_unique<mrpt::io::CFileOutputStream>();
    if (!plain->open(o.rawlog)) throw navmap::Error(o.rawlog + ": cannot open for writing");
    out = std::move(plain);
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> stamps(nullptr, &std::fclose);
  if (!o.stamps.empty()) {
    stamps.reset(std::fopen(o.stamps.c_str(), "w"));
    if (!stamps) throw navmap::Error(o.stamps + ": cannot open for writing");
  }
  auto archive = mrpt::serialization::archiveFrom(*out);
  Counts counts;
  navmap::Scan scan;
  std::optional<navmap::Pose2> T_odom_previous;
  while (reader->Next(scan)) {
    archive << Movement(scan, T_odom_previous, counts);
    mrpt::obs::CSensoryFrame frame;
    frame.insert(ToMrpt(scan, counts));
    archive << frame;
    if (stamps && std::fprintf(stamps.get(), "%.6f\n", scan.stamp_s) < 0) {
      throw navmap::Error(o.stamps + ": cannot write");
    }
    if (scan.T_odom_robot) T_odom_previous = scan.T_odom_robot;
    ++counts.scans;
  }
  out.reset();
  if (stamps && std::fclose(stamps.release()) != 0)
    throw navmap::Error(o.stamps + ": cannot write");
  const navmap::io::ReadDiagnostics& d = reader->diagnostics();
  std::printf(
      "carmen_to_rawlog: %s -> %s: %ld scans (%ld beams, %ld invalid), %ld without odometry "
      "(zero increment); %ld records read, %ld corrupt skipped%s\n",
      o.log.c_str(), o.rawlog.c_str(), counts.scans, counts.beams, counts.invalid_beams,
      counts.without_odometry, d.records, d.corrupt, d.truncated ? ", log truncated" : "");
  for (const std::string& m : d.messages) std::printf("  %s\n", m.c_str());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = ParseArgs(argc, argv);
  try {
    return Run(o);
  } catch (const navmap::ParseError& e) {
    std::fprintf(stderr, "carmen_to_rawlog: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "carmen_to_rawlog: error: %s\n", e.what());
    return kExitRuntime;
  }
}
