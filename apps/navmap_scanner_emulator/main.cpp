// navmap_scanner_emulator: plays a CARMEN or MRPT log as a SICK scanner, so the live path is
// testable end to end without hardware: LMS1xx/5xx/TiM over TCP on 127.0.0.1 (CoLa A or CoLa B,
// LMDscandata telegrams) or LMS2xx/PLS on a pseudo-terminal (binary measured-value telegrams,
// paced at the baud rate), at the log's timing, at a fixed rate, or as fast as possible;
// optionally with the log's odometry as a text stream on a second TCP port. One client at a
// time; the log position carries over to the next client. At the end of the log the connection
// is closed and the emulator exits 0.

#include <unistd.h>

#include <algorithm>
#include <boost/asio.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/clock.hpp"
#include "common/tool_main.hpp"
#include "links.hpp"
#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/live/cola.hpp"
#include "navmap/live/lms2xx.hpp"
#include "navmap/live/odometry.hpp"
#include "navmap/live/sick_devices.hpp"
#include "navmap/scan/range_noise.hpp"
#include "options.hpp"

namespace navmap_scanner_emulator {
namespace {

namespace live = navmap::live;
using navmap::kPi;
using navmap_apps::UnixSeconds;

class Server {
 public:
  Server(asio::io_context& io, const Options& opt, ScanSource& source)
      : io_(io), opt_(opt), source_(source), acceptor_(io), timer_(io), pace_(io) {
    if (serial()) {
      auto pty = std::make_unique<PtyLink>(io);
      pty_ = pty.get();
      where_ = "serial on " + pty->slave_path();
      if (!opt.pty_link.empty()) {
        unlink(opt.pty_link.c_str());
        if (symlink(pty->slave_path().c_str(), opt.pty_link.c_str()) != 0) {
          throw navmap::Error("cannot create the link " + opt.pty_link);
        }
        where_ += " (" + opt.pty_link + ")";
      }
      link_ = std::move(pty);
    } else {
      const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"),
                             static_cast<unsigned short>(opt.port));
      acceptor_.open(ep.protocol());
      acceptor_.set_option(tcp::acceptor::reuse_address(true));
      acceptor_.bind(ep);
      acceptor_.listen();
      where_ = "listening on 127.0.0.1:" + std::to_string(acceptor_.local_endpoint().port());
    }
    if (opt.odometry_port >= 0) {
      odometry_ = std::make_unique<OdometryServer>(io, opt.odometry_port);
    }
  }
  [[nodiscard]] const std::string& where() const { return where_; }
  [[nodiscard]] const OdometryServer* odometry() const { return odometry_.get(); }

  void Start() {
    if (odometry_) odometry_->Start();
    if (serial()) {
      NewSession();
      Read();
    } else {
      Accept();
    }
  }

 private:
  [[nodiscard]] bool serial() const { return opt_.protocol == Protocol::kLms2xx; }
  [[nodiscard]] live::ColaProtocol cola() const {
    return opt_.protocol == Protocol::kColaB ? live::ColaProtocol::kColaB
                                             : live::ColaProtocol::kColaA;
  }

  void NewSession() {
    ++session_;
    streaming_ = writing_ = scan_sent_ = false;
    queue_.clear();
    live::StreamCallbacks cb;
    cb.on_telegram = [this](const std::string& t) { Command(t); };
    if (serial()) {
      live::Lms2xxParserParams pp;
      pp.direction = live::Lms2xxDirection::kHostToSensor;
      parser_ = std::make_unique<live::Lms2xxParser>(pp, std::move(cb));
    } else {
      live::ColaParserParams pp;
      pp.protocol = cola();
      parser_ = std::make_unique<live::ColaParser>(pp, std::move(cb));
    }
  }

  void Accept() {
    acceptor_.async_accept([this](const ErrorCode& ec, tcp::socket socket) {
      if (ec) return;
      if (silenced_ < opt_.silent_connections) {
        // A scanner that never answers: hold the connection, read nothing, send nothing.
        ++silenced_;
        silent_.push_back(std::make_unique<tcp::socket>(std::move(socket)));
        return Accept();
      }
      link_ = std::make_unique<TcpLink>(std::move(socket));
      NewSession();
      Read();
    });
  }

