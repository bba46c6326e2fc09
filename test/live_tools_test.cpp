// End to end over real sockets on 127.0.0.1 and a real pseudo-terminal: navmap_scanner_emulator
// plays the shipped log (CoLa A/B over TCP, LMS2xx over a pty, optionally with its odometry on a
// second port), navmap_live tracks it, and the trajectory must match navmap_replay's on the log
// (with odometry when the odometry port is used, --no-odometry otherwise). Faults: a slow sender
// (a few bytes per write), a connection reset in the middle of a telegram, faulty telegrams, a
// scanner that never answers, --strict. Every run is bounded by `timeout`.

#include "support/live_tools.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <tuple>

#include "navmap/eval/trajectory.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/scan/range_noise.hpp"
#include "support/scans.hpp"

#if defined(NAVMAP_LIVE_BIN)  // the tools are built (NAVMAP_BUILD_APPS)
namespace {

using namespace live_tools;  // NOLINT: the shared helpers of these tests

// The files of this process go when it ends (one registration for the whole test program).
const auto* const kRemoveFiles = ::testing::AddGlobalTestEnvironment(new RemoveFiles);

// A CARMEN log of 40 scans of the box (3 m ahead, 2 m either side) at the origin: scan k's beam
// of range r reads range(k, r), and its stamp is stamp(k).
template <class Range, class Stamp>
void WriteBoxLog(const std::string& path, Range&& range, Stamp&& stamp) {
  std::ofstream out(path);
  const navmap::Scan box = navmap::test::BoxScan();
  for (int k = 0; k < 40; ++k) {
    std::string line = "FLASER " + std::to_string(box.size());
    char value[32];
    for (const double r : box.ranges_m) {
      std::snprintf(value, sizeof value, " %.3f", range(k, r));
      line += value;
    }
    std::snprintf(value, sizeof value, "%.2f", stamp(k));
    out << line << " 0 0 0 0 0 0 " << value << " host " << value << "\n";
  }
}

TEST(LiveTools, ColaAEqualsReplay) { ExpectSameAsReplay("--fast", "", "live_cola_a"); }

// --close-loops: at exit, the loops closed over the tracked scans give the corrected poses
// that navmap_replay writes by default, while --trajectory keeps the poses as tracked.
TEST(LiveTools, LoopsClosedAtExitGiveTheReplaysCorrectedPoses) {
  Emulator emu("--fast --odometry-port 0");
  ASSERT_FALSE(emu.port.empty()) << "the emulator did not start";
  const std::string tracked_tum = Dir() + "live_loops_tracked.tum";
  const std::string closed_tum = Dir() + "live_loops_closed.tum";
  const std::string json = Dir() + "live_loops.json";
  ASSERT_EQ(RunLive(emu, "--close-loops --closed-trajectory " + closed_tum + " --trajectory " +
                             tracked_tum + " --summary-json " + json,
                    "live_loops"),
            0);
  const std::string out = ReadFile(Dir() + "live_loops.out");
  const std::string replay_tum = Dir() + "replay_loops.tum";
  ASSERT_EQ(Exit(std::system(("timeout 120 " NAVMAP_REPLAY_BIN " " + kLog + SanitizerArgs() +
                              " --no-progress --trajectory " + replay_tum + " > /dev/null 2>&1")
                                 .c_str())),
            0);
  const navmap::eval::Trajectory replay = navmap::eval::ReadTum(replay_tum);
  const navmap::eval::Trajectory closed = navmap::eval::ReadTum(closed_tum);
  const navmap::eval::Trajectory tracked = navmap::eval::ReadTum(tracked_tum);
  ASSERT_EQ(closed.size(), replay.size()) << out;
  ASSERT_EQ(tracked.size(), replay.size()) << out;
  EXPECT_LT(MaxDistance(tracked, ReplayWithOdometry()), 0.02) << out;
  // The loops moved the poses (by 16 mm at most on this log), to the replay's.
  EXPECT_GT(MaxDistance(closed, tracked), 0.008) << out;
  EXPECT_LT(MaxDistance(closed, replay), 0.5 * MaxDistance(tracked, replay)) << out;
  EXPECT_NE(out.find("loops found; the pose graph solved"), std::string::npos) << out;
  const std::string summary = ReadFile(json);
  EXPECT_NE(summary.find("\"loops\": {\"queries\": "), std::string::npos) << summary;
}

TEST(LiveTools, ColaBEqualsReplay) {
  ExpectSameAsReplay("--fast --protocol cola-b", "--protocol cola-b", "live_cola_b");
}

TEST(LiveTools, ColaAWithOdometryEqualsReplayWithOdometry) {
  ExpectSameAsReplay("--fast --odometry-port 0", "", "live_cola_a_odometry");
}

TEST(LiveTools, ColaBWithOdometryEqualsReplayWithOdometry) {
  ExpectSameAsReplay("--fast --protocol cola-b --odometry-port 0", "--protocol cola-b",
                     "live_cola_b_odometry");
}

// A scanner's clock always runs; many logs' stamps do not (csail, infinite-corridor and
// laserazos have only zero or repeated ones). The emulator's clock goes on by 1 s where they do
// not, and says so; navmap_live then pairs every scan with its odometry, none out of order
// (before, it tracked the first scan and dropped the others as out of order).
TEST(LiveTools, TheEmulatorsClockRunsWhereTheLogsStampsDoNot) {
  const std::string log = Dir() + "zero_stamps.clf";
  WriteBoxLog(
      log, [](int, double r) { return r; }, [](int) { return 0.0; });
  Emulator emu("--fast --odometry-port 0", 120, log);
  ASSERT_FALSE(emu.port.empty());
  const int code = RunLive(emu, "", "live_zero_stamps");
  const std::string out = ReadFile(Dir() + "live_zero_stamps.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(Count(out, "scans tracked"), 40) << out;
  EXPECT_NE(out.find("40 scans paired, 0 without odometry, 0 bad lines, 0 out of order"),
            std::string::npos)
      << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_NE(emu.rest.find("served 40 scans (39 stamps not after the one before or beyond the "
                          "clock's range: the clock went on by 1 s each)"),
            std::string::npos)
      << emu.rest;
}

// The telegrams do not state the range noise: without --range-noise-m it comes from the scans
// as they arrive, as navmap_replay's comes from the log's (the summary says so), and the
// trajectory stays with the replay's, which uses the log's stated 1 cm. (The former fixed
// default of 5 cm left it up to 4.5 cm away.) The flags win and are reported as such.
TEST(LiveTools, TheRangeNoiseComesFromTheScansUnlessGiven) {
  Emulator emu("--fast --odometry-port 0");
  ASSERT_FALSE(emu.port.empty());
  const std::size_t flag = emu.sensor_flags.find("--range-noise-m ");
  ASSERT_NE(flag, std::string::npos) << emu.sensor_flags;
  emu.sensor_flags.erase(flag, emu.sensor_flags.find(' ', flag + 16) + 1 - flag);
  const std::string tum = Dir() + "live_noise.tum";
  const std::string summary = Dir() + "live_noise_summary.json";
  std::remove(summary.c_str());
  const int code = RunLive(emu, "--trajectory " + tum + " --summary-json " + summary, "live_noise");
  const std::string out = ReadFile(Dir() + "live_noise.out");
  ASSERT_EQ(code, 0) << out;
  const std::string said = "sensor: range noise ";
  const std::size_t at = out.find(said);
  ASSERT_NE(at, std::string::npos) << out;
  const double sigma = std::strtod(out.c_str() + at + said.size(), nullptr);
  EXPECT_NE(out.find(" m (inferred), from 225 scans, growing ", at), std::string::npos) << out;
  // The estimate of the library from the log's own scans (the telegrams round to 1 mm).
  navmap::RangeNoiseEstimator estimate;
  auto reader = navmap::io::OpenLog(kLog);
  navmap::Scan scan;
  for (int k = 0; k < 225 && reader->Next(scan); ++k) estimate.Add(scan);
  EXPECT_NEAR(sigma, estimate.estimate(), 0.05 * estimate.estimate()) << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  ASSERT_EQ(live.size(), ReplayWithOdometry().size()) << out;
  EXPECT_LT(MaxDistance(live, ReplayWithOdometry()), 0.03) << out;
  // --summary-json says the same: the noise with its source, the scans and their odometry.
  const std::string json = ReadFile(summary);
  const std::string noise_key = "\"range_noise_m\": {\"value\": ";
  const std::size_t noise_at = json.find(noise_key);
  ASSERT_NE(noise_at, std::string::npos) << json;
  EXPECT_NEAR(std::strtod(json.c_str() + noise_at + noise_key.size(), nullptr), sigma, 1e-5 * sigma)
      << json << out;
  for (const char* fact :
       {"\"scans_tracked\": 225,", "\"range_noise_scans\": 225,", "\"scans_paired\": 225,",
        "\"source\": \"inferred\"}, \"range_noise_scans\"", "\"bad_checksums\": 0,"}) {
    EXPECT_NE(json.find(fact), std::string::npos) << fact << "\n" << json;
  }
  EXPECT_EQ(json.back(), '\n') << json;

  Emulator given("--fast --odometry-port 0");
  ASSERT_FALSE(given.port.empty());
  ASSERT_EQ(RunLive(given, "--range-noise-m 0.02 --range-noise-per-m 0", "live_noise_given"), 0);
  const std::string out_given = ReadFile(Dir() + "live_noise_given.out");
  EXPECT_NE(out_given.find("sensor: range noise 0.02 m (flag), not growing with range (flag)"),
            std::string::npos)
      << out_given;
}

// A log that states no range noise (CARMEN, whose FLASER lines carry none): navmap_replay
// estimates it from the scans it reads ahead, and navmap_live holds back as many (--infer-scans,
// 100 by default) to estimate it from them; each later scan refines the estimate and is then
// segmented with it, as in the replay: the two give the same poses. Tracking from the first
// scan instead (--infer-scans 1) segments the first scans with a noise from fewer scans.
TEST(LiveTools, HeldBackScansGiveTheReplaysNoiseAndPoses) {
  // The shipped log as CARMEN: whole millimetres (as the telegrams carry them), its odometry
  // and its stamps; its no-echo beams at their reading.
  const std::string log = Dir() + "sena_flaser.clf";
  {
    std::ofstream out(log);
    auto reader = navmap::io::OpenLog(kLog);
    navmap::Scan scan;
    char value[64];
    while (reader->Next(scan)) {
      ASSERT_TRUE(scan.T_odom_robot.has_value());
      std::string line = "FLASER " + std::to_string(scan.size());
      for (const double r : scan.ranges_m) {
        std::snprintf(value, sizeof value, " %.3f", r);
        line += value;
      }
      const navmap::Pose2& odo = *scan.T_odom_robot;
      std::snprintf(value, sizeof value, " %.6f %.6f %.6f", odo.x(), odo.y(), odo.theta());
      line += std::string(value) + value;
      std::snprintf(value, sizeof value, " %.6f host %.6f", scan.stamp_s, scan.stamp_s);
      out << line << value << "\n";
    }
  }
  const auto replay_run = [&](const std::string& args, const std::string& name) {
    const std::string tum = Dir() + name + ".tum";
    EXPECT_EQ(Exit(std::system(("timeout 120 " NAVMAP_REPLAY_BIN " " + log +
                                " --no-close-loops " + args + SanitizerArgs() +
                                " --no-progress --trajectory " + tum + " > /dev/null 2>&1")
                                   .c_str())),
              0);
    return navmap::eval::ReadTum(tum);
  };
  const navmap::eval::Trajectory replay = replay_run("", "held_replay");
  ASSERT_EQ(replay.size(), 225u);
  const auto live_run = [&](const std::string& args, const std::string& name) {
    Emulator emu("--fast --odometry-port 0", 120, log);
    EXPECT_FALSE(emu.port.empty());
    EXPECT_EQ(emu.sensor_flags.find("--range-noise-m"), std::string::npos) << emu.sensor_flags;
    const std::string tum = Dir() + name + ".tum";
    const std::string json = Dir() + name + ".json";
    EXPECT_EQ(RunLive(emu, args + " --trajectory " + tum + " --summary-json " + json, name), 0);
    return std::make_tuple(navmap::eval::ReadTum(tum), ReadFile(Dir() + name + ".out"),
                           ReadFile(json));
  };
  const auto [held, held_out, held_json] = live_run("", "live_held");
  ASSERT_EQ(held.size(), replay.size()) << held_out;
  EXPECT_LT(MaxDistance(held, replay), 1e-6) << held_out;
  EXPECT_NE(held_out.find("start: the first 100 scans held back "), std::string::npos) << held_out;
  EXPECT_NE(held_json.find("\"held_scans\": 100,"), std::string::npos) << held_json;

  const auto [at_once, at_once_out, at_once_json] = live_run("--infer-scans 1", "live_at_once");
  ASSERT_EQ(at_once.size(), replay.size()) << at_once_out;
  EXPECT_EQ(at_once_out.find("held back"), std::string::npos) << at_once_out;
  EXPECT_NE(at_once_json.find("\"held_scans\": 0,"), std::string::npos) << at_once_json;
  // The hold is what makes them equal (0.01 m apart without it).
  EXPECT_GT(MaxDistance(at_once, replay), 1e-3) << at_once_out;

  // --infer-scans means the same to both tools: 20 scans held back live, 20 read ahead by the
  // replay, the same poses (and not those of 100).
  const navmap::eval::Trajectory replay_20 = replay_run("--infer-scans 20", "held_replay_20");
  const auto [held_20, held_20_out, held_20_json] = live_run("--infer-scans 20", "live_held_20");
  ASSERT_EQ(held_20.size(), replay_20.size()) << held_20_out;
  EXPECT_LT(MaxDistance(held_20, replay_20), 1e-6) << held_20_out;
  EXPECT_GT(MaxDistance(replay_20, replay), 1e-6);
}

// A run that ends before --infer-scans scans came holds them all back; at the end of the stream
// every one is tracked and paired with its odometry, and the summary says how many were held.
// (That held scans get the estimate of all of them is HeldBackScansGiveTheReplaysNoiseAndPoses'.)
TEST(LiveTools, ARunShorterThanTheHoldTracksEveryScanAtTheEnd) {
  Emulator emu("--fast --odometry-port 0");
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_all_held.tum";
  ASSERT_EQ(RunLive(emu, "--infer-scans 1000 --trajectory " + tum, "live_all_held"), 0);
  const std::string out = ReadFile(Dir() + "live_all_held.out");
  EXPECT_NE(out.find("start: the first 225 scans held back "), std::string::npos) << out;
  EXPECT_NE(out.find("225 scans paired, 0 without odometry"), std::string::npos) << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  ASSERT_EQ(live.size(), ReplayWithOdometry().size()) << out;
  EXPECT_LT(MaxDistance(live, ReplayWithOdometry()), 0.02) << out;
}

// Issue 13: devices in the field. An MRS1104 sends each scan as 4 layers (0, -2.5, +2.5, -5
// degree); only the layer at 0 degree, which carries the log's ranges, is tracked: one scan per
// revolution, the same trajectory as the replay.
TEST(LiveTools, Mrs1104TracksOneLayerAndEqualsReplay) {
  ExpectSameAsReplay("--fast --device MRS1104", "", "live_mrs1104");
  const std::string out = ReadFile(Dir() + "live_mrs1104.out");
  EXPECT_NE(out.find("device: MRS1104, MRS1000: working range 0.2-64 m"), std::string::npos) << out;
  EXPECT_NE(out.find("layers: 4 seen (0, -2.5, 2.5, -5 deg), tracked 0 deg, 675 scans of other "
                     "layers skipped"),
            std::string::npos)
      << out;
  EXPECT_EQ(Count(out, "scans tracked"), 225) << out;
}

TEST(LiveTools, Mrs1104WithAllLayersTracksEveryTelegram) {
  Emulator emu("--fast --device MRS1104");
  ASSERT_FALSE(emu.port.empty());
  const int code = RunLive(emu, "--layers all", "live_mrs_all");
  const std::string out = ReadFile(Dir() + "live_mrs_all.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(Count(out, "scans tracked"), 4 * 225) << out;
  EXPECT_NE(out.find("all tracked as one plane (--layers all)"), std::string::npos) << out;
}

// A TiM781S writes 2 mm for a beam without echo. Known from its DeviceIdent answer, those
// readings are below its 0.05 m minimum, never points: the trajectory is the replay's with the
// TiM's 25 m maximum range, as if the beams had no echo.
TEST(LiveTools, TimErrorReadingsAreNoPoints) {
  Emulator emu("--fast --device TiM781S");
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_tim.tum";
  const int code = RunLive(emu, "--trajectory " + tum, "live_tim");
  const std::string out = ReadFile(Dir() + "live_tim.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("device: TiM781S, TiM7xx: working range 0.05-25 m"), std::string::npos) << out;
  // Every beam without echo of the log (9312) came as 2 mm.
  EXPECT_NE(out.find("beams: 0 no echo (0), 9312 below the minimum range 0.05 m"),
            std::string::npos)
      << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  const navmap::eval::Trajectory replay = RunReplay(false, "--max-range-m 25");
  ASSERT_EQ(live.size(), replay.size()) << out;
  EXPECT_LT(MaxDistance(live, replay), 0.02) << out;
}

// A scanner that sends garbage now and then (ranges that continue no neighbour): those scans
// are tracked by the prediction, never mapped, and the summary counts them.
TEST(LiveTools, GarbageScansAreCountedAndNotMapped) {
  const std::string log = Dir() + "garbage.clf";
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> range(0.5, 20.0);
  WriteBoxLog(
      log, [&](int k, double r) { return k % 10 == 5 ? range(rng) : r; },
      [](int k) { return 1.0 + 0.2 * k; });
  Emulator emu("--fast", 120, log);
  ASSERT_FALSE(emu.port.empty());
  const int code = RunLive(emu, "", "live_garbage");
  const std::string out = ReadFile(Dir() + "live_garbage.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(Count(out, "scans tracked"), 40) << out;
  EXPECT_NE(out.find("4 scan(s) on no surface"), std::string::npos) << out;
}

TEST(LiveTools, PrintConfigNeedsNoScannerAndReadsTheConfigFile) {
  const std::string config = Dir() + "live.conf";
  std::ofstream(config) << "# test\ncorrelator.rounds = 7\n";
  const std::string cmd = "timeout 20 " NAVMAP_LIVE_BIN " --print-config --config " + config +
                          " > " + Dir() + "live_config.out 2>&1";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 0);
  const std::string out = ReadFile(Dir() + "live_config.out");
  EXPECT_NE(out.find("correlator.rounds = 7"), std::string::npos) << out;
  EXPECT_NE(out.find("# odometry: none (constant velocity)"), std::string::npos) << out;
  // The printed configuration is valid --config input and prints the same again.
  std::ofstream(config) << out;
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 0);
  EXPECT_EQ(ReadFile(Dir() + "live_config.out"), out);
  // An overflowing integer and a non-finite gate are refused, naming the line and the key.
  std::ofstream(config) << "# a\ncorrelator.rounds = 4294967297\n";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 2);
  EXPECT_NE(ReadFile(Dir() + "live_config.out")
                .find("live.conf:2: correlator.rounds: bad value '4294967297' (out of the range"),
            std::string::npos)
      << ReadFile(Dir() + "live_config.out");
  std::ofstream(config) << "map.cell_size_m = 1e-4\n";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 2);
  EXPECT_NE(ReadFile(Dir() + "live_config.out")
                .find("live.conf:1: map.cell_size_m: MapParams.cell_size_m = 0.0001: must be in"),
            std::string::npos)
      << ReadFile(Dir() + "live_config.out");
  std::ofstream(config) << "correlator.roundz = 7\n";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 2);
  EXPECT_NE(
      ReadFile(Dir() + "live_config.out").find("live.conf:1: unknown key 'correlator.roundz'"),
      std::string::npos);
}

