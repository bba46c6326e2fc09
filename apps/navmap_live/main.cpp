// navmap_live: tracks the pose and the polygonal map live from a SICK scanner, with Boost.Asio:
// LMS1xx/5xx/TiM over TCP (CoLa A or B, LMDscandata streaming) or LMS2xx/PLS over a serial line,
// optionally with an odometry text stream; asynchronous connects and reads, reconnect with
// backoff, outputs written on Ctrl-C, on --exit-on-eof, or when the run ends.
//
// Streamed and batch segmentation: the parser hands over every beam as soon as its bytes have
// arrived, and a successive segmenter (LT or SEF) emits each segment as soon as it is closed,
// while the telegram is still coming in. When the mapper segments with the same algorithm, it
// takes those segments (they are exactly its own); otherwise (IEPF, the default) it segments
// the completed scan itself and the streamed segments feed the status line. Either way the
// live path and navmap_replay give the same poses and map. Streamed segments are discarded
// when a telegram fails: only completed, intact scans ever reach the tracker, so no scan is
// half-applied.

#include <algorithm>
#include <boost/asio.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/clock.hpp"
#include "common/json.hpp"
#include "common/loops.hpp"
#include "common/tool_main.hpp"
#include "navmap/eval/trajectory.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/live/clock_sync.hpp"
#include "navmap/live/cola.hpp"
#include "navmap/live/live_tracker.hpp"
#include "navmap/live/lms2xx.hpp"
#include "navmap/live/odometry.hpp"
#include "navmap/live/stream_client.hpp"
#include "navmap/map/map_io.hpp"
#include "navmap/scan/range_noise.hpp"
#include "navmap/segmentation/lt.hpp"
#include "navmap/segmentation/sef.hpp"
#include "options.hpp"

namespace navmap_live {
namespace {

namespace asio = boost::asio;
namespace live = navmap::live;
using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double SteadySeconds() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

using navmap_apps::UnixSeconds;

bool IsSerial(const Options& opt) {
  return opt.scanner.kind == live::StreamEndpoint::Kind::kSerial;
}

// Set by Ctrl-C or SIGTERM while the loops are closed at exit (--close-loops).
std::atomic<bool> g_stop_closing{false};
extern "C" void StopClosing(int) { g_stop_closing = true; }

class Session {
 public:
  Session(asio::io_context& io, const Options& opt)
      : io_(io),
        opt_(opt),
        tracker_(TrackerParams(opt),
                 [this](const navmap::Scan& s, const live::LiveStep& st) { Tracked(s, st); }),
        poll_(io),
        sef_(opt.tracker.mapper.segmenter.sef),
        lt_(opt.tracker.mapper.segmenter.lt),
        reuse_(opt.tracker.mapper.segmenter.algorithm == opt.stream_algorithm),
        estimating_noise_(!opt.noise.range_noise_m || !opt.noise.range_noise_per_m),
        holding_(estimating_noise_ && opt.infer_scans > 1),
        start_(Clock::now()) {
    if (!opt.trajectory.empty()) tum_ = std::make_unique<navmap::eval::TumWriter>(opt.trajectory);
    if (!opt.closed_trajectory.empty())
      closed_tum_ = std::make_unique<navmap::eval::TumWriter>(opt.closed_trajectory);
    if (opt.loops.enabled)
      closer_ = std::make_unique<navmap::LoopCloser>(opt.tracker.mapper, opt.loops);
    if (!opt.summary_json.empty()) summary_json_.emplace(opt.summary_json);
    live::StreamClientParams sp;
    sp.endpoint = opt.scanner;
    sp.idle_timeout_s = opt.idle_timeout_s;
    sp.max_backoff_s = opt.max_backoff_s;
    sp.initial_backoff_s = std::min(sp.initial_backoff_s, opt.max_backoff_s);
    sp.stop_on_eof = opt.exit_on_eof;
    if (IsSerial(opt)) {
      MakeLms2xxParser(sp);
    } else {
      MakeColaParser(sp);
    }
    live::StreamSink sink;
    sink.on_bytes = [this](const std::uint8_t* d, std::size_t n) {
      parser_->Feed(d, n);
      if (!queued_.empty()) scanner_->Pause();  // read on once they are tracked
      CheckStrict();
      Status(false);
    };
    sink.on_reset = [this] {
      parser_->Reset();
      CheckStrict();
    };
    sink.on_end = [this] { Stop(); };
    scanner_ = std::make_unique<live::StreamClient>(io, sp, std::move(sink));
    if (opt.odometry) ConnectOdometry(io);
  }

  void Start() {
    scanner_->Start();
    if (odometry_) odometry_->Start();
    Poll();
  }

  /// Ctrl-C or SIGTERM: stop at once.
  void Interrupt() {
    interrupted_ = true;
    Stop();
  }

  void Stop() {
    poll_.cancel();
    scanner_->Stop();
    if (odometry_) odometry_->Stop();
    io_.stop();
  }