  void Read() {
    link_->AsyncRead(asio::buffer(buf_),
                     [this, session = session_](const ErrorCode& ec, std::size_t n) {
                       if (session != session_) return;  // a handler of a dropped connection
                       if (ec) return Drop();
                       // On a line at another speed than the scanner's, requests are noise.
                       if (!serial() || LineSpeedsMatch()) parser_->Feed(buf_.data(), n);
                       if (link_) Read();
                     });
  }

  // A client left: wait for the next one, the log position carries over. (A pseudo-terminal
  // is never dropped: the emulator holds its slave open.)
  void Drop() {
    if (!link_ || serial()) return;
    link_->Close(false);
    link_.reset();
    ++session_;
    timer_.cancel();
    Accept();
  }

  static bool Is(const std::string& t, const char* prefix) { return t.rfind(prefix, 0) == 0; }

  void Command(const std::string& t) {
    if (serial()) return SerialCommand(t);
    const bool binary = opt_.protocol == Protocol::kColaB;
    if (Is(t, "sEN LMDscandata ")) {
      const char arg = t.size() > 16 ? t[16] : '0';
      const bool on = arg == '1' || arg == '\x01';
      Send(live::FrameTelegram(cola(),
                               binary ? std::string("sEA LMDscandata ") + (on ? '\x01' : '\x00')
                                      : std::string("sEA LMDscandata ") + (on ? "1" : "0")));
      StartStreaming(on);
    } else if (Is(t, "sRN LMDscandata")) {
      SendScan("sRA");
    } else if (Is(t, "sRN DeviceIdent")) {
      Send(live::FrameTelegram(cola(), live::EncodeDeviceIdent(cola(), opt_.device, "V1.0")));
    } else {
      Send(live::FrameTelegram(cola(), binary ? std::string("sFA \x00\x01", 6) : "sFA 1"));
    }
  }

  void SerialCommand(const std::string& payload) {
    const live::Lms2xxRequest r = live::ClassifyLms2xxRequest(payload);
    if (r == live::Lms2xxRequest::kOther) return Send({live::kLms2xxNak});
    std::vector<std::uint8_t> reply{live::kLms2xxAck};
    const std::vector<std::uint8_t> mode = live::Lms2xxModeChangeReply();
    reply.insert(reply.end(), mode.begin(), mode.end());
    if (r == live::Lms2xxRequest::kSetBaud) {
      // Answered at the old speed; the new one holds from then on.
      const unsigned baud = live::Lms2xxRequestedBaud(payload);
      return Send(reply, [this, baud] { line_baud_ = baud; });
    }
    Send(reply);
    StartStreaming(r == live::Lms2xxRequest::kStartContinuous);
  }

  void StartStreaming(bool on) {
    const bool was = streaming_;
    streaming_ = on;
    if (on && !was) Schedule(0.0);
  }

  void Schedule(double delay_s) {
    timer_.expires_after(std::chrono::microseconds(static_cast<long>(delay_s * 1e6)));
    timer_.async_wait([this](const ErrorCode& ec) {
      if (ec || !link_ || !streaming_) return;
      // With --odometry-port, the robot's odometry must be up before the scans start.
      if (odometry_ && !odometry_->connected()) return Schedule(0.02);
      SendScan("sSN");
    });
  }