TEST(LiveTools, BadScannerArgumentsAreNamed) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--serial ttyUSB0:38400", "--serial: expected tcp://HOST:PORT or /dev/DEVICE:BAUD"},
      {"--serial /dev/ttyUSB0:fast", "--serial: expected DEVICE:BAUD, got '/dev/ttyUSB0:fast'"},
      {"--sick /dev/ttyUSB0", "--sick: expected tcp://HOST:PORT, got '/dev/ttyUSB0'"},
      {"--serial /dev/ttyS0 --stamps scanner", "--stamps: serial LMS2xx telegrams"},
      {"--serial /dev/ttyS0 --stamps synced", "--stamps: serial LMS2xx telegrams"},
      {"--sick tcp://h:1 --stamps later", "--stamps: expected synced, scanner or host"},
      {"--serial /dev/ttyS0 --measuring-range-m 40", "--measuring-range-m: an LMS2xx measures"},
      {"--sick tcp://h:1 --measuring-range-m 32", "--measuring-range-m: for --serial scanners"},
      {"--serial /dev/ttyS0:115200",
       "an LMS2xx switches between 9600, 19200, 38400 and 500000 baud, not 115200 (a scanner "
       "already at the port's speed: --scanner-baud 115200)"},
      {"--serial /dev/ttyS0 --scanner-baud 4800",
       "an LMS2xx switches between 9600, 19200, 38400 and 500000 baud, not 4800"},
      {"--serial /dev/ttyS0 --scanner-baud fast", "--scanner-baud: not a number: 'fast'"},
      {"--sick tcp://h:1 --odometry /dev/ttyS0", "--odometry: expected tcp://HOST:PORT"},
      {"", "no scanner given"},
  };
  for (const auto& [args, message] : cases) {
    const std::string cmd =
        "timeout 20 " NAVMAP_LIVE_BIN " " + args + " > " + Dir() + "live_args.out 2>&1";
    EXPECT_EQ(Exit(std::system(cmd.c_str())), 2) << args;
    const std::string out = ReadFile(Dir() + "live_args.out");
    EXPECT_NE(out.find("navmap_live: error: " + message), std::string::npos) << args << "\n" << out;
  }
}

