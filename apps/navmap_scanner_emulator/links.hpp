#pragma once
// The emulator's plumbing: the log's scans, read one ahead; the byte stream to a client (a TCP
// socket or the master side of a pseudo-terminal); the odometry line server.

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <boost/asio.hpp>
#include <cmath>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"

namespace navmap_scanner_emulator {

namespace asio = boost::asio;
using asio::ip::tcp;
using ErrorCode = boost::system::error_code;

// The scans of the log, read one ahead so the sensor model is known before a client comes.
// Scans without beams, which no telegram can carry, are skipped and counted (the CARMEN reader
// already counts a `FLASER 0` line as corrupt).
//
// The scanner's clock of each scan: the log's time since its first scan. A real scanner's clock
// always runs, but many logs' stamps do not (all zero, repeated, going back, not finite, or
// jumping further than the clock can count): where a stamp is not after the one before, or more
// than 2^32 us after it, the clock goes on by `untrusted_step_s` instead, and the scan is
// counted, so that the client sees a running clock and can pair the odometry.
class ScanSource {
 public:
  ScanSource(const std::string& path, const navmap::io::BagOptions& bag, double untrusted_step_s)
      : reader_(navmap::io::OpenLog(path, Options(bag))), untrusted_step_s_(untrusted_step_s) {
    ReadNext();
  }
  static navmap::io::ReaderOptions Options(const navmap::io::BagOptions& bag) {
    navmap::io::ReaderOptions options;
    options.bag = bag;
    return options;
  }
  [[nodiscard]] const navmap::Scan* Peek() const { return have_next_ ? &next_ : nullptr; }
  void Advance() {
    prev_clock_s_ = next_clock_s_;
    ReadNext();
    ++served_;
  }
  [[nodiscard]] long skipped_empty() const { return skipped_empty_; }
  /// Records of the log its reader counted as corrupt and skipped (e.g. a `FLASER 0` line).
  [[nodiscard]] long corrupt() const { return reader_->diagnostics().corrupt; }
  /// The scanner's clock of the next scan (Peek) and of the one before it [s since the first].
  [[nodiscard]] double next_clock_s() const { return next_clock_s_; }
  [[nodiscard]] double prev_clock_s() const { return prev_clock_s_; }
  /// Scans read so far whose stamp was not after the one before (the clock went on by the step).
  [[nodiscard]] long untrusted_stamps() const { return untrusted_stamps_; }
  [[nodiscard]] double untrusted_step_s() const { return untrusted_step_s_; }
  [[nodiscard]] long served() const { return served_; }
  /// The sensor model the reader used so far, and where each value came from.
  [[nodiscard]] const navmap::io::SensorReport& sensor_report() const {
    return reader_->sensor_report();
  }

 private:
  void ReadNext() {
    while ((have_next_ = reader_->Next(next_)) && next_.size() == 0) ++skipped_empty_;
    if (!have_next_) return;
    const double stamp = next_.stamp_s;
    if (read_ > 0) {
      // A step the scanner's 32-bit microsecond clock cannot carry (2^32 us, 71.6 min) is no
      // scanner's either (e.g. a stamp that jumps to 4294967295).
      const double step = stamp - last_stamp_s_;
      // Nor does a step below the telegram's 1 us tick: the stamp would repeat.
      const bool runs = std::isfinite(step) && step >= 1e-6 && step < kClockWrapS;
      next_clock_s_ += runs ? step : untrusted_step_s_;
      untrusted_stamps_ += runs ? 0 : 1;
    }
    // A stamp that is not finite is no reference for the next one: the last finite one stays.
    if (std::isfinite(stamp)) last_stamp_s_ = stamp;
    ++read_;
  }

  static constexpr double kClockWrapS = 4294.967296;  // 2^32 us
  std::unique_ptr<navmap::io::LogReader> reader_;
  double untrusted_step_s_;
  long skipped_empty_ = 0;
  navmap::Scan next_;
  bool have_next_ = false;
  long read_ = 0, untrusted_stamps_ = 0, served_ = 0;
  double last_stamp_s_ = 0.0, next_clock_s_ = 0.0, prev_clock_s_ = 0.0;
};

using Handler = std::function<void(const ErrorCode&, std::size_t)>;

// One byte stream to a client: a TCP socket or the master side of a pseudo-terminal.
class Link {
 public:
  virtual ~Link() = default;
  virtual void AsyncRead(asio::mutable_buffer buffer, Handler handler) = 0;
  virtual void AsyncWrite(asio::const_buffer buffer, Handler handler) = 0;
  /// `abortive`: a TCP reset (RST) instead of a clean close.
  virtual void Close(bool abortive) = 0;
};

class TcpLink final : public Link {
 public:
  explicit TcpLink(tcp::socket socket) : socket_(std::move(socket)) {}
  void AsyncRead(asio::mutable_buffer b, Handler h) override { socket_.async_read_some(b, h); }
  void AsyncWrite(asio::const_buffer b, Handler h) override { asio::async_write(socket_, b, h); }
  void Close(bool abortive) override {
    ErrorCode ignored;
    if (abortive) {
      socket_.set_option(asio::socket_base::linger(true, 0), ignored);
    } else {
      socket_.shutdown(tcp::socket::shutdown_both, ignored);
    }
    socket_.close(ignored);
  }