  void SendScan(const char* command) {
    const navmap::Scan* scan = source_.Peek();
    if (scan == nullptr || (opt_.max_scans > 0 && source_.served() >= opt_.max_scans)) {
      return Finish();
    }
    const long k = source_.served();
    const std::uint32_t time_us = ScannerClockUs(k);
    std::vector<std::uint8_t> bytes;
    if (serial()) {
      bytes = live::EncodeLms2xxMeasurement(*scan, lms2xx_encoding_);
    } else {
      bytes = LayerTelegrams(*scan, command, k, time_us);
    }
    if (opt_.fault_every > 0 && k % opt_.fault_every == opt_.fault_every - 1) {
      Spoil(bytes, faults_++ % 3);
    }
    std::function<void()> after;
    if (odometry_ && scan->T_odom_robot) {
      const navmap::Pose2 pose = *scan->T_odom_robot;
      if (serial()) {
        // The host stamps serial scans when their telegram ends: so does the robot here.
        after = [this, pose] { odometry_->Send(live::FormatOdometryLine({UnixSeconds(), pose})); };
      } else {
        // Sent before the scan (odometry usually leads), in the scanner's clock or, with
        // --clock host, in the robot's: the Unix time of the scan.
        const double stamp_s = opt_.host_clock ? UnixSeconds() : static_cast<double>(time_us) / 1e6;
        odometry_->Send(live::FormatOdometryLine({stamp_s, pose}));
      }
    }
    Send(bytes, std::move(after));
    source_.Advance();
    if (std::string(command) == "sSN") scan_sent_ = true;
  }

  // The telegrams of one scan as --device sends it: one per layer, the layer nearest 0 first
  // with the log's ranges; the others (MRS) 1 ms apart, each range / cos(elevation), as a
  // vertical wall gives them to a tilted beam. A TiM writes 2 mm for a beam without echo.
  std::vector<std::uint8_t> LayerTelegrams(const navmap::Scan& scan, const char* command, long k,
                                           std::uint32_t time_us) const {
    live::LmdEncodeParams ep;
    ep.protocol = cola();
    ep.command = command;
    ep.scan_counter = static_cast<std::uint32_t>(k);
    ep.no_return_value =
        device_ != nullptr && std::string(device_->family).rfind("TiM", 0) == 0 ? 2 : 0;
    std::vector<std::uint8_t> out;
    const std::vector<std::int16_t> layers = Layers();
    navmap::Scan tilted;
    for (std::size_t j = 0; j < layers.size(); ++j) {
      if (j > 0) {
        tilted = scan;
        const double elevation_rad =
            layers[j] * (device_ != nullptr ? device_->layer_step_deg : 0.01) * kPi / 180.0;
        for (double& r : tilted.ranges_m) r /= std::cos(elevation_rad);
      }
      ep.telegram_counter =
          static_cast<std::uint32_t>(k * static_cast<long>(layers.size()) + static_cast<long>(j));
      ep.time_us = time_us + static_cast<std::uint32_t>(j) * 1000U;
      ep.layer_angle = layers[j];
      const std::vector<std::uint8_t> t = live::EncodeLmdScandata(j == 0 ? scan : tilted, ep);
      out.insert(out.end(), t.begin(), t.end());
    }
    return out;
  }

  // The layer angles of --device, raw, in the order sent: MRS1000 as it sends them (0, -2.5,
  // +2.5, -5 degree: its operating instructions), MRS6000 its 24 layers 0.625 degree apart from
  // -2638 (1/200 degree), from the one nearest 0 on; every other device one layer at 0.
  std::vector<std::int16_t> Layers() const {
    if (device_ == nullptr || device_->layers == 1) return {0};
    if (device_->layers == 4) return {0, -250, 250, -500};
    std::vector<std::int16_t> raw;
    for (int i = 0; i < device_->layers; ++i)
      raw.push_back(static_cast<std::int16_t>(-2638 + 125 * i));
    const auto nearest = std::min_element(raw.begin(), raw.end(),
                                          [](auto a, auto b) { return std::abs(a) < std::abs(b); });
    std::rotate(raw.begin(), nearest, raw.end());
    return raw;
  }

  // The measuring mode of --measuring-range-m: 80 m in cm, the others in mm.
  static live::Lms2xxEncodeParams Lms2xxEncodingOf(const Options& opt) {
    live::Lms2xxEncodeParams e;
    live::Lms2xxRangeBitsOf(opt.measuring_range_m, e.range_bits);
    e.unit = opt.measuring_range_m == 80.0 ? live::Lms2xxUnit::kCentimetre
                                           : live::Lms2xxUnit::kMillimetre;
    return e;
  }

