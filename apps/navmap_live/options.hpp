#pragma once
// Command-line options of navmap_live.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "navmap/live/cola.hpp"
#include "navmap/matching/incremental_mapper.hpp"

namespace navmap_live {

constexpr int kExitOk = 0, kExitRuntime = 1, kExitUsage = 2, kExitInput = 3;

struct Options {
  std::string host, port;
  navmap::live::ColaProtocol protocol = navmap::live::ColaProtocol::kColaA;
  navmap::MapperParams params;
  navmap::Algorithm stream_algorithm = navmap::Algorithm::kLt;  // sef or lt
  navmap::SensorModel sensor;
  navmap::Pose2 T_robot_sensor;
  std::string trajectory, map_json, svg;
  bool exit_on_eof = false;
  double max_backoff_s = 5.0;
  int status = -1;  // -1: when stderr is a terminal
};

inline void Usage(FILE* f) {
  std::fprintf(
      f,
      "usage: navmap_live --sick tcp://HOST:PORT [--protocol cola-a|cola-b]\n"
      "                   [--matcher segment-segment|segment-point|point-point]\n"
      "                   [--algorithm sef|lt|iepf] [--stream-segmenter sef|lt]\n"
      "                   [--map out.json] [--svg out.svg] [--trajectory out.tum]\n"
      "                   [--max-range-m M] [--min-range-m M] [--range-noise-m S]\n"
      "                   [--sensor-pose X,Y,YAW] [--max-backoff-s S] [--exit-on-eof]\n"
      "                   [--status|--no-status]\n"
      "Connects to a SICK LMS1xx/5xx/TiM scanner, starts LMDscandata streaming and tracks the\n"
      "pose and the polygonal map live (no odometry: constant-velocity prediction). Reconnects\n"
      "after a lost connection; Ctrl-C writes the outputs and exits 0.\n"
      "  --protocol         framing (default cola-a)\n"
      "  --algorithm        the mapper's segmenter of each completed scan (default iepf)\n"
      "  --stream-segmenter the successive segmenter fed beam by beam (default lt)\n"
      "  --sensor-pose      mounting of the scanner on the robot (default 0,0,0)\n"
      "  --exit-on-eof      when the scanner closes the connection, write outputs and exit 0\n");
}

[[noreturn]] inline void UsageError(const std::string& what) {
  std::fprintf(stderr, "navmap_live: error: %s\n", what.c_str());
  Usage(stderr);
  std::exit(kExitUsage);
}

inline double Number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    UsageError(flag + ": not a number: " + text);
  return v;
}

inline void ParseEndpoint(const std::string& url, Options& o) {
  const std::string scheme = "tcp://";
  if (url.rfind(scheme, 0) != 0) UsageError("--sick: expected tcp://HOST:PORT, got " + url);
  const std::string rest = url.substr(scheme.size());
  const std::size_t colon = rest.rfind(':');
  o.host = colon == std::string::npos ? rest : rest.substr(0, colon);
  o.port = colon == std::string::npos ? "2111" : rest.substr(colon + 1);
  if (o.host.empty() || o.port.empty()) UsageError("--sick: expected tcp://HOST:PORT, got " + url);
}

inline navmap::Pose2 ParsePose(const std::string& flag, const std::string& text) {
  double v[3];
  std::size_t begin = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', begin);
    if ((k < 2) == (comma == std::string::npos))
      UsageError(flag + ": expected X,Y,YAW, got " + text);
    v[k] = Number(
        flag, text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    begin = comma + 1;
  }
  return {v[0], v[1], v[2]};
}

inline Options ParseArgs(int argc, char** argv) {
  Options o;
  o.params.use_odometry = false;
  bool have_sick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) UsageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      Usage(stdout);
      std::exit(kExitOk);
    } else if (a == "--sick") {
      ParseEndpoint(value(), o);
      have_sick = true;
    } else if (a == "--protocol") {
      const std::string name = value();
      if (!navmap::live::ParseColaProtocol(name, o.protocol)) {
        UsageError("--protocol: unknown protocol '" + name + "' (cola-a or cola-b)");
      }
    } else if (a == "--matcher") {
      const std::string name = value();
      const auto m = navmap::ParseMatcher(name);
      if (!m) UsageError("--matcher: unknown matcher '" + name + "'");
      o.params.correlator.matcher = *m;
    } else if (a == "--algorithm") {
      const std::string name = value();
      const auto alg = navmap::ParseAlgorithm(name);
      if (!alg) UsageError("--algorithm: unknown algorithm '" + name + "' (sef, lt or iepf)");
      o.params.segmenter.algorithm = *alg;
    } else if (a == "--stream-segmenter") {
      const std::string name = value();
      const auto alg = navmap::ParseAlgorithm(name);
      if (!alg || *alg == navmap::Algorithm::kIepf) {
        UsageError("--stream-segmenter: '" + name + "' is not successive (sef or lt)");
      }
      o.stream_algorithm = *alg;
    } else if (a == "--trajectory") {
      o.trajectory = value();
    } else if (a == "--map") {
      o.map_json = value();
    } else if (a == "--svg") {
      o.svg = value();
    } else if (a == "--max-range-m") {
      o.sensor.max_range_m = Number(a, value());
    } else if (a == "--min-range-m") {
      o.sensor.min_range_m = Number(a, value());
    } else if (a == "--range-noise-m") {
      o.sensor.range_noise_m = Number(a, value());
      if (!(o.sensor.range_noise_m > 0)) UsageError("--range-noise-m: must be > 0");
    } else if (a == "--sensor-pose") {
      o.T_robot_sensor = ParsePose(a, value());
    } else if (a == "--max-backoff-s") {
      o.max_backoff_s = Number(a, value());
      if (!(o.max_backoff_s > 0)) UsageError("--max-backoff-s: must be > 0");
    } else if (a == "--exit-on-eof") {
      o.exit_on_eof = true;
    } else if (a == "--status") {
      o.status = 1;
    } else if (a == "--no-status") {
      o.status = 0;
    } else {
      UsageError("unknown option " + a);
    }
  }
  if (!have_sick) UsageError("no --sick tcp://HOST:PORT given");
  if (!(o.sensor.max_range_m > o.sensor.min_range_m))
    UsageError("--max-range-m: must be > --min-range-m");
  if (o.status < 0) o.status = isatty(STDERR_FILENO) ? 1 : 0;
  return o;
}

}  // namespace navmap_live