 private:
  tcp::socket socket_;
};

// The master side of a pseudo-terminal; the emulator also holds the slave open, so the master
// stays readable while no client has the port open, and closing it hangs the client up.
class PtyLink final : public Link {
 public:
  explicit PtyLink(asio::io_context& io) : master_(io) {
    const int fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (fd < 0 || grantpt(fd) != 0 || unlockpt(fd) != 0) {
      throw navmap::Error("cannot create a pseudo-terminal");
    }
    slave_path_ = ptsname(fd);
    slave_fd_ = open(slave_path_.c_str(), O_RDWR | O_NOCTTY);
    if (slave_fd_ < 0) throw navmap::Error("cannot open " + slave_path_);
    master_.assign(fd);
  }
  ~PtyLink() override {
    if (slave_fd_ >= 0) close(slave_fd_);
  }
  [[nodiscard]] const std::string& slave_path() const { return slave_path_; }
  /// The speed the client set on its end of the line [baud] (a pseudo-terminal carries the
  /// setting, not the pace); 0 if unknown.
  [[nodiscard]] unsigned ClientBaud() const {
    termios t{};
    if (slave_fd_ < 0 || tcgetattr(slave_fd_, &t) != 0) return 0;
    const speed_t speed = cfgetospeed(&t);
    constexpr std::pair<speed_t, unsigned> kSpeeds[] = {
        {B1200, 1200},     {B2400, 2400},     {B4800, 4800},     {B9600, 9600},
        {B19200, 19200},   {B38400, 38400},   {B57600, 57600},   {B115200, 115200},
        {B230400, 230400}, {B460800, 460800}, {B500000, 500000}, {B1000000, 1000000}};
    for (const auto& [code, baud] : kSpeeds) {
      if (code == speed) return baud;
    }
    return 0;
  }
  void AsyncRead(asio::mutable_buffer b, Handler h) override { master_.async_read_some(b, h); }
  void AsyncWrite(asio::const_buffer b, Handler h) override { asio::async_write(master_, b, h); }
  void Close(bool) override {
    ErrorCode ignored;
    master_.close(ignored);
    if (slave_fd_ >= 0) close(slave_fd_);
    slave_fd_ = -1;
  }

 private:
  asio::posix::stream_descriptor master_;
  std::string slave_path_;
  int slave_fd_ = -1;
};

// `--odometry-port`: one client at a time, lines queued and written in order.
class OdometryServer {
 public:
  OdometryServer(asio::io_context& io, int port)
      : acceptor_(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"),
                                    static_cast<unsigned short>(port))) {}
  [[nodiscard]] unsigned short port() const { return acceptor_.local_endpoint().port(); }
  [[nodiscard]] bool connected() const { return socket_ != nullptr; }
  void Start() { Accept(); }
  void Send(std::string line) {
    if (!socket_) return;
    queue_.push_back(std::move(line));
    if (queue_.size() == 1) WriteNext();
  }
  void Close() {
    if (!socket_) return;
    ErrorCode ignored;
    socket_->shutdown(tcp::socket::shutdown_both, ignored);
    socket_->close(ignored);
    socket_.reset();
  }

 private:
  void Accept() {
    acceptor_.async_accept([this](const ErrorCode& ec, tcp::socket s) {
      if (ec) return;
      socket_ = std::make_unique<tcp::socket>(std::move(s));
      queue_.clear();
    });
  }
  void WriteNext() {
    asio::async_write(*socket_, asio::buffer(queue_.front()),
                      [this](const ErrorCode& ec, std::size_t) {
                        if (ec) {  // the client left: wait for the next one
                          socket_.reset();
                          queue_.clear();
                          return Accept();
                        }
                        queue_.pop_front();
                        if (!queue_.empty()) WriteNext();
                      });
  }

  tcp::acceptor acceptor_;
  std::unique_ptr<tcp::socket> socket_;
  std::deque<std::string> queue_;
};

}  // namespace navmap_scanner_emulator
