#pragma once
/// @file
/// What the end-to-end tests of navmap_live and navmap_scanner_emulator share: the emulator as a
/// child process, navmap_live and navmap_replay runs, and the comparison of trajectories.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include "navmap/eval/trajectory.hpp"

#if defined(NAVMAP_LIVE_BIN)  // the tools are built (NAVMAP_BUILD_APPS)
namespace live_tools {


inline const std::string kLog = std::string(NAVMAP_DATA_DIR) + "/sena_telecom_one_loop.rawlog";

// A prefix for this process's files: ctest runs the tests in parallel processes.
inline std::string Dir() { return ::testing::TempDir() + "navmap_" + std::to_string(getpid()) + "_"; }

inline int Exit(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The files of this process go when it ends.
class RemoveFiles : public ::testing::Environment {
 public:
  void TearDown() override {
    const std::filesystem::path dir = ::testing::TempDir();
    const std::string prefix = "navmap_" + std::to_string(getpid()) + "_";
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      if (entry.path().filename().string().rfind(prefix, 0) == 0) {
        std::filesystem::remove(entry.path(), ec);
      }
    }
  }
};

inline std::string Rest(const std::string& line, const std::string& after) {
  std::string rest = line.substr(line.rfind(after) + after.size());
  rest.erase(rest.find_last_not_of("\r\n") + 1);
  return rest;
}

// A running emulator: its TCP port (or pseudo-terminal), its odometry port if asked, and the
// sensor flags it printed for the log.
struct Emulator {
  FILE* pipe = nullptr;
  std::string port, device, odometry_port, sensor_flags;
  bool host_clock = false;  // --clock host: a real-time scanner clock

  explicit Emulator(const std::string& args, int timeout_s = 120, const std::string& log = kLog)
      : host_clock(args.find("--clock host") != std::string::npos) {
    const std::string cmd = "timeout " + std::to_string(timeout_s) + " " NAVMAP_EMULATOR_BIN " " +
                            log + (args.find("lms2xx") == std::string::npos ? " --port 0 " : " ") +
                            args;
    pipe = popen(cmd.c_str(), "r");
    char line[512];
    if (pipe == nullptr || std::fgets(line, sizeof line, pipe) == nullptr) return;
    const std::string where = line;
    if (where.rfind("serial on ", 0) == 0) {
      device = Rest(where, "serial on ");
      port = "serial";
    } else {
      port = Rest(where, ":");
    }
    if (std::fgets(line, sizeof line, pipe) == nullptr) return;
    const std::string sensor = line;
    const std::size_t begin = sensor.find("--");
    const std::size_t end = sensor.find(" (step");
    if (begin != std::string::npos && end != std::string::npos)
      sensor_flags = sensor.substr(begin, end - begin);
    if (args.find("--odometry-port") != std::string::npos &&
        std::fgets(line, sizeof line, pipe) != nullptr) {
      odometry_port = Rest(line, ":");
    }
  }
  std::string rest;  // what it printed after its first lines, once closed (its "served ...")
  // Waits for the emulator's end; returns its exit code.
  int Close() {
    if (pipe == nullptr) return -1;
    char line[512];
    while (std::fgets(line, sizeof line, pipe) != nullptr) rest += line;
    const int status = pclose(pipe);
    pipe = nullptr;
    return Exit(status);
  }
  ~Emulator() {
    if (pipe != nullptr) Close();
  }
};

// navmap_live against the emulator: its scanner, and its odometry stream if it serves one.
// The emulator's default scanner clock counts the log's time, at whatever pace the scans are
// served, so it is taken as is (--stamps scanner); only its --clock host can be synced.
// Under AddressSanitizer the mapper runs several times slower, and a correlative search on
// every scan (constant velocity, no odometry) no longer keeps up with a 500 kbaud serial line:
// the pseudo-terminal drops bytes. There, navmap_live and navmap_replay both map without the
// search, so that they still run the same algorithm; the Release runs keep it.
inline std::string SanitizerArgs() {
#if defined(__SANITIZE_ADDRESS__)
  static const std::string path = [] {
    const std::string p = Dir() + "no_search.cfg";
    std::ofstream(p) << "search.enabled = false\n";
    return p;
  }();
  return " --config " + path;
#else
  return "";
#endif
}

inline int RunLive(const Emulator& emu, const std::string& args, const std::string& name) {
  const bool log_clock =
      emu.device.empty() && !emu.host_clock && args.find("--stamps") == std::string::npos;
  const std::string scanner = (emu.device.empty() ? "--sick tcp://127.0.0.1:" + emu.port
                                                  : "--serial " + emu.device + ":500000") +
                              (log_clock ? " --stamps scanner" : "");
  const std::string odometry =
      emu.odometry_port.empty() ? "" : " --odometry tcp://127.0.0.1:" + emu.odometry_port;
  const std::string cmd = "timeout 120 " NAVMAP_LIVE_BIN " " + scanner + odometry + " " +
                          emu.sensor_flags + " --exit-on-eof --no-status " + args + SanitizerArgs() + " > " + Dir() +
                          name + ".out 2>&1";
  return Exit(std::system(cmd.c_str()));
}

inline navmap::eval::Trajectory RunReplay(bool odometry, const std::string& args = "") {
  const std::string tum =
      Dir() + (odometry ? "replay_odometry" : "replay") + (args.empty() ? "" : "_args") + ".tum";
  const std::string cmd = "timeout 120 " NAVMAP_REPLAY_BIN " " + kLog +
                          (odometry ? "" : " --no-odometry") + " --no-close-loops " + args +
                          SanitizerArgs() +
                          " --no-progress --trajectory " + tum + " > /dev/null 2>&1";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 0);
  return navmap::eval::ReadTum(tum);
}