  // The client's end of the pseudo-terminal is set to the scanner's current speed.
  [[nodiscard]] bool LineSpeedsMatch() const {
    return pty_ != nullptr && pty_->ClientBaud() == line_baud_;
  }

  // The scanner's time since start-up for scan k [us]: the log's time since its first scan or,
  // with --clock host, real time since the emulator started (or last restarted its clock).
  std::uint32_t ScannerClockUs(long k) {
    if (!opt_.host_clock) {
      WarnOnce();
      return static_cast<std::uint32_t>(std::llround(source_.next_clock_s() * 1e6));
    }
    const auto now = std::chrono::steady_clock::now();
    if (k == 0) clock_zero_ = now - kBootTime;
    if (opt_.clock_restart_after > 0 && k == opt_.clock_restart_after) {
      clock_zero_ = now - kRebootTime;
    }
    return static_cast<std::uint32_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(now - clock_zero_).count());
  }

  // The faults of --fault-every: 0 garbage before the telegram, 1 the first half only, 2 corrupt.
  void Spoil(std::vector<std::uint8_t>& bytes, long kind) const {
    if (kind == 0) {
      const std::string garbage = "garbage!";
      bytes.insert(bytes.begin(), garbage.begin(), garbage.end());
    } else if (kind == 1) {
      bytes.resize(bytes.size() / 2);
    } else if (opt_.protocol == Protocol::kColaA) {
      bytes[bytes.size() * 2 / 3] = 'X';  // inside the DIST1 values: not a number
    } else {
      bytes.back() = static_cast<std::uint8_t>(bytes.back() ^ 0xA5U);  // the checksum
    }
  }

  // The end of the log: once everything is written, close and stop.
  void Finish() {
    finishing_ = true;
    if (!writing_) Close();
  }
  void Close() {
    std::printf("served %ld scans", source_.served());
    if (source_.skipped_empty() > 0) {
      std::printf(" (%ld scans without beams skipped: no telegram carries them)",
                  source_.skipped_empty());
    }
    if (source_.corrupt() > 0) {
      std::printf(" (%ld corrupt records of the log skipped)", source_.corrupt());
    }
    if (source_.untrusted_stamps() > 0) {
      std::printf(
          " (%ld stamps not after the one before or beyond the clock's range: the clock "
          "went on by %.6g s each)",
          source_.untrusted_stamps(), source_.untrusted_step_s());
    }
    std::printf("\n");
    std::fflush(stdout);
    if (odometry_) odometry_->Close();
    if (serial()) {
      // Let the client read what the line still holds before hanging up.
      timer_.expires_after(std::chrono::milliseconds(300));
      timer_.async_wait([this](const ErrorCode&) {
        link_->Close(false);
        io_.stop();
      });
      return;
    }
    if (link_) link_->Close(false);
    io_.stop();
  }

  struct Piece {
    std::vector<std::uint8_t> bytes;  // empty: the --drop-after-bytes reset
    std::function<void()> after;      // run once the piece is written
  };

  // Queues bytes, in --chunk-bytes pieces if asked (serial: pieces of about a millisecond of
  // the line); an empty piece is the --drop-after-bytes reset.
  void Send(const std::vector<std::uint8_t>& bytes, std::function<void()> after = {}) {
    std::size_t chunk =
        opt_.chunk_bytes > 0 ? static_cast<std::size_t>(opt_.chunk_bytes) : bytes.size();
    if (serial() && opt_.chunk_bytes == 0) chunk = std::max<std::size_t>(1, line_baud_ / 10000);
    for (std::size_t i = 0; i < bytes.size();) {
      std::size_t end = std::min(bytes.size(), i + chunk);
      const bool drop = opt_.drop_after_bytes > 0 && !dropped_ &&
                        queued_ + static_cast<long>(end - i) >= opt_.drop_after_bytes;
      if (drop) end = i + static_cast<std::size_t>(opt_.drop_after_bytes - queued_);
      queue_.push_back({std::vector<std::uint8_t>(bytes.begin() + static_cast<long>(i),
                                                  bytes.begin() + static_cast<long>(end)),
                        {}});
      queued_ += static_cast<long>(end - i);
      i = end;
      if (drop) {
        dropped_ = true;
        queue_.push_back({});
        break;
      }
    }
    if (!queue_.empty()) queue_.back().after = std::move(after);
    if (!writing_) WriteNext();
  }