  /// After the loop: process waiting scans, write the outputs, print the summary.
  int Finish() {
    // After Ctrl-C the scans not tracked yet are dropped and counted, so that the exit is prompt:
    // those queued (the last chunk's, or the held-back ones when the hold has just ended) and
    // those still held back. At the end of the stream or at --strict they are tracked, the
    // held-back ones with the noise estimated from all of them.
    if (interrupted_) {
      for (const Queued& q : queued_) dropped_held_ += q.held ? 1 : 0;
      dropped_held_ += static_cast<long>(held_.size());
      dropped_at_interrupt_ = static_cast<long>(queued_.size() + held_.size());
      if (holding_ && !held_.empty()) {
        held_scans_ = static_cast<long>(held_.size());
        held_s_ = std::chrono::duration<double>(Clock::now() - hold_start_).count();
        interrupted_in_hold_ = true;
      }
      held_.clear();
    } else {
      ReleaseHeld();
      while (!queued_.empty()) TrackOne();
    }
    queued_.clear();
    tracker_.Flush();
    Status(true);
    if (opt_.status != 0) std::fputc('\n', stderr);
    WriteOutputs();
    PrintSummary();
    if (summary_json_) summary_json_->Write(SummaryJson());
    if (!strict_error_.empty()) {
      std::fprintf(stderr, "navmap_live: error: --strict: %s\n", strict_error_.c_str());
      return navmap_apps::kExitStrict;
    }
    return navmap_apps::kExitOk;
  }

 private:
  // The serial scanner's parser, and its start: continuous output, after the speed switch.
  void MakeLms2xxParser(live::StreamClientParams& sp) {
    live::Lms2xxParserParams pp;
    pp.sensor = opt_.sensor;
    pp.T_robot_sensor = opt_.T_robot_sensor;
    pp.angle_step_rad = opt_.angle_step_deg * navmap::kPi / 180.0;
    pp.range_bits = opt_.range_bits;
    parser_ = std::make_unique<live::Lms2xxParser>(pp, Callbacks());
    sp.start_command = live::Lms2xxRequestContinuous();
    // The scanner starts at --scanner-baud (9600 after power-up): ask it for the port's.
    sp.open_baud = opt_.scanner_baud;
    if (opt_.scanner_baud != opt_.scanner.baud) {
      sp.switch_command = live::Lms2xxRequestBaud(opt_.scanner.baud);
      sp.switch_answer = live::Lms2xxIsModeChangeAnswer;
    }
  }

  // The TCP scanner's parser, and its start: the device's name, then the stream.
  void MakeColaParser(live::StreamClientParams& sp) {
    live::ColaParserParams pp;
    pp.protocol = opt_.protocol;
    pp.sensor = opt_.sensor;
    pp.T_robot_sensor = opt_.T_robot_sensor;
    pp.device = opt_.device;
    pp.device_limits = opt_.device_limits;
    pp.layers = opt_.layers;
    parser_ = std::make_unique<live::ColaParser>(pp, Callbacks());
    const bool binary = opt_.protocol == live::ColaProtocol::kColaB;
    // The device's name first (its answer comes before the scans), then the stream.
    sp.start_command = live::FrameTelegram(opt_.protocol, live::kDeviceIdentRequest);
    const std::vector<std::uint8_t> stream =
        live::FrameTelegram(opt_.protocol, binary ? std::string("sEN LMDscandata \x01")
                                                  : std::string("sEN LMDscandata 1"));
    sp.start_command.insert(sp.start_command.end(), stream.begin(), stream.end());
  }

  // The client of the --odometry stream, feeding the tracker.
  void ConnectOdometry(asio::io_context& io) {
    live::StreamClientParams op;
    op.endpoint = *opt_.odometry;
    op.max_backoff_s = opt_.max_backoff_s;
    op.initial_backoff_s = std::min(op.initial_backoff_s, opt_.max_backoff_s);
    live::StreamSink osink;
    osink.on_bytes = [this](const std::uint8_t* d, std::size_t n) {
      for (const live::OdometrySample& s : odometry_reader_.Feed(d, n)) {
        tracker_.PushOdometry(s.stamp_s, s.T_odom_robot);
        last_odometry_arrival_s_ = SteadySeconds();
      }
      CheckStrict();
    };
    osink.on_reset = [this] { odometry_reader_.Reset(); };
    odometry_ = std::make_unique<live::StreamClient>(io, op, std::move(osink));
  }

  static live::LiveTrackerParams TrackerParams(const Options& opt) {
    live::LiveTrackerParams p = opt.tracker;
    p.expect_odometry = opt.odometry.has_value();
    return p;
  }

