#pragma once
// `--config FILE` and `--print-config` of the tools: the keys of their parameter structs,
// generated from the structs' tables (navmap/params/config.hpp), and the sensor keys.
// `--print-config` prints every key with its effective value, and that output is valid
// `--config` input giving the same parameters.

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/sensor_flags.hpp"
#include "common/tool_main.hpp"
#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/params/config.hpp"

namespace navmap_apps {

using navmap::params::ConfigKeys;

/// The shortest text of a number d with d / per == v, among v * per and its nearest doubles
/// (for a value set by a flag: 270 deg, not 270.00000000000006).
inline std::string Written(double v, double per) {
  const double d0 = v * per;
  std::string best = navmap::params::FormatNumber(d0);
  bool exact = d0 / per == v;
  for (const double towards : {HUGE_VAL, -HUGE_VAL}) {
    double d = d0;
    for (int i = 0; i < 2; ++i) {
      d = std::nextafter(d, towards);
      const std::string text = navmap::params::FormatNumber(d);
      if (d / per == v && (!exact || text.size() < best.size())) {
        best = text;
        exact = true;
      }
    }
  }
  return best;
}

/// A key of an optional number stored in a unit `per` times smaller than the one written
/// (degrees for radians: stored = written / per): "auto" (the log and the data decide) or a
/// finite number. The key prints the number it was given while the stored value is still what
/// that number gave, so the printed configuration reads back and prints the same.
inline navmap::params::ConfigKey OptionalKey(const std::string& key, const char* field,
                                             const char* unit, std::optional<double>& v,
                                             double per, const char* help) {
  auto given = std::make_shared<double>(0.0);
  return {key, std::string("SensorOverrides.") + field, "auto or number", unit, "", help, "",
          [&v, per, given](const std::string& text) {
            if (text == "auto") {
              v.reset();
              return std::string();
            }
            const std::string why = navmap::params::ParseNumber(text, *given);
            if (why.empty()) v = *given / per;
            return why;
          },
          [&v, per, given] {
            if (!v) return std::string("auto");
            return *given / per == *v ? navmap::params::FormatNumber(*given) : Written(*v, per);
          }};
}

/// The sensor keys (sensor.max_range_m, ...), as the flags of the same names: the metre keys
/// from the table of SensorOverrides, the field of view (in degrees, as --fov-deg) and the
/// pose by hand.
inline void AddSensorKeys(ConfigKeys& keys, navmap::io::SensorOverrides& o) {
  using navmap::io::SensorOverrides;
  navmap::params::ForEachField<SensorOverrides>([&](const auto& f) {
    if (f.member != &SensorOverrides::fov_rad) keys.AddField("sensor.", o, f);
  });
  keys.AddKey(OptionalKey("sensor.fov_deg", "fov_rad", "deg", o.fov_rad, kDegPerRad,
                          "field of view of FLASER/RLASER scans"));
  auto& pose = o.T_robot_sensor;
  keys.AddKey({"sensor.pose", "SensorOverrides.T_robot_sensor", "auto or X,Y,YAW", "m, m, rad",
               "", "mounting of the scanner on the robot", "",
               [&pose](const std::string& text) {
                 if (text == "auto") {
                   pose.reset();
                   return std::string();
                 }
                 navmap::Pose2 p;
                 const std::string why = ParsePoseText(text, p);
                 if (why.empty()) pose = p;
                 return why;
               },
               [&pose] {
                 if (!pose) return std::string("auto");
                 using navmap::params::FormatNumber;
                 return FormatNumber(pose->x()) + "," + FormatNumber(pose->y()) + "," +
                        FormatNumber(pose->theta());
               }});
}

/// The mapper's keys as navmap 0.1's `--print-config` wrote them (and as the tools' flags are
/// named), so that a configuration saved then still reads.
inline void AddMapperAliases(ConfigKeys& keys) {
  keys.AddAlias("matcher", "correlator.matcher");
  keys.AddAlias("algorithm", "segmenter.algorithm");
  keys.AddRetired("correlator.degenerate_ratio",
                  "replaced by correlator.min_observed_points (navmap 0.2), ignored");
}

/// Loads `config` (when given) into the structs behind `keys`, then checks `validate()`'s
/// violations; prints the retired keys' warnings as `tool: warning: <what>` and throws
/// UsageError (`<file>:<line>: <what>`) on any error.
template <typename Validate>
void LoadConfig(const char* tool, ConfigKeys& keys, const std::string& config,
                Validate&& validate) {
  try {
    if (!config.empty()) keys.Load(config);
    for (const std::string& line : keys.retired_lines()) {
      std::fprintf(stderr, "%s: warning: %s\n", tool, line.c_str());
    }
    keys.ThrowIfInvalid(validate());
  } catch (const navmap::Error& e) {
    throw UsageError(e.what());
  }
}

/// `--print-config`: a comment naming the tool, then every key.
inline void PrintConfig(FILE* f, const char* tool, const ConfigKeys& keys) {
  std::fprintf(f, "# %s --print-config: every key with its effective value\n%s", tool,
               keys.Print().c_str());
}

/// The violations of the parameter structs, all of them.
template <typename... Params>
std::vector<navmap::Violation> Violations(const Params&... params) {
  std::vector<navmap::Violation> all;
  for (const std::vector<navmap::Violation>& v : {params.Validate()...}) {
    all.insert(all.end(), v.begin(), v.end());
  }
  return all;
}

/// `--config` and `--print-config` of a tool whose parameters are `params`: loads the file into
/// them and checks them (LoadConfig); under --print-config prints every key and returns false,
/// else returns true (the tool runs).
template <typename... Params>
bool Configure(const char* tool, ConfigKeys& keys, const CommonFlags& flags,
               const Params&... params) {
  LoadConfig(tool, keys, flags.config, [&] { return Violations(params...); });
  if (!flags.print_config) return true;
  PrintConfig(stdout, tool, keys);
  return false;
}

}  // namespace navmap_apps
