#pragma once
// Command-line options of navmap_scanner_emulator.

#include <cmath>
#include <cstdio>
#include <string>

#include "common/cli.hpp"
#include "common/sensor_flags.hpp"
#include "navmap/live/lms2xx.hpp"

namespace navmap_scanner_emulator {

enum class Protocol { kColaA, kColaB, kLms2xx };

struct Options {
  std::string log;
  navmap::io::BagOptions bag;  // ROS bags: topics and frames
  int port = 2111;             // TCP scanner port
  int odometry_port = -1;      // >= 0: serve the log's odometry as text lines on this port
  Protocol protocol = Protocol::kColaA;
  double measuring_range_m = 80.0;  // lms2xx: 8, 16, 32 (mm) or 80 (cm): unit and range bits
  unsigned baud = 9600;         // lms2xx: the speed at start; bytes are paced at baud / 10 per s
  std::string pty_link;         // lms2xx: also make this symlink to the pseudo-terminal
  double rate_hz = 0.0;         // 0: the log's timing
  double speed = 1.0;           // the log's timing, this many times faster
  long max_scans = 0;           // > 0: end after this many scans
  bool fast = false;            // as fast as possible (lms2xx: still paced by the baud rate)
  int chunk_bytes = 0;          // > 0: send each telegram in pieces of this size (a slow sender)
  long drop_after_bytes = 0;    // > 0: reset the connection once, after this many bytes (a fault)
  long fault_every = 0;         // > 0: every N-th scan is sent faulty (garbage, truncated, corrupt)
  long silent_connections = 0;  // the first N TCP clients get no answer at all (a fault)
  bool host_clock = false;      // TCP: the scanner's clock runs in real time, odometry in Unix time
  long clock_restart_after = 0;  // > 0 (with host_clock): the clock restarts after N scans
  std::string device = "navmap_scanner_emulator";  // TCP: the DeviceIdent answer
};

inline void Usage(FILE* f) {
  std::fprintf(
      f,
      "usage: navmap_scanner_emulator LOG [--port N] [--protocol cola-a|cola-b|lms2xx]\n"
      "                               [--baud B] [--pty-link PATH] [--odometry-port M]\n"
      "                               [--rate-hz F | --speed S | --fast] [--chunk-bytes N]\n"
      "                               [--drop-after-bytes N] [--fault-every N]\n"
      "                               [--silent-connections N] [--scans N]\n"
      "                               [--clock log|host] [--clock-restart-after N]\n"
      "                               [--measuring-range-m 8|16|32|80] [--device NAME]\n"
      "                               [--scan-topic T] [--odom-topic T] [--odom-frame F]\n"
      "                               [--base-frame F] [--laser-frame F]\n"
      "Serves the scans of LOG as a SICK scanner: LMS1xx/5xx/TiM on 127.0.0.1:N (CoLa A/B,\n"
      "LMDscandata; answers 'sEN LMDscandata 1|0' and 'sRN LMDscandata'), or LMS2xx/PLS on a\n"
      "pseudo-terminal (binary telegrams; answers the continuous-output request 20 24).\n"
      "  --port         TCP port (default 2111; 0 picks a free one); the first line on stdout is\n"
      "                 'listening on 127.0.0.1:PORT' (lms2xx: 'serial on /dev/pts/K'), the\n"
      "                 second the log's sensor model as navmap_live flags\n"
      "  --protocol     framing (default cola-a; lms2xx: serial on a pseudo-terminal)\n"
      "  --baud         lms2xx: the line's speed at start (default 9600, as an LMS2xx after\n"
      "                 power-up); bytes are paced at B/10 per second. The speed requests\n"
      "                 20 42/41/40/48 switch it; on a client line set to another speed,\n"
      "                 requests are noise and the client reads noise\n"
      "  --measuring-range-m  lms2xx: the measuring mode: 80 (default; cm, 13 range bits),\n"
      "                 8 (mm, 13 bits), 16 (mm, 14 bits) or 32 (mm, 15 bits)\n"
      "  --pty-link     lms2xx: a symlink to the pseudo-terminal, e.g. /tmp/ttyLMS\n"
      "  --odometry-port  also serve the log's odometry as 'stamp x y theta' lines on\n"
      "                 127.0.0.1:M (third stdout line 'odometry on 127.0.0.1:M'); scans start\n"
      "                 once an odometry client is connected. Stamps: the scanner's clock\n"
      "                 (CoLa), Unix time at the telegram's end (lms2xx)\n"
      "  --rate-hz      fixed scan rate (default: the log's timestamps)\n"
      "  --speed        the log's timing, S times faster (default 1)\n"
      "  --fast         the next scan as soon as the previous one is written\n"
      "  --scans        serve only the first N scans of the log\n"
      "  --device       TCP: answer 'sRN DeviceIdent' with NAME (default\n"
      "                 navmap_scanner_emulator, a device navmap does not know) and send as it\n"
      "                 does: a TiM (TiM561, TiM781S, ...) writes 2 mm for a beam without echo,\n"
      "                 as real TiMs do; an MRS1000 (MRS1104) sends each scan as its 4 layers,\n"
      "                 an MRS6000 as its 24, the layer nearest 0 degree first and with the log's\n"
      "                 ranges, the others as a vertical wall gives them to a tilted beam\n"
      "                 (range / cos(elevation)) and 1 ms apart\n"
      "Faults, for tests:\n"
      "  --chunk-bytes  write every telegram in pieces of N bytes (1: one byte at a time)\n"
      "  --drop-after-bytes  after N bytes, usually in the middle of a telegram, go quiet\n"
      "                 for 0.5 s, then reset the connection (RST), once; the next client resumes\n"
      "  --fault-every  every N-th scan is spoilt: garbage before it, cut in half, or corrupt\n"
      "  --silent-connections  the first N TCP clients are accepted and never answered\n"
      "  --clock        TCP: the scanner's time since start-up; 'log' (default) counts the log's\n"
      "                 time from its first scan, and the odometry lines use it; 'host' runs in\n"
      "                 real time, as a scanner's does, and the odometry lines carry the Unix\n"
      "                 time of their scan\n"
      "  --clock-restart-after  with --clock host: after N scans the clock starts again near\n"
      "                 zero, as after a power cycle\n");
  std::fputs(navmap_apps::BagFlagsUsage(), f);
}

inline long Integer(navmap_apps::ArgParser& args, long min, long max) {
  const std::string flag = args.arg();
  const double v = args.Number();
  if (v < static_cast<double>(min) || v > static_cast<double>(max) || v != std::floor(v)) {
    args.Fail(flag + ": must be an integer in [" + std::to_string(min) + ", " +
              std::to_string(max) + "]");
  }
  return static_cast<long>(v);
}

/// --protocol NAME.
inline Protocol ProtocolFlag(navmap_apps::ArgParser& args) {
  const std::string name = args.Value();
  if (name == "cola-a") return Protocol::kColaA;
  if (name == "cola-b") return Protocol::kColaB;
  if (name == "lms2xx") return Protocol::kLms2xx;
  args.Fail("--protocol: unknown protocol '" + name + "' (cola-a, cola-b or lms2xx)");
}

/// Takes the current argument if it is a flag of the link and of the scanner it plays (port,
/// protocol, line speed, measuring range, name); false if it is not one. `serial_flag` is set
/// by the flags of --protocol lms2xx only.
inline bool TakeLinkFlag(navmap_apps::ArgParser& args, Options& o, bool& serial_flag) {
  const std::string& a = args.arg();
  if (a == "--port") {
    o.port = static_cast<int>(Integer(args, 0, 65535));
  } else if (a == "--odometry-port") {
    o.odometry_port = static_cast<int>(Integer(args, 0, 65535));
  } else if (a == "--protocol") {
    o.protocol = ProtocolFlag(args);
  } else if (a == "--baud") {
    o.baud = static_cast<unsigned>(Integer(args, 300, 4000000));
    if (!navmap::live::IsLms2xxBaud(o.baud))
      args.Fail("--baud: an LMS2xx runs at 9600, 19200, 38400 or 500000 baud");
    serial_flag = true;
  } else if (a == "--measuring-range-m") {
    o.measuring_range_m = args.Number();
    navmap::live::Lms2xxRangeBits bits{};
    if (!navmap::live::Lms2xxRangeBitsOf(o.measuring_range_m, bits))
      args.Fail("--measuring-range-m: an LMS2xx measures to 8, 16, 32 or 80 m");
    serial_flag = true;
  } else if (a == "--pty-link") {
    o.pty_link = args.Value();
  } else if (a == "--device") {
    o.device = args.Value();
    if (o.device.empty() || o.device.size() > 64 ||
        o.device.find_first_of(" \x02\x03") != std::string::npos) {
      args.Fail("--device: a name of 1 to 64 characters without spaces");
    }
  } else {
    return false;
  }
  return true;
}

/// Takes the current argument if it is a flag of the timing (rate, speed, clock, scans); false
/// if it is not one.
inline bool TakeTimingFlag(navmap_apps::ArgParser& args, Options& o) {
  const std::string& a = args.arg();
  if (a == "--rate-hz") {
    o.rate_hz = args.Number();
    // Up to 10 kHz (no scanner turns faster than 100 Hz); a period of at least 0.1 ms.
    if (!(o.rate_hz > 0 && o.rate_hz <= 1e4)) args.Fail("--rate-hz: must be in (0, 10000]");
  } else if (a == "--scans") {
    o.max_scans = Integer(args, 1, 1L << 40);
  } else if (a == "--speed") {
    o.speed = args.Number();
    // 1e-3 (a 1 s gap of the log lasts 17 min) to 1e4 (faster is --fast).
    if (!(o.speed >= 1e-3 && o.speed <= 1e4)) args.Fail("--speed: must be in [0.001, 10000]");
  } else if (a == "--fast") {
    o.fast = true;
  } else if (a == "--clock") {
    const std::string v = args.Value();
    if (v != "log" && v != "host") args.Fail("--clock: expected log or host, got '" + v + "'");
    o.host_clock = v == "host";
  } else if (a == "--clock-restart-after") {
    o.clock_restart_after = Integer(args, 1, 1L << 40);
  } else {
    return false;
  }
  return true;
}

/// Takes the current argument if it is a fault flag; false if it is not one.
inline bool TakeFaultFlag(navmap_apps::ArgParser& args, Options& o) {
  const std::string& a = args.arg();
  if (a == "--chunk-bytes") {
    o.chunk_bytes = static_cast<int>(Integer(args, 1, 1 << 20));
  } else if (a == "--fault-every") {
    o.fault_every = Integer(args, 1, 1L << 30);
  } else if (a == "--drop-after-bytes") {
    o.drop_after_bytes = Integer(args, 1, 1L << 40);
  } else if (a == "--silent-connections") {
    o.silent_connections = Integer(args, 0, 1000);
  } else {
    return false;
  }
  return true;
}

/// The rules between flags: what excludes what, and what is for one protocol only.
inline void CheckFlagCombinations(const navmap_apps::ArgParser& args, const Options& o,
                                  bool serial_flag) {
  if (o.log.empty()) args.Fail("no LOG given");
  if (o.protocol == Protocol::kLms2xx && o.device != Options().device) {
    args.Fail("--device: for the TCP protocols (an LMS2xx does not name itself)");
  }
  if ((o.fast ? 1 : 0) + (o.rate_hz > 0 ? 1 : 0) + (o.speed != 1.0 ? 1 : 0) > 1) {
    args.Fail("--fast, --rate-hz and --speed exclude each other");
  }
  const bool serial = o.protocol == Protocol::kLms2xx;
  if (!serial && (serial_flag || !o.pty_link.empty())) {
    args.Fail("--baud, --measuring-range-m and --pty-link are for --protocol lms2xx (serial)");
  }
  if (serial && o.host_clock) args.Fail("--clock: LMS2xx telegrams carry no clock");
  if (o.clock_restart_after > 0 && !o.host_clock) {
    args.Fail("--clock-restart-after: needs --clock host");
  }
  if (serial && (o.drop_after_bytes > 0 || o.silent_connections > 0)) {
    args.Fail("--drop-after-bytes and --silent-connections are TCP faults (cola-a, cola-b)");
  }
}

inline Options ParseArgs(int argc, char** argv) {
  Options o;
  navmap_apps::ArgParser args("navmap_scanner_emulator", Usage, argc, argv);
  bool serial_flag = false;  // --baud or --measuring-range-m: lms2xx only
  while (args.Next()) {
    if (navmap_apps::TakeBagFlag(args, o.bag) || TakeLinkFlag(args, o, serial_flag) ||
        TakeTimingFlag(args, o) || TakeFaultFlag(args, o)) {
      continue;
    }
    args.TakeLog(o.log);
  }
  CheckFlagCombinations(args, o, serial_flag);
  return o;
}

}  // namespace navmap_scanner_emulator
