#pragma once
// Command-line options of navmap_live.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/cli.hpp"
#include "common/mapper_config.hpp"
#include "common/sensor_flags.hpp"
#include "navmap/limits.hpp"
#include "navmap/matching/loop_closure.hpp"
#include "navmap/live/cola.hpp"
#include "navmap/live/live_tracker.hpp"
#include "navmap/live/lms2xx.hpp"
#include "navmap/live/stream_client.hpp"
#include "navmap/scan/range_noise.hpp"

namespace navmap_live {

/// The shared flags navmap_live has.
constexpr unsigned kCommonFlags = navmap_apps::kStrictFlag | navmap_apps::kConfigFlag |
                                  navmap_apps::kPrintConfigFlag | navmap_apps::kMapFlag |
                                  navmap_apps::kSvgFlag | navmap_apps::kTrajectoryFlag;
constexpr double kMaxTimeoutS = navmap::live::kMaxStreamTimeoutS;

enum class Stamps { kSynced, kScanner, kHost };

inline const char* StampsName(Stamps s) {
  return s == Stamps::kSynced ? "synced" : s == Stamps::kScanner ? "scanner" : "host";
}

struct Options : navmap_apps::CommonFlags {
  navmap::live::StreamEndpoint scanner;
  bool have_scanner = false;
  navmap::live::ColaProtocol protocol = navmap::live::ColaProtocol::kColaA;  // TCP scanners
  std::optional<navmap::live::StreamEndpoint> odometry;
  Stamps stamps = Stamps::kSynced;
  navmap::live::LiveTrackerParams tracker;
  navmap::Algorithm stream_algorithm = navmap::Algorithm::kLt;  // sef or lt
  navmap::SensorModel sensor;
  // --range-noise-m and --range-noise-per-m; what they leave is estimated from the scans
  navmap::io::SensorOverrides noise;
  // Scans held back before tracking begins, while one of those is estimated: the noise is
  // estimated from them, as navmap_replay reads ahead ReaderOptions::infer_scans scans
  int infer_scans = navmap::io::ReaderOptions{}.infer_scans;
  navmap::Pose2 T_robot_sensor;
  double angle_step_deg = 0.0;  // LMS2xx: 0 infers the step from the beam count
  unsigned scanner_baud = navmap::live::kLms2xxPowerUpBaud;  // LMS2xx: its speed when opened
  navmap::live::Lms2xxRangeBits range_bits = navmap::live::Lms2xxRangeBits::k13;  // LMS2xx
  std::string device;         // TCP: the model or family, when it does not answer DeviceIdent
  bool device_limits = true;  // TCP: the device's working range narrows the sensor model
  navmap::live::LayerSelection layers;  // TCP: multi-layer devices
  bool exit_on_eof = false;
  double max_backoff_s = 5.0;
  double idle_timeout_s = 3.0;
  int status = -1;           // -1: when stderr is a terminal
  std::string summary_json;  // the summary as JSON, written at exit
  // --close-loops: at exit, loop closure over the tracked scans (off by default, unlike
  // navmap_replay: a live run's poses are published as they are tracked)
  navmap::LoopClosureParams loops = [] {
    navmap::LoopClosureParams p;
    p.enabled = false;
    return p;
  }();
  std::string closed_trajectory;  // --closed-trajectory FILE: the corrected poses, at exit
};

inline void Usage(FILE* f) {
  std::fprintf(
      f,
      "usage: navmap_live --sick tcp://HOST:PORT [--protocol cola-a|cola-b] [--device NAME]\n"
      "                   [--no-device-limits] [--layer DEG | --layers all]\n"
      "       navmap_live --serial DEVICE:BAUD [--angle-step-deg D] [--scanner-baud B]\n"
      "                   [--measuring-range-m 8|16|32|80]\n"
      "                   [--odometry tcp://HOST:PORT] [--stamps synced|scanner|host]\n"
      "                   [--matcher segment-segment|segment-point|point-point]\n"
      "                   [--algorithm sef|lt|iepf] [--stream-segmenter sef|lt] [--config FILE]\n"
      "                   [--map out.json] [--svg out.svg] [--trajectory out.tum]\n"
      "                   [--summary-json summary.json] [--close-loops]\n"
      "                   [--closed-trajectory out.tum]\n"
      "                   [--max-range-m M] [--min-range-m M] [--range-noise-m S]\n"
      "                   [--range-noise-per-m G] [--infer-scans N] [--sensor-pose X,Y,YAW]\n"
      "                   [--max-backoff-s S] [--idle-timeout-s S]\n"
      "                   [--exit-on-eof] [--strict] [--status|--no-status] [--print-config]\n"
      "Tracks the pose and the polygonal map live from a SICK scanner: LMS1xx/5xx/TiM over TCP\n"
      "(LMDscandata streaming) or LMS2xx/PLS over a serial line (continuous measured values).\n"
      "Reconnects after a lost connection; Ctrl-C writes the outputs and exits 0.\n"
      "  --sick             TCP scanner (SICK's port is 2111)\n"
      "  --serial           serial scanner, e.g. /dev/ttyUSB0:38400 (8N1)\n"
      "  --protocol         TCP framing (default cola-a)\n"
      "  --device           TCP: the scanner's model or family (TiM571, TiM7xx, LMS111, LMS5xx,\n"
      "                     MRS1000, MRS6000, ...) when it does not answer; by default its\n"
      "                     answer to 'sRN DeviceIdent' names it. A known device's working\n"
      "                     range narrows --min-range-m/--max-range-m (readings below its\n"
      "                     minimum, e.g. a TiM's 2 mm, are no points)\n"
      "  --no-device-limits TCP: keep --min-range-m/--max-range-m as given\n"
      "  --layer            TCP, multi-layer scanners (MRS1000, MRS6000): track the layer at\n"
      "                     DEG degrees (the telegram's layer angle); default: the layer\n"
      "                     closest to 0; the others are counted and skipped\n"
      "  --layers all       TCP: track every layer as a 2D scan of its own, one after the other:\n"
      "                     points seen at different elevations are mapped as one plane\n"
      "  --angle-step-deg   serial: angular step (default: from the beam count)\n"
      "  --measuring-range-m  serial: the LMS2xx's measuring mode, for the range bits of its\n"
      "                     values: 8 or 80 (default; 13 bits), 16 (14 bits) or 32 (15 bits)\n"
      "  --scanner-baud     serial: the scanner's speed when the port opens (default 9600, an\n"
      "                     LMS2xx after power-up); it is asked to switch to BAUD (9600, 19200,\n"
      "                     38400 or 500000); one already at BAUD does not answer, and after 1 s\n"
      "                     the port takes BAUD all the same; equal to BAUD: no switch\n"
      "  --odometry         text stream of 'stamp x y theta' lines, paired with the scans by\n"
      "                     stamp (interpolated); without it: constant-velocity prediction\n"
      "  --stamps           scan stamps: 'synced' (TCP default: the scanner's clock mapped onto\n"
      "                     Unix time, for odometry stamped by the host), 'scanner' (its clock\n"
      "                     as is) or 'host' (Unix time at the telegram's end; serial's only)\n"
      "  --algorithm        the mapper's segmenter of each completed scan (default iepf)\n"
      "  --stream-segmenter the successive segmenter fed beam by beam (default lt)\n"
      "  --config           key = value file of mapper parameters (see --print-config)\n"
      "  --range-noise-m    1-sigma range noise (default: estimated from the scans, see\n"
      "                     --infer-scans)\n"
      "  --range-noise-per-m  its growth per metre of range (default: estimated from the scans);\n"
      "                     IEPF's and LT's thresholds grow by at most 3 G per metre\n"
      "  --infer-scans      while either is estimated, the first N scans are held back and\n"
      "                     estimate it, then tracked with it, as navmap_replay does (default\n"
      "                     100: the first pose comes N scans late, 1.3 s at 75 Hz); 1: from\n"
      "                     the first scan on, with the scans so far; at most 10000, and the\n"
      "                     hold also ends at 4 million beams; Ctrl-C in it drops them\n"
      "  --sensor-pose      mounting of the scanner on the robot (default 0,0,0)\n"
      "  --idle-timeout-s   no byte for this long is a lost connection (default 3, at most\n"
      "                     86400; 0: never)\n"
      "  --exit-on-eof      when the scanner closes the connection, write outputs and exit 0\n"
      "  --close-loops      at exit, close the loops over the tracked scans as navmap_replay\n"
      "                     does: --map and --svg get the corrected map (--trajectory keeps the\n"
      "                     poses as they were tracked and published)\n"
      "  --closed-trajectory  at exit, the corrected poses as TUM (implies --close-loops)\n"
      "  --summary-json     the summary as JSON at exit (scans, scanner, range noise and its\n"
      "                     source, odometry, clock, what was skipped)\n"
      "  --strict           the first bad telegram or odometry line ends the run (exit 4)\n");
}

inline navmap::Pose2 ParsePose(navmap_apps::ArgParser& args) {
  const std::string flag = args.arg();
  navmap::Pose2 pose;
  const std::string why = navmap_apps::ParsePoseText(args.Value(), pose);
  if (!why.empty()) args.Fail(flag + ": " + why);
  return pose;
}

inline navmap::live::StreamEndpoint Endpoint(navmap_apps::ArgParser& args, bool tcp) {
  const std::string flag = args.arg(), text = args.Value();
  try {
    auto e = navmap::live::StreamEndpoint::Parse(text, flag);
    if (tcp != (e.kind == navmap::live::StreamEndpoint::Kind::kTcp)) {
      args.Fail(flag + ": expected " + (tcp ? "tcp://HOST:PORT" : "DEVICE:BAUD") + ", got '" +
                text + "'");
    }
    return e;
  } catch (const navmap::InvalidArgument& e) {
    args.Fail(e.what());
  }
}

/// The flags seen that only some scanners have, for CheckFlagCombinations.
struct SeenFlags {
  bool stamps = false, scanner_baud = false;
  bool serial_only = false;  // --measuring-range-m
  bool tcp_only = false;     // --device, --no-device-limits, --layer, --layers
};

/// Takes the current argument if it names the streams (scanner, odometry, stamps, framing);
/// false if it does not.
inline bool TakeStreamFlag(navmap_apps::ArgParser& args, Options& o, SeenFlags& seen) {
  const std::string& a = args.arg();
  if (a == "--sick" || a == "--serial") {
    if (o.have_scanner) args.Fail("give one scanner: --sick or --serial, once");
    o.scanner = Endpoint(args, a == "--sick");
    o.have_scanner = true;
  } else if (a == "--odometry") {
    o.odometry = Endpoint(args, true);
  } else if (a == "--stamps") {
    const std::string v = args.Value();
    if (v != "synced" && v != "scanner" && v != "host")
      args.Fail("--stamps: expected synced, scanner or host, got '" + v + "'");
    o.stamps = v == "host" ? Stamps::kHost : v == "scanner" ? Stamps::kScanner : Stamps::kSynced;
    seen.stamps = true;
  } else if (a == "--protocol") {
    const std::string name = args.Value();
    if (!navmap::live::ParseColaProtocol(name, o.protocol)) {
      args.Fail("--protocol: unknown protocol '" + name + "' (cola-a or cola-b)");
    }
  } else {
    return false;
  }
  return true;
}

/// Takes the current argument if it is a flag of TCP scanners (device, layers); false if not.
inline bool TakeTcpFlag(navmap_apps::ArgParser& args, Options& o, SeenFlags& seen) {
  const std::string& a = args.arg();
  using Mode = navmap::live::LayerSelection::Mode;
  if (a == "--device") {
    o.device = args.Value();
    if (navmap::live::FindSickDevice(o.device) == nullptr) {
      args.Fail("--device: '" + o.device + "' is not in the device table (" +
                navmap::live::SickDeviceNames() + ")");
    }
  } else if (a == "--no-device-limits") {
    o.device_limits = false;
  } else if (a == "--layer") {
    if (o.layers.mode != Mode::kNearestZero) args.Fail("--layer and --layers exclude each other");
    o.layers.mode = Mode::kAngle;
    o.layers.angle_deg = args.Number();
    if (!(o.layers.angle_deg >= -90 && o.layers.angle_deg <= 90))
      args.Fail("--layer: must be in [-90, 90] degrees");
  } else if (a == "--layers") {
    const std::string v = args.Value();
    if (v != "all") args.Fail("--layers: expected all, got '" + v + "' (one layer: --layer DEG)");
    if (o.layers.mode != Mode::kNearestZero) args.Fail("--layer and --layers exclude each other");
    o.layers.mode = Mode::kAll;
  } else {
    return false;
  }
  seen.tcp_only = true;
  return true;
}

/// Takes the current argument if it is a flag of serial LMS2xx scanners; false if not.
inline bool TakeSerialFlag(navmap_apps::ArgParser& args, Options& o, SeenFlags& seen) {
  const std::string& a = args.arg();
  if (a == "--measuring-range-m") {
    if (!navmap::live::Lms2xxRangeBitsOf(args.Number(), o.range_bits))
      args.Fail("--measuring-range-m: an LMS2xx measures to 8, 16, 32 or 80 m");
    seen.serial_only = true;
  } else if (a == "--scanner-baud") {
    const double b = args.Number();
    if (!(b >= 300 && b <= 4e6 && b == std::floor(b)))
      args.Fail("--scanner-baud: expected a line speed in baud, e.g. 9600");
    o.scanner_baud = static_cast<unsigned>(b);
    seen.scanner_baud = true;
  } else if (a == "--angle-step-deg") {
    o.angle_step_deg = args.Number();
    if (!(o.angle_step_deg > 0 && o.angle_step_deg <= 5))
      args.Fail("--angle-step-deg: must be in (0, 5]");
  } else {
    return false;
  }
  return true;
}

/// Takes the current argument if it is a flag of the segmenters or the matcher; false if not.
inline bool TakeMapperFlag(navmap_apps::ArgParser& args, Options& o) {
  const std::string& a = args.arg();
  navmap::MapperParams& mp = o.tracker.mapper;
  if (a == "--matcher") {
    mp.correlator.matcher = args.Matcher();
  } else if (a == "--algorithm") {
    mp.segmenter.algorithm = args.Algorithm();
  } else if (a == "--stream-segmenter") {
    const std::string name = args.Value();
    const auto alg = navmap::ParseAlgorithm(name);
    if (!alg || *alg == navmap::Algorithm::kIepf) {
      args.Fail("--stream-segmenter: '" + name + "' is not successive (sef or lt)");
    }
    o.stream_algorithm = *alg;
  } else {
    return false;
  }
  return true;
}

/// Takes the current argument if it is a flag of the sensor model; false if not.
inline bool TakeRangeFlag(navmap_apps::ArgParser& args, Options& o) {
  const std::string& a = args.arg();
  using navmap::limits::kMaxRangeM;
  if (a == "--max-range-m") {
    o.sensor.max_range_m = args.Number();
    if (!(o.sensor.max_range_m > 0 && o.sensor.max_range_m <= kMaxRangeM))
      args.Fail("--max-range-m: must be in (0, 1000] m (no 2D scanner reaches further)");
  } else if (a == "--min-range-m") {
    o.sensor.min_range_m = args.Number();
    if (!(o.sensor.min_range_m >= 0 && o.sensor.min_range_m < kMaxRangeM))
      args.Fail("--min-range-m: must be in [0, 1000) m");
  } else if (a == "--range-noise-m") {
    o.sensor.range_noise_m = args.Number();
    // The readers' limits (SensorOverrides), so that a value the replay takes, live takes.
    if (!(o.sensor.range_noise_m >= navmap::kMinRangeNoiseM &&
          o.sensor.range_noise_m <= navmap::kMaxRangeNoiseM)) {
      args.Fail("--range-noise-m: must be in [0.0001, 1] m");
    }
    o.noise.range_noise_m = o.sensor.range_noise_m;
  } else if (a == "--range-noise-per-m") {
    o.noise.range_noise_per_m = args.Number();
    if (!(*o.noise.range_noise_per_m >= 0 && *o.noise.range_noise_per_m <= 1))
      args.Fail("--range-noise-per-m: must be in [0, 1] m per m");
  } else if (navmap_apps::TakeInferScansFlag(args, o.infer_scans)) {
  } else if (a == "--sensor-pose") {
    o.T_robot_sensor = ParsePose(args);
  } else {
    return false;
  }
  return true;
}

/// Takes the current argument if it is a flag of the connection and the run (backoff, idle
/// timeout, end of stream, status line); false if not.
inline bool TakeRunFlag(navmap_apps::ArgParser& args, Options& o) {
  const std::string& a = args.arg();
  if (a == "--max-backoff-s") {
    o.max_backoff_s = args.Number();
    if (!(o.max_backoff_s > 0 && o.max_backoff_s <= kMaxTimeoutS))
      args.Fail("--max-backoff-s: must be in (0, 86400] s");
  } else if (a == "--idle-timeout-s") {
    o.idle_timeout_s = args.Number();
    if (!(o.idle_timeout_s >= 0 && o.idle_timeout_s <= kMaxTimeoutS))
      args.Fail("--idle-timeout-s: must be in [0, 86400] s (0: never)");
  } else if (a == "--exit-on-eof") {
    o.exit_on_eof = true;
  } else if (a == "--summary-json") {
    o.summary_json = args.Value();
  } else if (a == "--close-loops") {
    o.loops.enabled = true;
  } else if (a == "--closed-trajectory") {
    o.closed_trajectory = args.Value();
    o.loops.enabled = true;
  } else if (a == "--status" || a == "--no-status") {
    o.status = a == "--status" ? 1 : 0;
  } else {
    return false;
  }
  return true;
}

/// The rules between flags: what each kind of scanner takes, and the line speeds.
inline void CheckFlagCombinations(const navmap_apps::ArgParser& args, Options& o,
                                  const SeenFlags& seen) {
  if (!o.have_scanner && !o.print_config)
    args.Fail("no scanner given: --sick tcp://HOST:PORT or --serial DEVICE:BAUD");
  const bool serial = o.scanner.kind == navmap::live::StreamEndpoint::Kind::kSerial;
  if (serial && seen.stamps && o.stamps != Stamps::kHost) {
    args.Fail("--stamps: serial LMS2xx telegrams carry no scanner clock; use host");
  }
  if (serial) o.stamps = Stamps::kHost;
  if (!serial && seen.scanner_baud) args.Fail("--scanner-baud: for --serial scanners");
  if (!serial && seen.serial_only) args.Fail("--measuring-range-m: for --serial scanners");
  if (serial && seen.tcp_only) {
    args.Fail(
        "--device, --no-device-limits, --layer and --layers: for --sick scanners (an "
        "LMS2xx has one layer and is named by --measuring-range-m)");
  }
  // A switch asks the scanner for the port's speed: both must be speeds an LMS2xx knows.
  if (serial && o.scanner_baud != o.scanner.baud) {
    for (const unsigned b : {o.scanner_baud, o.scanner.baud}) {
      if (!navmap::live::IsLms2xxBaud(b)) {
        args.Fail("an LMS2xx switches between 9600, 19200, 38400 and 500000 baud, not " +
                  std::to_string(b) + " (a scanner already at the port's speed: --scanner-baud " +
                  std::to_string(o.scanner.baud) + ")");
      }
    }
  }
  if (!(o.sensor.max_range_m > o.sensor.min_range_m))
    args.Fail("--max-range-m: must be > --min-range-m");
}

inline Options ParseArgs(int argc, char** argv) {
  Options o;
  navmap_apps::ArgParser args("navmap_live", Usage, argc, argv);
  SeenFlags seen;
  while (args.Next()) {
    if (!(TakeStreamFlag(args, o, seen) || TakeTcpFlag(args, o, seen) ||
          TakeSerialFlag(args, o, seen) || TakeMapperFlag(args, o) || TakeRangeFlag(args, o) ||
          TakeRunFlag(args, o) || args.Common(o, kCommonFlags))) {
      args.Fail("unknown option " + args.arg());
    }
  }
  CheckFlagCombinations(args, o, seen);
  if (o.status < 0) o.status = isatty(STDERR_FILENO) ? 1 : 0;
  return o;
}

}  // namespace navmap_live
