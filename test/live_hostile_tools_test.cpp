// navmap_live against hostile scanners (issue 10), over real loopback sockets: a server in this
// test sends a byte pattern forever; navmap_live must keep reading at full speed, keep the
// connection (bytes arrive: it is not silent), count what it skipped, stay within bounded
// memory, and exit within 100 ms of SIGINT. Timeouts and ranges outside their documented
// ranges are refused at the command line.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "navmap/live/cola.hpp"

#if defined(NAVMAP_LIVE_BIN)
namespace {

using SteadyClock = std::chrono::steady_clock;

std::string OutPath(const std::string& name) {
  return ::testing::TempDir() + "navmap_" + std::to_string(getpid()) + "_" + name + ".out";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Accepts connections on 127.0.0.1 and sends `unit` over and over to each, until stopped.
class PatternServer {
 public:
  // Sends `unit` over and over, as fast as the socket takes it, or one unit per `pause`.
  explicit PatternServer(std::vector<std::uint8_t> unit,
                         std::chrono::microseconds pause = std::chrono::microseconds(0))
      : unit_(std::move(unit)), pause_(pause) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    listen(fd_, 4);
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~PatternServer() {
    stop_ = true;
    shutdown(fd_, SHUT_RDWR);
    close(fd_);
    thread_.join();
  }
  [[nodiscard]] int port() const { return port_; }

 private:
  void Serve() {
    std::vector<std::uint8_t> block = unit_;
    while (pause_.count() == 0 && block.size() < 65536)
      block.insert(block.end(), unit_.begin(), unit_.end());
    while (!stop_) {
      const int c = accept(fd_, nullptr, nullptr);
      if (c < 0) return;
      while (!stop_ && send(c, block.data(), block.size(), MSG_NOSIGNAL) > 0) {
        if (pause_.count() > 0) std::this_thread::sleep_for(pause_);
      }
      close(c);
    }
  }
  std::vector<std::uint8_t> unit_;
  std::chrono::microseconds pause_;
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct LiveRun {
  int exit_code = -1;
  double sigint_to_exit_ms = -1;
  long max_rss_kb = 0;
  std::string out;
};

// Runs navmap_live with `args` for `run_s`, then sends SIGINT and times the exit.
LiveRun RunThenInterrupt(const std::string& args, double run_s, const std::string& name) {
  const std::string out = OutPath(name);
  const std::string cmd = "exec " NAVMAP_LIVE_BIN " --no-status " + args + " > " + out + " 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  LiveRun r;
  std::this_thread::sleep_for(std::chrono::duration<double>(run_s));
  const auto t0 = SteadyClock::now();
  kill(pid, SIGINT);
  int status = 0;
  rusage usage{};
  // Bounded: SIGKILL after 10 s.
  for (;;) {
    const pid_t done = wait4(pid, &status, WNOHANG, &usage);
    if (done == pid) break;
    if (SteadyClock::now() - t0 > std::chrono::seconds(10)) kill(pid, SIGKILL);
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  r.sigint_to_exit_ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.max_rss_kb = usage.ru_maxrss;
  r.out = Slurp(out);
  return r;
}

// The number after `name` in the summary ("bytes 123"), -1 if there is none.
long Field(const std::string& out, const std::string& name) {
  const std::size_t at = out.find(name);
  if (at == std::string::npos) return -1;
  char* end = nullptr;
  const long v = std::strtol(out.c_str() + at + name.size(), &end, 10);
  return end == out.c_str() + at + name.size() ? -1 : v;
}
// The number before `name` in the summary ("123 bad checksums"), -1 if there is none.
long Count(const std::string& out, const std::string& name) {
  const std::size_t at = out.find(" " + name);
  if (at == std::string::npos) return -1;
  std::size_t begin = at;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(out[begin - 1])) != 0) --begin;
  return begin == at ? -1 : std::stol(out.substr(begin, at - begin));
}

TEST(LiveHostile, ColaBResyncPatternIsReadAtSpeedNotSilentAndSigintIsPrompt) {
  PatternServer server({0x02, 0x02, 0x02, 0x02, 0x00, 0x10, 0x00, 0x00});
  const LiveRun r = RunThenInterrupt(
      "--sick tcp://127.0.0.1:" + std::to_string(server.port()) + " --protocol cola-b", 3.6,
      "resync_pattern");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  // Before: 7.6 s with --idle-timeout-s 0 (the parser was busy for seconds per 4 KiB).
  EXPECT_LT(r.sigint_to_exit_ms, 100.0) << r.out;
  EXPECT_LT(r.max_rss_kb, 200 * 1024) << r.out;
  // Before: ~1.6 KB/s, and the connection dropped as silent while bytes arrived.
  EXPECT_GT(Field(r.out, ": bytes "), 8L << 20) << r.out;
  EXPECT_EQ(Field(r.out, "silent "), 0) << r.out;
  EXPECT_EQ(Field(r.out, "connects "), 1) << r.out;
  EXPECT_GT(Count(r.out, "bad checksums"), 100000) << r.out;
  EXPECT_NE(r.out.find("no intact telegram while bytes arrived: 1 stretch"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("last bad telegram: bad checksum"), std::string::npos) << r.out;
  std::printf("resync pattern: SIGINT to exit %.1f ms, max RSS %ld KiB\n", r.sigint_to_exit_ms,
              r.max_rss_kb);
}

std::vector<std::uint8_t> ScaleTelegram() {
  const std::string t =
      "\x02sSN LMDscandata 1 1 C0FFEE 0 0 0 0 0 0 0 0 0 0 0 9C4 2341 0 1 DIST1 49742400 00000000 "
      "0 1388 5 3E8 7D0 0 BB8 FA0 0 0 0 0 0 0\x03";
  return {t.begin(), t.end()};
}

TEST(LiveHostile, DistScaleOf1e6IsMalformedAndMemoryStaysBounded) {
  PatternServer server(ScaleTelegram());
  const LiveRun r = RunThenInterrupt(
      "--sick tcp://127.0.0.1:" + std::to_string(server.port()) + " --max-range-m 1000", 2.0,
      "scale_1e6");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_LT(r.sigint_to_exit_ms, 100.0) << r.out;
  EXPECT_LT(r.max_rss_kb, 200 * 1024) << r.out;
  EXPECT_GT(Count(r.out, "malformed"), 100) << r.out;
  EXPECT_NE(r.out.find("0 scans tracked"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("last bad telegram: DIST1 scale 1e+06 outside [0.001, 15.259]"),
            std::string::npos)
      << r.out;
  std::printf("%sscale 1e6: SIGINT to exit %.1f ms, max RSS %ld KiB\n", r.out.c_str(),
              r.sigint_to_exit_ms, r.max_rss_kb);
}

// Scans of 361 beams at 920..990 m (DIST scale 15, within its range): the mapper's grids cover
// 2 km x 2 km; memory stays bounded and a scan in progress delays SIGINT by its own time only.
std::vector<std::uint8_t> FarScanTelegram() {
  navmap::SensorModel sensor;
  sensor.max_range_m = 1000.0;
  std::vector<double> ranges(361);
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const double s = std::sin(0.1 * static_cast<double>(i));
    ranges[i] = 920.0 + 70.0 * s * s;
  }
  const navmap::Scan scan = navmap::Scan::FromUniform(-1.5707963, 3.14159265 / 360, ranges, sensor);
  navmap::live::LmdEncodeParams e;
  return navmap::live::EncodeLmdScandata(scan, e);
}

TEST(LiveHostile, ScansOfOneKilometreKeepMemoryBoundedAndSigintPrompt) {
  PatternServer server(FarScanTelegram());
  // Tracked from the first scan (--infer-scans 1): this is about the mapper's memory and the
  // time from SIGINT to the exit while scans are tracked, not about the hold at the start.
  const LiveRun r = RunThenInterrupt("--sick tcp://127.0.0.1:" + std::to_string(server.port()) +
                                         " --max-range-m 1000 --infer-scans 1",
                                     3.0, "far_scans");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  // The scan being tracked at SIGINT is finished first (the mapper cannot be cut short): the
  // latency is one such scan's time, 25-125 ms with 1 km ranges on an idle machine, 500 ms on a
  // loaded one (a few ms at 80 m). Bounded here against a stall (before: no exit 20 s after
  // SIGINT at DIST scale 1000). Under AddressSanitizer one such scan takes 10-15 times longer
  // (1.5-2.3 s measured with an idle machine), so the bound there is wider.
#if defined(__SANITIZE_ADDRESS__)
  constexpr double kSigintToExitBoundMs = 8000.0;
#else
  constexpr double kSigintToExitBoundMs = 2000.0;
#endif
  EXPECT_LT(r.sigint_to_exit_ms, kSigintToExitBoundMs) << r.out;
  // 164 MiB in Release. Before the polygon index kept one marker per cell seen free, each stored
  // 1 km scan added its id to every cell it covered: 337 MiB with --range-noise-m 0.05, 535 MiB
  // with the noise inferred from these scans (0.55 m), as more of them were stored.
  // AddressSanitizer adds its shadow memory and keeps up to 256 MiB of freed blocks in quarantine
  // (the correlative search frees a raster per scan), so its bound is wider.
#if defined(__SANITIZE_ADDRESS__)
  constexpr long kMaxRssKb = 900L * 1024;
#else
  constexpr long kMaxRssKb = 300L * 1024;
#endif
  EXPECT_LT(r.max_rss_kb, kMaxRssKb) << r.out;
  // Reading waits while scans are queued: at most one 4 KiB chunk's scans (2 here) are left.
  EXPECT_LE(Count(r.out, "completed scan(s) not tracked"), 3) << r.out;
  EXPECT_GE(Field(r.out, "telegrams "), 2) << r.out;  // 6 to 100 in 3 s, as loaded as it is
  EXPECT_EQ(Count(r.out, "malformed"), 0) << r.out;
  std::printf("1 km scans: SIGINT to exit %.1f ms, max RSS %ld KiB\n", r.sigint_to_exit_ms,
              r.max_rss_kb);
}

// SIGINT while the first scans are held back for the range noise (--infer-scans): the exit is
// as prompt as ever (the held scans are dropped, not tracked first), and the summary counts
// them and says why.
TEST(LiveHostile, SigintDuringTheHoldDropsTheHeldScansPromptly) {
  // At most 500 scans a second: far fewer than 10000 come before the SIGINT.
  PatternServer server(FarScanTelegram(), std::chrono::microseconds(2000));
  const LiveRun r = RunThenInterrupt("--sick tcp://127.0.0.1:" + std::to_string(server.port()) +
                                         " --max-range-m 1000 --infer-scans 10000",
                                     1.0, "held_scans");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_LT(r.sigint_to_exit_ms, 2000.0) << r.out;
  EXPECT_NE(r.out.find("navmap_live: 0 scans tracked"), std::string::npos) << r.out;
  const long held = Count(r.out, "completed scan(s) not tracked");
  EXPECT_GE(held, 1) << r.out;
  EXPECT_NE(r.out.find("not tracked: read just before the interrupt, or held back to estimate "
                       "the range noise"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("start: the first " + std::to_string(held) + " scans held back "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("interrupted before they were tracked"), std::string::npos) << r.out;
}

int RunArgs(const std::string& args, std::string& out) {
  const std::string path = OutPath("cli");
  const int status =
      std::system(("timeout 20 " NAVMAP_LIVE_BIN " " + args + " > " + path + " 2>&1").c_str());
  out = Slurp(path);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(LiveHostile, TimeoutsAndRangesOutsideTheirRangesAreRefused) {
  const std::string sick = "--sick tcp://127.0.0.1:9 ";
  const std::pair<const char*, const char*> cases[] = {
      {"--idle-timeout-s 9.3e9", "--idle-timeout-s: must be in [0, 86400] s"},
      {"--idle-timeout-s 1e19", "--idle-timeout-s: must be in [0, 86400] s"},
      {"--idle-timeout-s -1", "--idle-timeout-s: must be in [0, 86400] s"},
      {"--idle-timeout-s nan", "--idle-timeout-s: not a number"},
      {"--max-backoff-s 1e10", "--max-backoff-s: must be in (0, 86400] s"},
      {"--max-range-m 1e9", "--max-range-m: must be in (0, 1000] m"},
      {"--min-range-m 1e300", "--min-range-m: must be in [0, 1000) m"},
      {"--range-noise-m inf", "--range-noise-m: not a number"},
      {"--range-noise-m 5", "--range-noise-m: must be in [0.0001, 1] m"},
      {"--range-noise-m 0.00001", "--range-noise-m: must be in [0.0001, 1] m"},
      {"--range-noise-per-m -0.001", "--range-noise-per-m: must be in [0, 1] m per m"},
      {"--range-noise-per-m 2", "--range-noise-per-m: must be in [0, 1] m per m"},
  };
  for (const auto& [args, message] : cases) {
    std::string out;
    EXPECT_EQ(RunArgs(sick + args, out), 2) << args << ": " << out;
    EXPECT_NE(out.find(std::string("navmap_live: error: ") + message), std::string::npos)
        << args << ": " << out;
  }
}

#if defined(NAVMAP_EMULATOR_BIN)
TEST(LiveHostile, EmulatorRefusesSpeedsAndRatesOutsideTheirRanges) {
  const std::pair<const char*, const char*> cases[] = {
      {"--speed 1e308", "--speed: must be in [0.001, 10000]"},
      {"--speed 1e-300", "--speed: must be in [0.001, 10000]"},
      {"--rate-hz 1e300", "--rate-hz: must be in (0, 10000]"},
  };
  for (const auto& [args, message] : cases) {
    const std::string path = OutPath("emulator_cli");
    const int status = std::system(
        ("timeout 20 " NAVMAP_EMULATOR_BIN " x.clf " + std::string(args) + " > " + path + " 2>&1")
            .c_str());
    const std::string out = Slurp(path);
    EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2) << args << ": " << out;
    EXPECT_NE(out.find(std::string("navmap_scanner_emulator: error: ") + message),
              std::string::npos)
        << args << ": " << out;
  }
}

// The emulator used to stop at a `FLASER 0` line ("the scan has no beams"), which the reader
// accepts: such scans are skipped and counted, the others served.
TEST(LiveHostile, EmulatorSkipsScansWithoutBeams) {
  const std::string log = OutPath("flaser0") + ".clf";
  {
    std::ofstream out(log);
    for (int k = 0; k < 6; ++k) {
      if (k == 2) {
        out << "FLASER 0 0 0 0 0 0 0 " << k * 0.1 + 1 << " host " << k * 0.1 + 1 << "\n";
        continue;
      }
      out << "FLASER 181";
      for (int i = 0; i < 181; ++i) out << " " << 2.0 + 0.01 * ((i * 7 + k) % 13);
      out << " 0 0 0 0 0 0 " << k * 0.1 + 1 << " host " << k * 0.1 + 1 << "\n";
    }
  }
  const std::string out_path = OutPath("flaser0_emulator");
  FILE* emu = popen(("timeout 60 " NAVMAP_EMULATOR_BIN " " + log + " --port 0 --fast > " +
                     out_path + " 2>&1 & sleep 0.5; cat " + out_path)
                        .c_str(),
                    "r");
  ASSERT_NE(emu, nullptr);
  char line[512] = {0};
  ASSERT_NE(std::fgets(line, sizeof line, emu), nullptr);
  pclose(emu);
  const std::string where = line;
  const std::string port = where.substr(where.rfind(':') + 1);
  std::string live_out;
  EXPECT_EQ(RunArgs("--sick tcp://127.0.0.1:" + port.substr(0, port.find_first_of("\r\n")) +
                        " --stamps scanner --exit-on-eof --no-status",
                    live_out),
            0)
      << live_out;
  EXPECT_NE(live_out.find("5 scans tracked"), std::string::npos) << live_out;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string emu_out = Slurp(out_path);
  // The reader counts the `FLASER 0` line as corrupt; the emulator says so and serves the rest.
  EXPECT_NE(emu_out.find("served 5 scans (1 corrupt records of the log skipped)"),
            std::string::npos)
      << emu_out;
}
#endif  // NAVMAP_EMULATOR_BIN

}  // namespace
#endif  // NAVMAP_LIVE_BIN