// navmap_replay --no-odometry on the log.
inline const navmap::eval::Trajectory& Replay() {
  static const navmap::eval::Trajectory trajectory = RunReplay(false);
  return trajectory;
}
// navmap_replay on the log, with its odometry.
inline const navmap::eval::Trajectory& ReplayWithOdometry() {
  static const navmap::eval::Trajectory trajectory = RunReplay(true);
  return trajectory;
}

inline double MaxDistance(const navmap::eval::Trajectory& a, const navmap::eval::Trajectory& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    d = std::max(d, (a[i].T_world_robot.translation() - b[i].T_world_robot.translation()).norm());
  }
  return d;
}

// Reads "<label> N" out of navmap_live's summary.
inline long Count(const std::string& out, const std::string& label) {
  const std::size_t at = out.find(" " + label);  // "... 32 garbage bytes"
  if (at == std::string::npos || at == 0) return -1;
  std::size_t begin = at;
  while (begin > 0 && out[begin - 1] >= '0' && out[begin - 1] <= '9') --begin;
  return begin == at ? -1 : std::stol(out.substr(begin, at - begin));
}

// Reads "<label>N" out of navmap_live's summary (-1 if absent).
inline long After(const std::string& out, const std::string& label) {
  const std::size_t at = out.find(label);
  if (at == std::string::npos) return -1;
  return std::strtol(out.c_str() + at + label.size(), nullptr, 10);
}

inline void ExpectSameAsReplay(const std::string& emulator_args, const std::string& live_args,
                        const std::string& name) {
  Emulator emu(emulator_args);
  ASSERT_FALSE(emu.port.empty()) << "the emulator did not start";
  const bool odometry = emulator_args.find("--odometry-port") != std::string::npos;
  ASSERT_EQ(odometry, !emu.odometry_port.empty());
  ASSERT_FALSE(emu.sensor_flags.empty());
  const std::string tum = Dir() + name + ".tum";
  const std::string map = Dir() + name + ".json";
  const std::string svg = Dir() + name + ".svg";
  const int code =
      RunLive(emu, live_args + " --trajectory " + tum + " --map " + map + " --svg " + svg, name);
  const std::string out = ReadFile(Dir() + name + ".out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  const navmap::eval::Trajectory& replay = odometry ? ReplayWithOdometry() : Replay();
  ASSERT_EQ(live.size(), replay.size()) << out;
  EXPECT_LT(MaxDistance(live, replay), 0.02) << out;
  if (odometry) {
    EXPECT_NE(out.find("225 scans paired, 0 without odometry"), std::string::npos) << out;
    // The live run really used the odometry: it differs from the run without.
    EXPECT_GT(MaxDistance(live, Replay()), 0.02) << out;
  } else {
    EXPECT_NE(out.find("prediction: constant velocity (no odometry)"), std::string::npos) << out;
  }
  EXPECT_NE(out.find("0 garbage bytes, 0 bad checksums, 0 truncated"), std::string::npos) << out;
  if (live_args.find("--close-loops") == std::string::npos) {
    EXPECT_NE(out.find("loop closure: off (--close-loops closes them at exit)"), std::string::npos)
        << out;
  }
  if (!emu.device.empty() && emulator_args.find("--baud") == std::string::npos) {
    // Powered up at 9600 baud, the scanner answered the request for 500000.
    EXPECT_NE(out.find("9600 -> 500000 baud, 1 switches, 0 unanswered"), std::string::npos) << out;
  }
  if (!emu.device.empty()) {
    EXPECT_NE(out.find("scanner status: 0 information, 0 warnings, 0 errors, 0 fatal"),
              std::string::npos)
        << out;
  }
  std::ifstream json(map);
  EXPECT_TRUE(json.good()) << "no map written";
  // The picture draws the odometry path when there was odometry.
  const std::string picture = ReadFile(svg);
  EXPECT_NE(picture.find("</svg>"), std::string::npos) << "no picture written";
  EXPECT_EQ(picture.find("red dashed: odometry") != std::string::npos, odometry);
}

}  // namespace live_tools
#endif  // NAVMAP_LIVE_BIN
