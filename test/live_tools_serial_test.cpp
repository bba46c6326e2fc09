// End to end over a real pseudo-terminal: navmap_scanner_emulator plays the shipped log as an
// LMS2xx (a SICK LMS 200/291 on RS-232/422), navmap_live tracks it, and the trajectory must match
// navmap_replay's on the log. Faults: telegrams the scanner never answers, serial faults, --strict.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "navmap/eval/trajectory.hpp"
#include "support/live_tools.hpp"

#if defined(NAVMAP_LIVE_BIN)  // the tools are built (NAVMAP_BUILD_APPS)
namespace {

using namespace live_tools;  // NOLINT: the shared helpers of these tests

// LMS2xx over a pseudo-terminal, paced at 500 kbaud (about 15 ms per 361-beam telegram).
TEST(LiveTools, SerialLms2xxEqualsReplay) {
  // The emulated LMS2xx starts at 9600 baud, as after power-up; navmap_live asks it for 500000.
  ExpectSameAsReplay("--protocol lms2xx --fast", "", "live_serial");
}

// The first 40 scans of the log at its own timing (a compressed timing makes the motion model
// see jumps when the stamps are host times), with the emulator's odometry stream: every scan
// tracked and paired, and the poses navmap_replay's. Returns navmap_live's output.
std::string ExpectFirstScansWithOdometryEqualReplay(const std::string& emulator_args,
                                                    const std::string& name,
                                                    navmap::eval::Trajectory& live) {
  constexpr long kScans = 40;
  Emulator emu(emulator_args + " --scans 40 --odometry-port 0");
  EXPECT_FALSE(emu.port.empty());
  EXPECT_FALSE(emu.odometry_port.empty());
  const std::string tum = Dir() + name + ".tum";
  const int code = RunLive(emu, "--trajectory " + tum, name);
  const std::string out = ReadFile(Dir() + name + ".out");
  EXPECT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  live = navmap::eval::ReadTum(tum);
  EXPECT_EQ(static_cast<long>(live.size()), kScans) << out;
  EXPECT_EQ(Count(out, "scans paired"), kScans) << out;
  EXPECT_NE(out.find("prediction: odometry"), std::string::npos) << out;
  const navmap::eval::Trajectory replay(ReplayWithOdometry().begin(),
                                        ReplayWithOdometry().begin() + kScans);
  EXPECT_LT(MaxDistance(live, replay), 0.02) << out;
  return out;
}

TEST(LiveTools, SerialLms2xxIn32MetreModeEqualsReplay) {
  // The 32 m measuring mode: mm values in 15 range bits (the log's ranges fit in 32.76 m).
  ExpectSameAsReplay("--protocol lms2xx --fast --measuring-range-m 32", "--measuring-range-m 32",
                     "live_serial_32m");
}

TEST(LiveTools, SerialScannerAlreadyAtSpeedIsFoundAfterTheUnansweredSwitch) {
  // Still at 500000 baud from an earlier run: the request sent at 9600 is noise to it and goes
  // unanswered; after the switch timeout navmap_live takes 500000 all the same.
  Emulator emu("--protocol lms2xx --baud 500000 --fast --scans 20");
  ASSERT_FALSE(emu.device.empty());
  const int code = RunLive(emu, "", "live_at_speed");
  const std::string out = ReadFile(Dir() + "live_at_speed.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_EQ(Count(out, "scans tracked"), 20) << out;
  EXPECT_NE(out.find("9600 -> 500000 baud, 1 switches, 1 unanswered"), std::string::npos) << out;
}

TEST(LiveTools, SerialWithOdometryByHostTimeEqualsReplay) {
  // Serial telegrams carry no clock: navmap_live stamps scans when their telegram ends, and the
  // emulator stamps the odometry with the host's time as well.
  navmap::eval::Trajectory live;
  ExpectFirstScansWithOdometryEqualReplay("--protocol lms2xx", "live_serial_odometry", live);
}

TEST(LiveTools, SyncedScannerClockPairsWithHostOdometryThroughARestart) {
  // A scanner clock that runs in real time, odometry stamped by the host (Unix time), and the
  // default --stamps synced: the scans are stamped on the host's clock with the scanner's
  // precision, so they pair with that odometry. After 20 scans the scanner's clock starts again
  // near zero (a power cycle): the sync starts a new estimate and no scan is lost.
  navmap::eval::Trajectory live;
  const std::string out = ExpectFirstScansWithOdometryEqualReplay(
      "--clock host --clock-restart-after 20", "live_synced", live);
  EXPECT_EQ(Count(out, "scanner restarts"), 1) << out;
  EXPECT_EQ(Count(out, "scans out of order"), 0) << out;
  // On the host's clock: Unix times of today, increasing through the restart.
  ASSERT_FALSE(live.empty());
  EXPECT_GT(live.front().stamp_s, 1.6e9);
  for (std::size_t i = 1; i < live.size(); ++i) EXPECT_GT(live[i].stamp_s, live[i - 1].stamp_s);
}

TEST(LiveTools, OdometryOnAnotherClockIsNamed) {
  // The emulator's log clock stamps the odometry with the log's time from 0; the scans, synced
  // onto the host's clock, are Unix times: nothing pairs, and navmap_live says why.
  Emulator emu("--fast --scans 20 --odometry-port 0");
  ASSERT_FALSE(emu.port.empty());
  const int code = RunLive(emu, "--stamps synced", "live_two_clocks");
  const std::string out = ReadFile(Dir() + "live_two_clocks.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_EQ(Count(out, "scans paired"), 0) << out;
  EXPECT_NE(out.find("navmap_live: warning: the odometry stamps are"), std::string::npos) << out;
  EXPECT_NE(out.find("s before the scan stamps: not one clock (scans stamped 'synced'; see "
                     "--stamps)"),
            std::string::npos)
      << out;
}

TEST(LiveTools, UnsyncedScannerClockLosesTheScansAfterARestart) {
  // The same restart with --stamps scanner: the clock went back, so every later scan looks
  // older than the last one and is dropped (counted). This is what the sync is for.
  Emulator emu("--clock host --clock-restart-after 10 --scans 20 --rate-hz 50");
  ASSERT_FALSE(emu.port.empty());
  const int code = RunLive(emu, "--stamps scanner", "live_unsynced");
  const std::string out = ReadFile(Dir() + "live_unsynced.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_EQ(Count(out, "scans tracked"), 10) << out;
  EXPECT_EQ(Count(out, "scans out of order"), 10) << out;
  EXPECT_EQ(out.find("scanner restarts"), std::string::npos) << out;
}

TEST(LiveTools, ScannerThatNeverAnswersIsDroppedAndTheNextConnectionWorks) {
  Emulator emu("--fast --silent-connections 1");
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_silent.tum";
  const int code =
      RunLive(emu, "--idle-timeout-s 0.3 --max-backoff-s 0.2 --trajectory " + tum, "live_silent");
  const std::string out = ReadFile(Dir() + "live_silent.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_EQ(After(out, "  silent "), 1) << out;
  EXPECT_EQ(After(out, "  connects "), 2) << out;
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  ASSERT_EQ(live.size(), Replay().size()) << out;
  EXPECT_LT(MaxDistance(live, Replay()), 0.02) << out;
}

TEST(LiveTools, StrictEndsAtTheFirstBadTelegram) {
  // The emulator waits for the next client after navmap_live left; its timeout ends it.
  Emulator emu("--fast --fault-every 10", 3);
  ASSERT_FALSE(emu.port.empty());
  const std::string tum = Dir() + "live_strict.tum";
  const int code = RunLive(emu, "--strict --trajectory " + tum, "live_strict");
  const std::string out = ReadFile(Dir() + "live_strict.out");
  EXPECT_EQ(code, 4) << out;
  EXPECT_NE(out.find("navmap_live: error: --strict: bad scanner data"), std::string::npos) << out;
  // Stopped at the first fault: 9 good scans (possibly one more already parsed), outputs written.
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  EXPECT_GE(live.size(), 9u) << out;
  EXPECT_LE(live.size(), 10u) << out;
}

TEST(LiveTools, SerialFaultsAreCountedAndTheRestIsTracked) {
  // Every 20th telegram: garbage before it, cut in half, bad CRC (in turn). The LMS2xx parser
  // resynchronises on the next frame, so a cut frame loses only itself.
  Emulator emu("--protocol lms2xx --baud 500000 --fast --fault-every 20");
  ASSERT_FALSE(emu.device.empty());
  const std::string tum = Dir() + "live_serial_faults.tum";
  const int code = RunLive(emu, "--trajectory " + tum, "live_serial_faults");
  const std::string out = ReadFile(Dir() + "live_serial_faults.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(emu.Close(), 0);
  EXPECT_GT(Count(out, "garbage bytes"), 0) << out;
  EXPECT_EQ(Count(out, "bad checksums"), 7) << out;  // 4 cut + 3 corrupt
  const navmap::eval::Trajectory live = navmap::eval::ReadTum(tum);
  EXPECT_EQ(static_cast<long>(live.size()), 225 - 7) << out;
  EXPECT_EQ(Count(out, "scans aborted"), 7) << out;
}

}  // namespace
#endif  // NAVMAP_LIVE_BIN