  // Scans waiting for late odometry are released after max_odometry_wait_s, even when nothing
  // else arrives.
  void Poll() {
    tracker_.Poll(SteadySeconds());
    CheckGarbled();
    poll_.expires_after(std::chrono::milliseconds(50));
    poll_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) Poll();
    });
  }

  // Bytes that flow while no telegram parses keep the connection (silence is measured on
  // bytes), but every stretch of kGarbledWindowS of them is counted, said once at once, and
  // reported in the summary: a wrong --protocol, or no SICK scanner at the other end.
  void CheckGarbled() {
    const live::StreamDiagnostics& d = parser_->diagnostics();
    const auto now = Clock::now();
    if (d.telegrams != stretch_telegrams_ || d.bytes == stretch_bytes_) {
      stretch_telegrams_ = d.telegrams;
      stretch_bytes_ = d.bytes;
      stretch_start_ = now;
      return;
    }
    if (now - stretch_start_ < std::chrono::duration<double>(kGarbledWindowS)) return;
    ++garbled_stretches_;
    garbled_bytes_ += d.bytes - stretch_bytes_;
    if (garbled_stretches_ == 1) {
      std::fprintf(stderr,
                   "navmap_live: warning: %s: %ld bytes in %.0f s and no intact telegram (wrong "
                   "--protocol, or not a SICK scanner?)%s%s\n",
                   opt_.scanner.ToString().c_str(), d.bytes - stretch_bytes_, kGarbledWindowS,
                   d.last_error.empty() ? "" : "; last bad telegram: ", d.last_error.c_str());
    }
    stretch_bytes_ = d.bytes;
    stretch_start_ = now;
  }

  live::StreamCallbacks Callbacks() {
    live::StreamCallbacks cb;
    cb.on_scan_begin = [this](const live::ScanHeader& h) { Begin(h); };
    cb.on_beam = [this](int index, double range_m, double angle_rad) {
      Beam(index, range_m, angle_rad);
    };
    cb.on_scan_aborted = [this](const char*) { ++aborted_; };
    cb.on_scan = [this](navmap::Scan&& scan, const live::ScanHeader& h) {
      Completed(std::move(scan), h);
    };
    return cb;
  }

  void Begin(const live::ScanHeader& h) {
    streamed_.clear();
    beams_ = h.beams;
    stream_ended_ = false;
    navmap::SensorModel sensor = h.sensor;
    ApplyRangeNoise(sensor);
    if (opt_.stream_algorithm == navmap::Algorithm::kSef)
      sef_.Begin(sensor);
    else
      lt_.Begin(sensor);
  }
  // The range noise of the scan that begins, and its growth with range: the flags' values, else
  // the estimate from the scans so far (the telegrams state neither), else 0.01 m and the
  // paper's growth. The whole scan is streamed through the segmenter with the model its first
  // beam saw; when the mapper takes the streamed segments, it has that model too (Completed).
  void ApplyRangeNoise(navmap::SensorModel& sensor) {
    ResolveRangeNoise(sensor);
    noise_applied_ = true;
  }
  void ResolveRangeNoise(navmap::SensorModel& sensor) {
    sensor.range_noise_m = 0.0;  // not stated
    sensor.range_noise_per_m = -1.0;
    navmap::io::ResolveRangeNoise(opt_.noise, noise_, sensor, noise_report_);
  }
  // The last beam (the header gives the count) closes the last segment at once, before the
  // telegram's tail and checksum have arrived.
  void Beam(int index, double range_m, double angle_rad) {
    const bool sef = opt_.stream_algorithm == navmap::Algorithm::kSef;
    if (auto seg = sef ? sef_.Push(range_m, angle_rad) : lt_.Push(range_m, angle_rad)) {
      streamed_.push_back(std::move(*seg));
    }
    if (index + 1 == beams_) EndStream();
  }
  void EndStream() {
    if (stream_ended_) return;
    stream_ended_ = true;
    const bool sef = opt_.stream_algorithm == navmap::Algorithm::kSef;
    while (auto seg = sef ? sef_.End() : lt_.End()) streamed_.push_back(std::move(*seg));
  }
  // A completed scan is queued and tracked by its own handler, one scan per handler: a chunk
  // of bytes that completes several scans never holds the loop for more than one scan, so
  // SIGINT is seen between any two (at Ctrl-C the scans still queued are dropped, counted).
  // The scanner is not read while scans are queued: at most one chunk's scans wait, and a
  // sender faster than the mapper is slowed down by TCP, as before.
  void Completed(navmap::Scan&& scan, const live::ScanHeader& h) {
    EndStream();
    if (!noise_applied_) ApplyRangeNoise(scan.sensor);
    scan.sensor.range_noise_m = noise_report_.range_noise_m;
    scan.sensor.range_noise_per_m = noise_report_.range_noise_per_m;
    noise_applied_ = false;
    // The estimate takes in every completed scan while a flag leaves something to it. A scan
    // the mapper segments itself (not with the streamed segments) then gets the estimate with
    // it, as navmap_replay's scans do (a held scan gets it when the hold ends).
    if (estimating_noise_) {
      noise_.Add(scan);
      if (!reuse_ && !holding_) ResolveRangeNoise(scan.sensor);
    }
    stream_segments_ = static_cast<int>(streamed_.size());
    stream_segments_total_ += stream_segments_;
    scan.stamp_s = Stamp(h);
    if (holding_) {
      // Its streamed segments had the noise of the scans before it: the mapper segments it.
      if (held_.empty()) hold_start_ = Clock::now();
      held_beams_ += static_cast<long>(scan.size());
      held_.push_back({std::move(scan), {}, true});
      streamed_ = {};
      // The hold ends at --infer-scans scans, at kMaxHeldBeams, or before the odometry buffer
      // would drop samples the held scans need (it keeps max_samples).
      const live::OdometryBuffer& odometry = tracker_.odometry();
      if (static_cast<int>(held_.size()) >= opt_.infer_scans || held_beams_ >= kMaxHeldBeams ||
          2 * odometry.size() >= odometry.params().max_samples) {
        ReleaseHeld();
        asio::post(io_, [this] { TrackQueued(); });
      }
      return;
    }
    queued_.push_back({std::move(scan), std::move(streamed_)});
    streamed_ = {};
    if (queued_.size() == 1) asio::post(io_, [this] { TrackQueued(); });
  }
  // The end of the hold: the scans held back get the noise estimated from all of them (as
  // navmap_replay's first scans get the estimate of the scans it read ahead) and are queued.
  void ReleaseHeld() {
    if (!holding_) return;
    holding_ = false;
    held_scans_ = static_cast<long>(held_.size());
    if (!held_.empty()) held_s_ = std::chrono::duration<double>(Clock::now() - hold_start_).count();
    for (Queued& q : held_) {
      ResolveRangeNoise(q.scan.sensor);
      queued_.push_back(std::move(q));
    }
    held_.clear();
  }
  void TrackQueued() {
    if (queued_.empty()) return;
    TrackOne();
    if (!queued_.empty())
      asio::post(io_, [this] { TrackQueued(); });
    else
      scanner_->Resume();
  }
  void TrackOne() {
    Queued q = std::move(queued_.front());
    queued_.pop_front();
    const auto t0 = Clock::now();
    // When the mapper segments with the streaming algorithm (and its parameters), it takes the
    // streamed segments, which are what it would compute: the scan is segmented by the time
    // its telegram has ended.
    if (reuse_ && !q.held)
      tracker_.PushScan(std::move(q.scan), SteadySeconds(), std::move(q.segments));
    else
      tracker_.PushScan(std::move(q.scan), SteadySeconds());
    // The streamed segments were complete when the telegram ended; the mapper's (when the
    // scan did not wait for its odometry) at the end of PushScan.
    if (tracked_now_ && !reuse_) stream_lead_ms_ = Ms(Clock::now() - t0);
    tracked_now_ = false;
  }

  // The scan's stamp, at the end of its telegram: the host's time; the scanner's clock; or
  // (synced) the scanner's clock mapped onto the host's steady clock, then into Unix time with
  // the clocks' difference now (so an NTP step moves it as it moves the odometry's stamps).
  double Stamp(const live::ScanHeader& h) {
    if (opt_.stamps == Stamps::kHost || !h.has_scanner_time) return UnixSeconds();
    const double scanner_s = ticks_.Seconds(h.time_since_startup_us);
    if (opt_.stamps == Stamps::kScanner) return scanner_s;
    const double steady_s = SteadySeconds();
    return clock_.ToHost(scanner_s, steady_s) + (UnixSeconds() - steady_s);
  }

  void Tracked(const navmap::Scan& scan, const live::LiveStep& step) {
    trajectory_.push_back(step.step.T_map_robot);
    if (step.T_odom_robot) {
      odometry_path_.push_back(*step.T_odom_robot);
    } else {
      CheckClocks(scan.stamp_s);
    }
    if (tum_) tum_->Write(scan.stamp_s, step.step.T_map_robot);
    if (closer_) {
      closer_->Add(scan, step.step, &tracker_.mapper().segments());
      stamps_.push_back(scan.stamp_s);
    }
    if (step.step.match.status == navmap::MatchStatus::kNoSurface) ++no_surface_;
    tracked_now_ = true;
  }

  // Odometry that flows but never pairs, its stamps far from the scans': two clocks. Said once,
  // at once and in the summary.
  void CheckClocks(double scan_stamp_s) {
    if (!clock_warning_.empty() || tracker_.odometry().empty()) return;
    // Odometry that stopped is no clock problem (its source died or paused).
    if (SteadySeconds() - last_odometry_arrival_s_ > kOdometryFlowingS) return;
    const double gap_s = tracker_.odometry().newest().stamp_s - scan_stamp_s;
    if (std::abs(gap_s) < kClockMismatchS) return;
    char text[256];
    std::snprintf(text, sizeof text,
                  "the odometry stamps are %.0f s %s the scan stamps: not one clock (scans "
                  "stamped '%s'; see --stamps)",
                  std::abs(gap_s), gap_s > 0 ? "after" : "before", StampsName(opt_.stamps));
    clock_warning_ = text;
    std::fprintf(stderr, "navmap_live: warning: %s\n", text);
  }

  void CheckStrict() {
    if (!opt_.strict || !strict_error_.empty()) return;
    const live::StreamDiagnostics& d = parser_->diagnostics();
    if (d.errors() > 0 || d.garbage_bytes > 0) {
      strict_error_ = "bad scanner data: " + std::to_string(d.errors()) + " bad telegram(s), " +
                      std::to_string(d.garbage_bytes) + " garbage byte(s)";
    } else if (odometry_reader_.stats().bad_lines > 0) {
      strict_error_ = "bad odometry " + odometry_reader_.errors().front();
    }
    if (!strict_error_.empty()) Stop();
  }

  void Status(bool force) {
    if (opt_.status == 0) return;
    const auto now = Clock::now();
    if (!force && now - last_status_ < std::chrono::milliseconds(100)) return;
    last_status_ = now;
    if (holding_) {
      std::fprintf(stderr, "\r%zu of %d scans held back to estimate the range noise ",
                   held_.size(), opt_.infer_scans);
      std::fflush(stderr);
      return;
    }
    const double s = std::chrono::duration<double>(now - start_).count();
    const live::LiveTrackerStats& t = tracker_.stats();
    const navmap::Pose2 pose = trajectory_.empty() ? navmap::Pose2() : trajectory_.back();
    char lead[40];
    if (reuse_)
      std::snprintf(lead, sizeof lead, "mapped");
    else
      std::snprintf(lead, sizeof lead, "%.2f ms early", stream_lead_ms_);
    std::fprintf(stderr,
                 "\r%ld scans %.1f/s  pose %.2f %.2f %.1f°  map %zu  %s  stream %d segs (%s)  "
                 "errors %ld  aborted %ld  reconnects %ld ",
                 t.scans, s > 0 ? static_cast<double>(t.scans) / s : 0.0, pose.x(), pose.y(),
                 pose.theta() * 57.29577951308232, tracker_.mapper().map().segments().size(),
                 tracker_.has_odometry() ? "odometry" : "constant velocity", stream_segments_, lead,
                 parser_->diagnostics().errors(), aborted_, Reconnects());
    std::fflush(stderr);
  }

  [[nodiscard]] long Reconnects() const {
    const live::StreamClientStats& c = scanner_->stats();
    return c.failures + std::max(0L, c.connects - 1);
  }

  void WriteOutputs() {
    if (tum_) tum_->Close();
    const navmap::NavMap* map = &tracker_.mapper().map();
    const std::vector<navmap::Pose2>* poses = &trajectory_;
    if (closer_) {
      // The run's signal handling has ended: Ctrl-C or SIGTERM now stops looking for loops,
      // and the loops found so far are solved and written.
      std::signal(SIGINT, StopClosing);
      std::signal(SIGTERM, StopClosing);
      if (closer_->size() > 0 && opt_.status != 0) {
        std::fprintf(stderr, "closing the loops over %zu scans (Ctrl-C stops it)\n",
                     closer_->size());
      }
      loops_ = navmap_apps::CloseLoops(*closer_, &g_stop_closing);
      for (std::size_t k = 0; closed_tum_ && k < stamps_.size(); ++k) {
        closed_tum_->Write(stamps_[k], loops_->poses[k]);
      }
      if (closed_tum_) closed_tum_->Close();
      if (loops_->map) map = &*loops_->map;
      poses = &loops_->poses;
    }
    if (!opt_.map_json.empty()) navmap::SaveMap(*map, opt_.map_json);
    if (!opt_.svg.empty()) {
      navmap::MapSvgOptions svg;
      svg.caption = "navmap_live";
      navmap::SaveMapSvg(*map, opt_.svg, *poses, odometry_path_, svg);
    }
  }

  void PrintSummary() const {
    PrintScannerSummary();
    PrintOdometryAndClock();
    std::printf("  prediction: %s\n", tracker_.prediction_source());
    std::printf("  ");
    navmap_apps::PrintLoops(stdout, loops_, "--close-loops closes them at exit",
                            "--map, --svg and --closed-trajectory are the corrected ones "
                            "(--trajectory the tracked poses)");
    PrintSkipped();
    for (const std::string* f : {&opt_.trajectory, &opt_.closed_trajectory, &opt_.map_json,
                                 &opt_.svg, &opt_.summary_json}) {
      if (!f->empty()) std::printf("wrote %s\n", f->c_str());
    }
  }

  // The summary as one JSON object (--summary-json): the same facts as PrintSummary.
  std::string SummaryJson() const {
    using navmap_apps::JsonNumber;
    using navmap_apps::JsonString;
    const live::StreamDiagnostics& d = parser_->diagnostics();
    const live::LiveTrackerStats& t = tracker_.stats();
    const live::StreamClientStats& c = scanner_->stats();
    const auto num = [](long v) { return std::to_string(v); };
    std::string odometry = "null";
    if (opt_.odometry) {
      const auto& r = odometry_reader_.stats();
      odometry = "{\"endpoint\": " + JsonString(opt_.odometry->ToString()) +
                 ", \"samples\": " + num(tracker_.odometry().stats().pushed) +
                 ", \"scans_paired\": " + num(t.with_odometry) +
                 ", \"scans_without\": " + num(t.odometry_missed) +
                 ", \"bad_lines\": " + num(r.bad_lines) +
                 ", \"out_of_order\": " + num(tracker_.odometry().stats().out_of_order) + "}";
    }
    std::string clock = "null";
    if (clock_.samples() > 0) {
      clock = "{\"offset_s\": " + JsonNumber(clock_.offset_s() + UnixSeconds() - SteadySeconds()) +
              ", \"scanner_restarts\": " + num(clock_.resets()) + "}";
    }
    return "{\"scans_tracked\": " + num(t.scans) +
           ", \"map_segments\": " + std::to_string(tracker_.mapper().map().segments().size()) +
           ", \"streamed_segments\": " + num(stream_segments_total_) +
           ", \"scanner\": {\"endpoint\": " + JsonString(opt_.scanner.ToString()) +
           ", \"bytes\": " + num(d.bytes) + ", \"telegrams\": " + num(d.telegrams) +
           ", \"other_telegrams\": " + num(d.other_telegrams) +
           ", \"connects\": " + num(c.connects) + ", \"reconnects\": " + num(Reconnects()) +
           ", \"lost\": " + num(c.lost) + ", \"silent\": " + num(c.idle_timeouts) + "}, " +
           navmap_apps::RangeNoiseJsonMembers(noise_report_) +
           ", \"held_scans\": " + num(held_scans_) + ", \"held_s\": " + JsonNumber(held_s_) +
           ", \"odometry\": " + odometry +
           ", \"clock\": " + clock +
           ", \"prediction\": " + JsonString(tracker_.prediction_source()) +
           ", \"loops\": " + navmap_apps::LoopsJson(loops_) +
           ", \"skipped\": {\"garbage_bytes\": " + num(d.garbage_bytes) +
           ", \"bad_checksums\": " + num(d.checksum_errors) +
           ", \"truncated\": " + num(d.truncated) + ", \"malformed\": " + num(d.malformed) +
           ", \"oversized\": " + num(d.oversized) + ", \"scans_aborted\": " + num(aborted_) +
           ", \"scans_out_of_order\": " + num(t.out_of_order_scans) +
           ", \"scans_on_no_surface\": " + num(no_surface_) +
           ", \"scans_not_tracked_at_interrupt\": " + num(dropped_at_interrupt_) +
           ", \"beams_beyond_1km\": " + num(d.out_of_range_beams) +
           ", \"last_bad_telegram\": " + JsonString(d.last_error) +
           ", \"last_connection_error\": " + JsonString(c.last_error) +
           "}, \"strict_error\": " + JsonString(strict_error_) + "}\n";
  }

  // The scans and the map, the scanner's bytes and connections, its status and device.
  void PrintScannerSummary() const {
    const live::StreamDiagnostics& d = parser_->diagnostics();
    const live::LiveTrackerStats& t = tracker_.stats();
    const live::StreamClientStats& c = scanner_->stats();
    std::printf("navmap_live: %ld scans tracked, map %zu segments, %ld streamed segments%s\n",
                t.scans, tracker_.mapper().map().segments().size(), stream_segments_total_,
                reuse_ ? " (mapped: the mapper's segmentation)" : "");
    std::printf(
        "  scanner %s: bytes %ld  telegrams %ld  other telegrams %ld  connects %ld  "
        "reconnects %ld  lost %ld  silent %ld\n",
        opt_.scanner.ToString().c_str(), d.bytes, d.telegrams, d.other_telegrams, c.connects,
        Reconnects(), c.lost, c.idle_timeouts);
    std::printf("  sensor: range noise %s\n", navmap_apps::RangeNoiseText(noise_report_).c_str());
    if (held_scans_ > 0) {
      std::printf("  start: the first %ld scans held back %.2f s to estimate the range noise from "
                  "them (--infer-scans)%s\n",
                  held_scans_, held_s_,
                  interrupted_in_hold_ ? "; interrupted before they were tracked" : "");
    }
    if (const auto* lms = dynamic_cast<const live::Lms2xxParser*>(parser_.get())) {
      const live::Lms2xxStatusCounts& s = lms->status_counts();
      std::printf(
          "  scanner status: %ld information, %ld warnings, %ld errors, %ld fatal, %ld "
          "implausible values, %ld polluted screen\n",
          s.info, s.warnings, s.errors, s.fatal, s.implausible, s.pollution);
    }
    if (const auto* cola = dynamic_cast<const live::ColaParser*>(parser_.get())) {
      PrintDevice(*cola);
    }
    if (!scanner_->params().switch_command.empty()) {
      std::printf("  line speed: %u -> %u baud, %ld switches, %ld unanswered (already at speed?)\n",
                  opt_.scanner_baud, opt_.scanner.baud, c.speed_switches, c.switches_unanswered);
    }
  }

  // The odometry stream and the scanner's clock.
  void PrintOdometryAndClock() const {
    const live::LiveTrackerStats& t = tracker_.stats();
    if (opt_.odometry) {
      const auto& r = odometry_reader_.stats();
      std::printf(
          "  odometry %s: %ld samples, %ld scans paired, %ld without odometry, %ld bad "
          "lines, %ld out of order\n",
          opt_.odometry->ToString().c_str(), tracker_.odometry().stats().pushed, t.with_odometry,
          t.odometry_missed, r.bad_lines, tracker_.odometry().stats().out_of_order);
      for (const std::string& e : odometry_reader_.errors()) std::printf("    %s\n", e.c_str());
    }
    if (clock_.samples() > 0) {
      // The offset to Unix time: the sync's (to the steady clock) and the clocks' difference.
      std::printf("  clock: the scanner's on host time, offset %.6f s, %ld scanner restarts\n",
                  clock_.offset_s() + UnixSeconds() - SteadySeconds(), clock_.resets());
    }
    if (!clock_warning_.empty()) std::printf("  warning: %s\n", clock_warning_.c_str());
  }

  // Everything the parser skipped, and the last errors.
  void PrintSkipped() const {
    const live::StreamDiagnostics& d = parser_->diagnostics();
    const live::LiveTrackerStats& t = tracker_.stats();
    const live::StreamClientStats& c = scanner_->stats();
    std::printf(
        "  skipped: %ld garbage bytes, %ld bad checksums, %ld truncated, %ld malformed, %ld "
        "oversized, %ld scans aborted, %ld scans out of order\n",
        d.garbage_bytes, d.checksum_errors, d.truncated, d.malformed, d.oversized, aborted_,
        t.out_of_order_scans);
    if (no_surface_ > 0) {
      std::printf(
          "  %ld scan(s) on no surface (their ranges continue no neighbour: garbage), "
          "tracked by the prediction, not mapped\n",
          no_surface_);
    }
    if (dropped_at_interrupt_ > 0) {
      std::printf("  %ld completed scan(s) not tracked: read just before the interrupt%s\n",
                  dropped_at_interrupt_,
                  dropped_held_ > 0 ? ", or held back to estimate the range noise" : "");
    }
    if (d.out_of_range_beams > 0) {
      std::printf("  beams beyond %.0f m (no 2D scanner reaches there): %ld, taken as no return\n",
                  navmap::limits::kMaxRangeM, d.out_of_range_beams);
    }
    if (garbled_stretches_ > 0) {
      std::printf(
          "  no intact telegram while bytes arrived: %ld stretch(es) of %.0f s, %ld bytes (the "
          "connection was kept: silence is measured on bytes)\n",
          garbled_stretches_, kGarbledWindowS, garbled_bytes_);
    }
    if (!d.last_error.empty()) std::printf("  last bad telegram: %s\n", d.last_error.c_str());
    if (!c.last_failure.empty() && c.last_failure != c.last_error) {
      std::printf("  last failed connect: %s\n", c.last_failure.c_str());
    }
    if (!c.last_error.empty()) std::printf("  last connection error: %s\n", c.last_error.c_str());
  }

  // The device, the beams its limits made no points, and the layers.
  void PrintDevice(const live::ColaParser& cola) const {
    const navmap::live::SickDevice* dev = cola.device();
    const std::string name =
        !opt_.device.empty() ? opt_.device + " (--device)"
        : cola.device_name().empty()
            ? std::string("not named (no DeviceIdent answer; --device names it)")
            : cola.device_name();
    if (dev == nullptr) {
      std::printf("  device: %s, not in the device table: no device limits\n", name.c_str());
    } else {
      std::printf("  device: %s, %s%s%s: working range %g-%g m%s (%s)\n", name.c_str(), dev->family,
                  *dev->model != '\0' ? " " : "", dev->model, dev->min_range_m, dev->max_range_m,
                  opt_.device_limits ? "" : ", not applied (--no-device-limits)", dev->source);
    }
    const live::StreamDiagnostics& d = cola.diagnostics();
    const navmap::SensorModel& m = cola.sensor();
    std::printf(
        "  beams: %ld no echo (0), %ld below the minimum range %g m, %ld at or beyond the "
        "maximum %g m\n",
        d.no_echo_beams, d.below_min_beams, m.min_range_m, d.beyond_max_beams, m.max_range_m);
    const std::vector<double> layers = cola.layer_angles_deg();
    if (layers.size() <= 1 && d.other_layer_scans == 0 &&
        opt_.layers.mode == live::LayerSelection::Mode::kNearestZero) {
      return;
    }
    std::string seen;
    for (const double a : layers)
      seen += (seen.empty() ? "" : ", ") + navmap::params::FormatNumber(a);
    if (opt_.layers.mode == live::LayerSelection::Mode::kAll) {
      std::printf("  layers: %zu seen (%s deg), all tracked as one plane (--layers all)\n",
                  layers.size(), seen.c_str());
      return;
    }
    const auto tracked = cola.delivered_layer_deg();
    std::printf("  layers: %zu seen (%s deg), tracked %s deg, %ld scans of other layers skipped\n",
                layers.size(), seen.c_str(),
                tracked ? navmap::params::FormatNumber(*tracked).c_str() : "none yet",
                d.other_layer_scans);
  }

  asio::io_context& io_;
  const Options& opt_;
  live::LiveTracker tracker_;
  asio::steady_timer poll_;
  std::unique_ptr<live::TelegramParser> parser_;
  std::unique_ptr<live::StreamClient> scanner_, odometry_;
  live::OdometryLineReader odometry_reader_;
  live::TickUnwrapper ticks_;
  live::ClockSync clock_;  // --stamps synced
  navmap::SefSegmenter sef_;
  navmap::LtSegmenter lt_;
  navmap::RangeNoiseEstimator noise_;      // the range noise from the scans so far
  navmap::io::SensorReport noise_report_;  // its range_noise fields: the model of the last scan
  bool noise_applied_ = false;             // the scan under way has its range noise (Begin)
  const bool reuse_;                       // the mapper takes the streamed segments
  const bool estimating_noise_;  // the flags leave the noise or its growth to the estimate
  std::vector<navmap::Segment> streamed_;
  std::unique_ptr<navmap::eval::TumWriter> tum_;
  std::unique_ptr<navmap::eval::TumWriter> closed_tum_;  // --closed-trajectory, at exit
  std::unique_ptr<navmap::LoopCloser> closer_;            // --close-loops
  std::vector<double> stamps_;                            // of the scans given to closer_
  std::optional<navmap_apps::ClosedLoops> loops_;         // what closer_ gave, at exit
  std::optional<navmap_apps::SummaryFile> summary_json_;  // --summary-json, opened at start
  std::vector<navmap::Pose2> trajectory_;
  std::vector<navmap::Pose2> odometry_path_;  // the odometry paired with the tracked scans
  long aborted_ = 0, stream_segments_total_ = 0;
  int stream_segments_ = 0, beams_ = 0;
  bool stream_ended_ = true;
  double stream_lead_ms_ = 0.0;
  bool tracked_now_ = false;
  struct Queued {
    navmap::Scan scan;
    std::vector<navmap::Segment> segments;  // streamed
    bool held = false;  // held back at the start: the mapper segments it (no `segments`)
  };
  std::deque<Queued> queued_;  // completed scans not yet tracked
  // The first scans, held back while the noise is estimated from them (--infer-scans).
  bool holding_;
  std::vector<Queued> held_;
  Clock::time_point hold_start_;
  long held_scans_ = 0, held_beams_ = 0, dropped_held_ = 0;
  bool interrupted_in_hold_ = false;  // Ctrl-C came before the held-back scans were tracked
  double held_s_ = 0.0;
  // The hold also ends at this many beams (some 100 MB of scans): a scanner of many beams per
  // scan with a large --infer-scans does not fill the memory.
  static constexpr long kMaxHeldBeams = 4'000'000;
  bool interrupted_ = false;
  long dropped_at_interrupt_ = 0;
  long no_surface_ = 0;  ///< tracked scans whose ranges lie on no surface (kNoSurface)
  std::string strict_error_;
  std::string clock_warning_;
  static constexpr double kClockMismatchS = 10.0;   // odometry this far from a scan: two clocks
  static constexpr double kOdometryFlowingS = 1.0;  // odometry arrived this recently: it flows
  double last_odometry_arrival_s_ = -1e300;         // steady clock
  static constexpr double kGarbledWindowS = 3.0;    // bytes, no telegram, this long: counted
  long stretch_telegrams_ = 0, stretch_bytes_ = 0, garbled_stretches_ = 0, garbled_bytes_ = 0;
  Clock::time_point stretch_start_ = Clock::now();
  Clock::time_point start_, last_status_;
};

