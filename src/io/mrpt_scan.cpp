/// @file
/// Conversions of MRPT objects into navmap's (mrpt_scan.hpp). See mrpt_reader.cpp for the beam
/// classification.

#include "mrpt_scan.hpp"

#include <mrpt/core/Clock.h>

#include <cmath>
#include <cstring>
#include <exception>

#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"

namespace navmap::io::rawlog {
namespace {

constexpr double kTwoPi = 2.0 * kPi;
/// An observation that stores stdError = 0 does not state its noise (OpenMrptRawlog infers it).
constexpr double kNotStatedRangeNoiseM = 0.0;

/// The status of a beam MRPT flags invalid, see mrpt_reader.cpp.
BeamStatus InvalidBeamStatus(double range_m, double max_range_m) {
  if (!std::isfinite(range_m)) return BeamStatus::kNotFinite;
  if (range_m >= max_range_m) return BeamStatus::kMaxRange;
  return BeamStatus::kNonPositive;
}

/// Why the fields of `obs` other than its beams are unusable, or "".
std::string CheckScanFields(const mrpt::obs::CObservation2DRangeScan& obs) {
  const std::size_t n = obs.getScanSize();
  const auto& pose = obs.sensorPose;
  if (n < 2) return std::to_string(n) + " beams, at least 2 needed for the beam spacing";
  if (n > limits::kMaxBeamsPerScan) {
    return std::to_string(n) + " beams exceed limits::kMaxBeamsPerScan";
  }
  const double aperture = obs.aperture;
  if (!(std::isfinite(aperture) && aperture > 0.0 && aperture <= kTwoPi + 1e-6)) {
    return "aperture " + std::to_string(aperture) + " rad is not in (0, 2 pi]";
  }
  if (aperture / static_cast<double>(n - 1) < limits::kMinAngularStepRad) {
    return "beam spacing below limits::kMinAngularStepRad";
  }
  if (!(obs.maxRange > 0.0f && obs.maxRange <= limits::kMaxRangeM)) {
    return "maxRange " + std::to_string(obs.maxRange) + " is not in (0, limits::kMaxRangeM]";
  }
  if (!PoseWithinLimits(pose.x(), pose.y(), pose.yaw())) return "sensorPose out of range";
  if (!limits::Within(mrpt::Clock::toDouble(obs.timestamp), limits::kMaxStampS)) {
    return "timestamp out of range";
  }
  return {};
}

}  // namespace

std::string ShortClassName(const std::string& name) {
  const std::size_t colon = name.rfind("::");
  return colon == std::string::npos ? name : name.substr(colon + 2);
}

std::string SummarizeException(const std::string& what) {
  std::string innermost;
  std::string classes;
  std::size_t begin = 0;
  while (begin < what.size()) {
    std::size_t end = what.find('\n', begin);
    if (end == std::string::npos) end = what.size();
    std::string line = what.substr(begin, end - begin);
    begin = end + 1;
    const std::size_t message = line.find("Message:");
    if (message == std::string::npos) continue;
    const std::size_t text = line.find_first_not_of(' ', message + std::strlen("Message:"));
    line = text == std::string::npos ? std::string() : line.substr(text);
    constexpr const char* kObject = "typed object '";  // "... parsing typed object 'X' from"
    const std::size_t object = line.find(kObject);
    if (object != std::string::npos) {
      const std::size_t name_begin = object + std::strlen(kObject);
      const std::size_t name_end = line.find('\'', name_begin);
      if (name_end != std::string::npos) {
        classes += (classes.empty() ? "" : " > ") + line.substr(name_begin, name_end - name_begin);
      }
    }
    innermost = line;
  }
  if (innermost.empty()) innermost = what.substr(0, what.find('\n'));
  return "read failed: " + innermost + (classes.empty() ? "" : " (while reading " + classes + ")");
}

bool PoseWithinLimits(double x_m, double y_m, double theta_rad) {
  return limits::Within(x_m, limits::kMaxCoordinateM) &&
         limits::Within(y_m, limits::kMaxCoordinateM) && std::isfinite(theta_rad);
}

std::string ConvertScan(const mrpt::obs::CObservation2DRangeScan& obs, Scan& scan) {
  try {
    std::string why = CheckScanFields(obs);
    if (!why.empty()) return why;
    const std::size_t n = obs.getScanSize();
    const double aperture = obs.aperture;
    const double max_range = obs.maxRange;
    SensorModel sensor;
    sensor.angular_resolution_rad = aperture / static_cast<double>(n - 1);
    sensor.min_range_m = 0.0;
    sensor.max_range_m = max_range;
    sensor.range_noise_m =
        std::isfinite(obs.stdError) && obs.stdError > 0.0f && obs.stdError <= limits::kMaxRangeM
            ? obs.stdError
            : kNotStatedRangeNoiseM;
    scan.ranges_m.resize(n);
    scan.angles_rad.resize(n);
    scan.status.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = obs.rightToLeft ? k : n - 1 - k;
      const double range = obs.getScanRange(i);  // asserts that i fits the stored arrays
      if (std::isfinite(range) && std::fabs(range) > limits::kMaxRangeM) {
        return "range " + std::to_string(range) + " m beyond limits::kMaxRangeM";
      }
      scan.ranges_m[k] = range;
      scan.angles_rad[k] = -0.5 * aperture + static_cast<double>(k) * sensor.angular_resolution_rad;
      scan.status[k] = obs.getScanRangeValidity(i) ? ClassifyBeam(range, sensor)
                                                   : InvalidBeamStatus(range, max_range);
    }
    scan.sensor = sensor;
    scan.stamp_s = mrpt::Clock::toDouble(obs.timestamp);
    scan.T_odom_robot.reset();
    const auto& pose = obs.sensorPose;
    scan.T_robot_sensor = Pose2(pose.x(), pose.y(), pose.yaw());  // pitch and roll are ignored
    scan.source = "CObservation2DRangeScan";
    return {};
  } catch (const std::exception& e) {  // MRPT asserts on inconsistent array sizes
    const std::string what = e.what();
    return "inconsistent data: " + what.substr(0, what.find('\n'));
  }
}

}  // namespace navmap::io::rawlog