TEST(LiveTools, MapperTakesTheStreamedSegmentsWhenItSegmentsLikeTheStream) {
  // --algorithm lt with the LT stream segmenter: the mapper takes the segments the stream
  // produced instead of segmenting again, and the result is navmap_replay --algorithm lt's.
  Emulator emu("--fast");
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_streamed.tum";
  const int code = RunLive(emu, "--algorithm lt --trajectory " + tum, "live_streamed");
  const std::string out = ReadFile(Dir() + "live_streamed.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_NE(out.find("(mapped: the mapper's segmentation)"), std::string::npos) << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  const navmap::eval::Trajectory replay = RunReplay(false, "--algorithm lt");
  ASSERT_EQ(live.size(), replay.size()) << out;
  EXPECT_LT(MaxDistance(live, replay), 0.02) << out;
}

TEST(LiveTools, SlowSenderEqualsReplay) {
  ExpectSameAsReplay("--fast --chunk-bytes 1", "--stream-segmenter sef", "live_slow");
}

TEST(LiveTools, ConnectionResetMidTelegramReconnects) {
  // 100001 bytes is inside the 58th CoLa A telegram of this log. The emulator goes quiet there,
  // then resets the connection, so the client has read everything before the cut: exactly the
  // cut scan is lost, and the next connection resumes with the scan after it.
  Emulator emu("--rate-hz 250 --drop-after-bytes 100001");
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_reset.tum";
  const int code = RunLive(emu, "--max-backoff-s 0.5 --trajectory " + tum, "live_reset");
  const std::string out = ReadFile(Dir() + "live_reset.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_NE(out.find("reconnects 1"), std::string::npos) << out;
  // The cut telegram: its beams had begun to stream, so its scan is aborted, never applied.
  EXPECT_EQ(Count(out, "truncated"), 1) << out;
  EXPECT_EQ(Count(out, "scans aborted"), 1) << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  const navmap::eval::Trajectory& replay = Replay();
  ASSERT_EQ(live.size() + 1, replay.size()) << out;
  // The live stamps are the scanner's clock, the replay's the log's: compare since the first.
  const auto since_first = [](const navmap::eval::Trajectory& t, std::size_t i) {
    return t[i].stamp_s - t.front().stamp_s;
  };
  constexpr std::size_t kCut = 57;
  for (std::size_t i = 0; i < live.size(); ++i) {
    const std::size_t j = i < kCut ? i : i + 1;
    ASSERT_NEAR(since_first(live, i), since_first(replay, j), 1e-5) << "live pose " << i;
  }
  // Before the reset the live run is the replay.
  EXPECT_LT(MaxDistance({live.begin(), live.begin() + kCut}, replay), 0.02) << out;
}

TEST(LiveTools, FaultyTelegramsAreCountedAndSkipped) {
  for (const char* protocol : {"cola-a", "cola-b"}) {
    SCOPED_TRACE(protocol);
    // Every 20th scan: garbage before it, cut in half, corrupted (in turn): 11 faults, 3 of them
    // garbage before an intact scan.
    Emulator emu(std::string("--fast --fault-every 20 --protocol ") + protocol);
    ASSERT_FALSE(emu.port.empty());
    const std::string name = std::string("live_faults_") + protocol;
    const std::string tum = Dir() + name + ".tum";
    const int code =
        RunLive(emu, std::string("--protocol ") + protocol + " --trajectory " + tum, name);
    const std::string out = ReadFile(Dir() + name + ".out");
    ASSERT_EQ(code, 0) << out;
    EXPECT_EQ(emu.Close(), 0);
    EXPECT_GT(Count(out, "garbage bytes"), 0) << out;
    EXPECT_EQ(Count(out, "scans aborted"),
              Count(out, "bad checksums") + Count(out, "truncated") + Count(out, "malformed"))
        << out;
    const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
    // CoLa B: a cut frame swallows the next one, which is found again by the resync.
    EXPECT_EQ(static_cast<long>(live.size()) + Count(out, "scans aborted"),
              static_cast<long>(Replay().size()))
        << out;
    if (std::string(protocol) == "cola-a") {
      EXPECT_EQ(Count(out, "truncated"), 4) << out;
      EXPECT_EQ(Count(out, "malformed"), 3) << out;
      // Losing one scan in 20 does not lose the track: the end point agrees with the replay.
      EXPECT_LT(
          (live.back().T_world_robot.translation() - Replay().back().T_world_robot.translation())
              .norm(),
          0.05);
    } else {
      EXPECT_EQ(Count(out, "bad checksums"), 7) << out;
    }
  }
}

// Reads a whole file once it exists and is not empty, waiting up to `timeout_s`.
std::string WaitForFile(const std::string& path, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < until) {
    const std::string text = ReadFile(path);
    if (!text.empty()) return text;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return {};
}

TEST(LiveTools, SigintWritesTheOutputs) {
  // 225 scans take 4.5 s: the run is interrupted long before. The emulator then waits for the
  // next client until its own timeout ends it.
  Emulator emu("--rate-hz 50", 10);
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_sigint.tum", map = Dir() + "live_sigint.json";
  const std::string pid_file = Dir() + "live_sigint.pid", code_file = Dir() + "live_sigint.code";
  std::remove(map.c_str());
  // In the background; the shell notes the pid and, at the end, navmap_live's exit code. The
  // pid is timeout's (a guard against a hang), which passes the SIGINT on to navmap_live alone
  // with --foreground; without it, it signals its whole process group as well, and the second
  // SIGINT can land after navmap_live has restored the default action on its way out.
  const std::string cmd = "(timeout --foreground --preserve-status -k 5 60 " NAVMAP_LIVE_BIN
                          " --sick tcp://127.0.0.1:" +
                          emu.port + " " + emu.sensor_flags + " --no-status --trajectory " + tum +
                          " --map " + map + SanitizerArgs() + " > " + Dir() +
                          "live_sigint.out 2>&1 & echo $! > " + pid_file + "; wait $!; echo $? > " +
                          code_file + ") &";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string pid_text = WaitForFile(pid_file, 10);
  ASSERT_FALSE(pid_text.empty());
  const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
  // SIGINT once it is tracking: its first trajectory lines have reached the file (a buffer's
  // worth, some 50 scans). Waiting on that, not on a fixed time, holds on a loaded machine.
  const bool tracking = !WaitForFile(tum, 30).empty();
  kill(pid, SIGINT);
  std::string code = WaitForFile(code_file, 30);
  if (code.empty()) kill(pid, SIGKILL);
  const std::string out = ReadFile(Dir() + "live_sigint.out");
  ASSERT_TRUE(tracking) << out;
  ASSERT_FALSE(code.empty()) << "navmap_live did not end after SIGINT\n" << out;
  EXPECT_EQ(std::stoi(code), 0) << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  EXPECT_GT(live.size(), 10u) << out;
  EXPECT_LT(live.size(), 200u) << out;
  EXPECT_TRUE(std::ifstream(map).good()) << out;
  EXPECT_LT(MaxDistance(live, Replay()), 0.02) << out;
}

// A free port on 127.0.0.1 (bound, read, released; the emulator binds it again just after).
std::string FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return {};
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  std::string port;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = std::to_string(ntohs(addr.sin_port));
  }
  close(fd);
  return port;
}

TEST(LiveTools, WaitsForTheScannerWithBackoff) {
  const std::string port = FreePort();
  ASSERT_FALSE(port.empty());
  const std::string name = "live_late";
  // navmap_live starts first and retries; the emulator comes up 1 s later on that port.
  const std::string cmd = "timeout 120 " NAVMAP_LIVE_BIN " --sick tcp://127.0.0.1:" + port +
                          " --max-range-m 80 --range-noise-m 0.01 --sensor-pose 0.779999971,0,0"
                          " --max-backoff-s 0.3 --exit-on-eof --status --trajectory " +
                          Dir() + name + ".tum" + SanitizerArgs() + " > " + Dir() + name +
                          ".out 2>&1 & pid=$!; sleep 1; timeout 120 " NAVMAP_EMULATOR_BIN " " +
                          kLog + " --fast --port " + port + " > /dev/null 2>&1; wait $pid";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 0);
  const std::string out = ReadFile(Dir() + name + ".out");
  EXPECT_GE(After(out, "  reconnects "), 2) << out;  // the summary's
  EXPECT_NE(out.find("Connection refused"), std::string::npos) << out;
  EXPECT_NE(out.find("225 scans"), std::string::npos) << out;  // the status line
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(Dir() + name + ".tum");
  EXPECT_EQ(live.size(), Replay().size()) << out;
  EXPECT_LT(MaxDistance(live, Replay()), 0.02) << out;
}

TEST(LiveTools, RejectsUnknownFlag) {
  const std::string cmd = "timeout 20 " NAVMAP_LIVE_BIN " --sick tcp://127.0.0.1:1 --bogus > " +
                          Dir() + "live_bad.out 2>&1";
  EXPECT_EQ(Exit(std::system(cmd.c_str())), 2);
  EXPECT_NE(ReadFile(Dir() + "live_bad.out").find("navmap_live: error: unknown option --bogus"),
            std::string::npos);
}

}  // namespace
#endif  // NAVMAP_LIVE_BIN