  // The fault: an abortive close (RST) in the middle of the stream.
  void Reset() {
    writing_ = false;
    queue_.clear();
    link_->Close(true);
    link_.reset();
    ++session_;
    timer_.cancel();
    Accept();
  }

  void WriteNext() {
    if (!link_) return;
    if (queue_.empty()) {
      writing_ = false;
      if (finishing_) return Close();
      if (scan_sent_ && streaming_) {
        scan_sent_ = false;
        Schedule(NextDelay());
      }
      return;
    }
    if (queue_.front().bytes.empty()) {
      // The line goes quiet mid-telegram, then resets: by then the client has read what was
      // written, so only the cut telegram is lost, however fast the client reads.
      writing_ = true;
      pace_.expires_after(std::chrono::milliseconds(kResetPauseMs));
      pace_.async_wait([this, session = session_](const ErrorCode& ec) {
        if (!ec && session == session_) Reset();
      });
      return;
    }
    writing_ = true;
    // Sent at another speed than the client's line, bytes arrive as noise.
    if (serial() && !LineSpeedsMatch()) {
      for (std::uint8_t& b : queue_.front().bytes) b = static_cast<std::uint8_t>(~b);
    }
    const auto started = std::chrono::steady_clock::now();
    link_->AsyncWrite(asio::buffer(queue_.front().bytes),
                      [this, session = session_, started](const ErrorCode& ec, std::size_t n) {
                        if (session != session_) return;
                        if (ec) {
                          writing_ = false;
                          return Drop();
                        }
                        if (queue_.front().after) queue_.front().after();
                        queue_.pop_front();
                        if (!serial()) return WriteNext();
                        // The line's speed: 10 bits per byte (8N1).
                        pace_.expires_at(started + std::chrono::microseconds(static_cast<long>(
                                                       1e7 * static_cast<double>(n) / line_baud_)));
                        pace_.async_wait([this, session](const ErrorCode& pec) {
                          if (!pec && session == session_) WriteNext();
                        });
                      });
  }

  // Time to wait before the next scan.
  double NextDelay() const {
    if (opt_.fast) return 0.0;
    if (opt_.rate_hz > 0) return 1.0 / opt_.rate_hz;
    const navmap::Scan* next = source_.Peek();
    if (next == nullptr) return 0.0;
    return std::clamp((source_.next_clock_s() - source_.prev_clock_s()) / opt_.speed, 0.0, 10.0);
  }
  // Said once, when the first scan whose stamp does not run is served.
  void WarnOnce() {
    if (warned_ || source_.untrusted_stamps() == 0) return;
    warned_ = true;
    std::fprintf(stderr,
                 "navmap_scanner_emulator: warning: %s: scan %ld's stamp is not after the one "
                 "before, or 2^32 us or more after it (the log's stamps are zero, repeated, go "
                 "back or jump): the scanner clock goes on by %.6g s for each such scan\n",
                 opt_.log.c_str(), source_.served(), source_.untrusted_step_s());
  }

