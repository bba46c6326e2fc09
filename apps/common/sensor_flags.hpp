#pragma once
// The sensor-model flags shared by the tools (--max-range-m, --min-range-m, --range-noise-m,
// --range-noise-per-m, --sensor-pose, --fov-deg), and the summary of the sensor model a reader
// used: each value and where it came from (the log, the data, a flag or the default).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/cli.hpp"
#include "common/json.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/io/log_reader.hpp"

namespace navmap_apps {

constexpr double kDegPerRad = 180.0 / navmap::kPi;

/// Parses "X,Y,YAW" (metres, metres, radians); returns "" or what is wrong.
inline std::string ParsePoseText(const std::string& text, navmap::Pose2& pose) {
  double v[3];
  std::size_t begin = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', begin);
    if ((k < 2) == (comma == std::string::npos)) return "expected X,Y,YAW, got '" + text + "'";
    const std::string part =
        text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    char* end = nullptr;
    v[k] = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v[k])) return "not a number: '" + part + "'";
    begin = comma + 1;
  }
  pose = navmap::Pose2(v[0], v[1], v[2]);
  return "";
}

/// The usage lines of the sensor flags.
inline const char* SensorFlagsUsage() {
  return "  --max-range-m M   readings at or above are no return (default: the log's, unless the\n"
         "                    data contradicts it, or the no-return code found in the data)\n"
         "  --min-range-m M   readings below are invalid (default: the log's, else 0)\n"
         "  --range-noise-m S 1-sigma range noise (default: the log's, else estimated from the "
         "scans)\n"
         "  --range-noise-per-m G  its growth per metre of range (default: estimated from the\n"
         "                    scans); IEPF's and LT's thresholds grow by at most 3 G per metre\n"
         "  --sensor-pose X,Y,YAW  mounting of the scanner on the robot [m, m, rad]\n"
         "  --fov-deg F       field of view of FLASER/RLASER scans (default 180)\n"
         "  --infer-scans N   scans read ahead to infer the no-return code and the range noise\n"
         "                    (default 100, at most 10000; navmap_live holds as many back)\n";
}

/// The most scans a tool reads ahead (navmap_replay, navmap_segment) or holds back
/// (navmap_live) to infer the sensor model: 10000 is 2 min of a scanner at 75 Hz.
inline constexpr int kMaxInferScans = 10000;

/// Takes --infer-scans N (a whole number in [1, kMaxInferScans]) if it is the current argument.
inline bool TakeInferScansFlag(ArgParser& args, int& infer_scans) {
  if (args.arg() != "--infer-scans") return false;
  const double n = args.Number();
  if (!(n >= 1 && n <= kMaxInferScans && n == std::floor(n)))
    args.Fail("--infer-scans: must be a whole number in [1, " + std::to_string(kMaxInferScans) +
              "]");
  infer_scans = static_cast<int>(n);
  return true;
}

/// Takes the current argument if it is a sensor flag; false if it is not one.
inline bool TakeSensorFlag(ArgParser& args, navmap::io::SensorOverrides& o) {
  const std::string a = args.arg();
  if (a == "--max-range-m") {
    o.max_range_m = args.Number();
  } else if (a == "--min-range-m") {
    o.min_range_m = args.Number();
  } else if (a == "--range-noise-m") {
    o.range_noise_m = args.Number();
  } else if (a == "--range-noise-per-m") {
    o.range_noise_per_m = args.Number();
  } else if (a == "--fov-deg") {
    o.fov_rad = args.Number() / kDegPerRad;
  } else if (a == "--sensor-pose") {
    navmap::Pose2 pose;
    const std::string why = ParsePoseText(args.Value(), pose);
    if (!why.empty()) args.Fail(a + ": " + why);
    o.T_robot_sensor = pose;
  } else {
    return false;
  }
  return true;
}

/// The usage lines of the ROS bag flags.
inline const char* BagFlagsUsage() {
  return "  --scan-topic T    ROS bags: the sensor_msgs/LaserScan topic (default: the only one)\n"
         "  --odom-topic T    ROS bags: the nav_msgs/Odometry topic, or /tf (default: the only\n"
         "                    Odometry topic, else /tf)\n"
         "  --odom-frame F    ROS bags: the odometry's frame (default: the Odometry's, else odom)\n"
         "  --base-frame F    ROS bags: the robot's frame (default: the Odometry's child, else "
         "base_link)\n"
         "  --laser-frame F   ROS bags: the scanner's frame (default: the LaserScan's)\n";
}

/// Takes the current argument if it is a bag flag; false if it is not one.
inline bool TakeBagFlag(ArgParser& args, navmap::io::BagOptions& o) {
  const std::string a = args.arg();
  std::string* field = a == "--scan-topic"    ? &o.scan_topic
                       : a == "--odom-topic"  ? &o.odom_topic
                       : a == "--odom-frame"  ? &o.odom_frame
                       : a == "--base-frame"  ? &o.base_frame
                       : a == "--laser-frame" ? &o.laser_frame
                                              : nullptr;
  if (field == nullptr) return false;
  *field = args.Value();
  if (field->empty()) args.Fail(a + ": empty");
  return true;
}