int Track(const Options& opt) {
  asio::io_context io;
  // Not destroyed: the process ends right after, and freeing a large map's hash grids cell by
  // cell took 100 ms of the time from Ctrl-C to the exit (1 km ranges). The outputs are
  // written and closed by Finish(). Under AddressSanitizer it is destroyed (below), so that
  // its leak checker sees everything else.
  auto* session = new Session(io, opt);
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([session](const boost::system::error_code& ec, int) {
    if (!ec) session->Interrupt();
  });
  session->Start();
  io.run();
  const int code = session->Finish();
#if defined(__SANITIZE_ADDRESS__)
  delete session;
#endif
  return code;
}

int Run(int argc, char** argv) {
  Options opt = ParseArgs(argc, argv);
  navmap_apps::ConfigKeys keys;
  keys.Add("", opt.tracker.mapper);
  keys.Add("loops.", opt.loops);
  navmap_apps::AddMapperAliases(keys);
  navmap_apps::LoadConfig("navmap_live", keys, opt.config, [&opt] {
    return navmap_apps::Violations(opt.tracker, opt.loops);
  });
  if (!opt.closed_trajectory.empty() && !opt.loops.enabled) {
    throw navmap_apps::UsageError("--closed-trajectory: the config turns loop closure off "
                                  "(loops.enabled = false)");
  }
  if (opt.print_config) {
    std::printf("# odometry: %s (a flag, not a key)\n",
                opt.odometry ? opt.odometry->ToString().c_str() : "none (constant velocity)");
    navmap_apps::PrintConfig(stdout, "navmap_live", keys);
    return navmap_apps::kExitOk;
  }
  return Track(opt);
}

}  // namespace
}  // namespace navmap_live

int main(int argc, char** argv) {
  return navmap_apps::Main("navmap_live", argc, argv, navmap_live::Run);
}