  asio::io_context& io_;
  const Options& opt_;
  ScanSource& source_;
  tcp::acceptor acceptor_;
  // --clock host: the scanner has been up this long when the first scan goes out, and when
  // the first scan after the restart of --clock-restart-after goes out.
  static constexpr std::chrono::seconds kBootTime{20}, kRebootTime{2};
  std::chrono::steady_clock::time_point clock_zero_;
  static constexpr int kResetPauseMs = 500;  // quiet before the --drop-after-bytes reset
  PtyLink* pty_ = nullptr;                   // lms2xx: the link, as a pseudo-terminal
  unsigned line_baud_ = opt_.baud;  // lms2xx: the scanner's speed now (--baud, then as asked)
  const live::Lms2xxEncodeParams lms2xx_encoding_ = Lms2xxEncodingOf(opt_);   // lms2xx
  const live::SickDevice* const device_ = live::FindSickDevice(opt_.device);  // TCP
  asio::steady_timer timer_, pace_;
  std::unique_ptr<Link> link_;
  std::vector<std::unique_ptr<tcp::socket>> silent_;
  std::unique_ptr<OdometryServer> odometry_;
  std::unique_ptr<live::TelegramParser> parser_;
  std::array<std::uint8_t, 4096> buf_{};
  std::deque<Piece> queue_;
  std::string where_;
  bool warned_ = false;  // of stamps that do not run
  bool streaming_ = false, writing_ = false, scan_sent_ = false, finishing_ = false,
       dropped_ = false;
  long queued_ = 0, faults_ = 0, silenced_ = 0;
  long session_ = 0;  // incremented per client, so handlers of a dropped one do nothing
};

int Serve(const Options& opt) {
  // Where the log's stamps do not run, its scans come 1 s apart on the scanner's clock (the
  // keyframe logs' pace), or at --rate-hz.
  ScanSource source(opt.log, opt.bag, opt.rate_hz > 0 ? 1.0 / opt.rate_hz : 1.0);
  const navmap::Scan* first = source.Peek();
  if (first == nullptr) throw navmap::ParseError(opt.log, 0, "the log has no scans");
  asio::io_context io;
  Server server(io, opt, source);
  std::printf("%s\n", server.where().c_str());
  const navmap::Pose2& m = first->T_robot_sensor;
  // The flags navmap_live takes for this log; a value the log does not give (no maximum range,
  // no stated noise) is left out, so that the line can be passed on as it is.
  const navmap::SensorModel& sensor = first->sensor;
  std::string flags;
  const auto add = [&flags](const char* flag, double value) {
    char text[64];
    std::snprintf(text, sizeof text, "%s %.6g ", flag, value);
    flags += text;
  };
  if (std::isfinite(sensor.max_range_m) && sensor.max_range_m > 0.0) {
    add("--max-range-m", sensor.max_range_m);
  }
  // The noise only when the log states it, and within what navmap_live takes: otherwise it
  // estimates it from the scans as the reader here did (from fewer scans: what it read ahead).
  if (source.sensor_report().range_noise_source == navmap::io::ValueSource::kLog &&
      sensor.range_noise_m >= navmap::kMinRangeNoiseM &&
      sensor.range_noise_m <= navmap::kMaxRangeNoiseM) {
    add("--range-noise-m", sensor.range_noise_m);
  }
  if (std::isfinite(sensor.min_range_m) && sensor.min_range_m >= 0.0) {
    add("--min-range-m", sensor.min_range_m);
  }
  std::printf("sensor: %s--sensor-pose %.9g,%.9g,%.9g (step %.6g deg, %zu beams)\n", flags.c_str(),
              m.x(), m.y(), m.theta(), sensor.angular_resolution_rad * 180.0 / kPi, first->size());
  if (server.odometry() != nullptr) {
    std::printf("odometry on 127.0.0.1:%u\n", static_cast<unsigned>(server.odometry()->port()));
  }
  std::fflush(stdout);
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&io](const ErrorCode&, int) { io.stop(); });
  server.Start();
  io.run();
  if (!opt.pty_link.empty()) unlink(opt.pty_link.c_str());
  return navmap_apps::kExitOk;
}

int Run(int argc, char** argv) { return Serve(ParseArgs(argc, argv)); }

}  // namespace
}  // namespace navmap_scanner_emulator

int main(int argc, char** argv) {
  return navmap_apps::Main("navmap_scanner_emulator", argc, argv, navmap_scanner_emulator::Run);
}