/// "81.91 m (inferred)" and the like.
inline std::string ValueText(double v, const char* unit, navmap::io::ValueSource source) {
  char buf[80];
  if (std::isinf(v)) {
    std::snprintf(buf, sizeof buf, "none (%s)", navmap::io::ToString(source));
  } else {
    std::snprintf(buf, sizeof buf, "%.6g %s (%s)", v, unit, navmap::io::ToString(source));
  }
  return buf;
}

/// "0.0102 m (inferred), from 361 scans, growing 0.0037 m per m (inferred)" and the like: the
/// range noise, where it came from, and how it grows with range (IEPF's and LT's thresholds
/// grow by at most 3 times that; nothing is said while the growth is not known, < 0).
inline std::string RangeNoiseText(const navmap::io::SensorReport& s) {
  using navmap::io::ValueSource;
  std::string noise = ValueText(s.range_noise_m, "m", s.range_noise_source);
  if (s.range_noise_source == ValueSource::kInferred) {
    noise += ", from " + std::to_string(s.range_noise_scans) + " scans";
  }
  if (s.range_noise_per_m > 0.0) {
    noise += ", growing " + ValueText(s.range_noise_per_m, "m per m", s.range_noise_per_m_source);
  } else if (s.range_noise_per_m == 0.0) {
    noise += ", not growing with range (" + std::string(ToString(s.range_noise_per_m_source)) + ")";
  }
  return noise;
}

inline void PrintSensorReport(FILE* f, const navmap::io::SensorReport& s) {
  const std::string noise = RangeNoiseText(s);
  std::fprintf(
      f, "sensor: max range %s, min range %s, range noise %s, fov %s, pose %.3g,%.3g,%.3g (%s)\n",
      ValueText(s.max_range_m, "m", s.max_range_source).c_str(),
      ValueText(s.min_range_m, "m", s.min_range_source).c_str(), noise.c_str(),
      ValueText(s.fov_rad * kDegPerRad, "deg", s.fov_source).c_str(), s.T_robot_sensor.x(),
      s.T_robot_sensor.y(), s.T_robot_sensor.theta(), navmap::io::ToString(s.sensor_pose_source));
  if (s.no_return_code_m) {
    std::fprintf(f, "no return: code %.6g m (%s), %ld beams in all\n", *s.no_return_code_m,
                 s.no_return_rule.c_str(), s.no_return_beams);
  } else {
    std::fprintf(f, "no return: no code found in the data, %ld beams at or beyond the max range\n",
                 s.no_return_beams);
  }
  std::fprintf(f, "timestamps: %s (%ld zero, %ld repeated, %ld going back, %ld not finite)\n",
               navmap::io::ToString(s.timestamps), s.stamps_zero, s.stamps_repeated, s.stamps_back,
               s.stamps_not_finite);
  for (const std::string& note : s.notes) std::fprintf(f, "  %s\n", note.c_str());
}

/// {"value": v, "source": "log"} and the like: a value of the sensor model and where it came from.
inline std::string SourcedJson(double v, navmap::io::ValueSource source) {
  return "{\"value\": " + JsonNumber(v) + ", \"source\": \"" + navmap::io::ToString(source) + "\"}";
}

/// The range noise of the sensor report as JSON members ("range_noise_m": ...,
/// "range_noise_scans": ..., "range_noise_per_m": ..., its value null while not known), the
/// counterpart of RangeNoiseText.
inline std::string RangeNoiseJsonMembers(const navmap::io::SensorReport& s) {
  return "\"range_noise_m\": " + SourcedJson(s.range_noise_m, s.range_noise_source) +
         ", \"range_noise_scans\": " + std::to_string(s.range_noise_scans) +
         ", \"range_noise_per_m\": " +
         SourcedJson(s.range_noise_per_m >= 0.0 ? s.range_noise_per_m : std::nan(""),
                     s.range_noise_per_m_source);
}

/// The sensor report as one JSON object.
inline std::string SensorReportJson(const navmap::io::SensorReport& s) {
  using navmap::io::ToString;
  return "{\"max_range_m\": " + SourcedJson(s.max_range_m, s.max_range_source) +
         ", \"min_range_m\": " + SourcedJson(s.min_range_m, s.min_range_source) + ", " +
         RangeNoiseJsonMembers(s) +
         ", \"fov_deg\": " + SourcedJson(s.fov_rad * kDegPerRad, s.fov_source) +
         ", \"sensor_pose\": {\"value\": [" + JsonNumber(s.T_robot_sensor.x()) + ", " +
         JsonNumber(s.T_robot_sensor.y()) + ", " + JsonNumber(s.T_robot_sensor.theta()) +
         "], \"source\": \"" + ToString(s.sensor_pose_source) + "\"}" + ", \"no_return_code_m\": " +
         (s.no_return_code_m ? JsonNumber(*s.no_return_code_m) : "null") +
         ", \"no_return_rule\": " + JsonString(s.no_return_rule) +
         ", \"no_return_beams\": " + std::to_string(s.no_return_beams) +
         ", \"timestamps\": {\"status\": \"" + ToString(s.timestamps) +
         "\", \"zero\": " + std::to_string(s.stamps_zero) +
         ", \"repeated\": " + std::to_string(s.stamps_repeated) +
         ", \"going_back\": " + std::to_string(s.stamps_back) +
         ", \"not_finite\": " + std::to_string(s.stamps_not_finite) + "}" + ", \"notes\": " +
         JsonStringArray(s.notes) + "}";
}

}  // namespace navmap_apps
