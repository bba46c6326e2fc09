// The Asio stream client on real TCP sockets and a real pseudo-terminal: endpoints, idle
// timeouts and reconnects, backoff, serial ports, hang-ups and the serial speed switch.
#include "navmap/live/stream_client.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

namespace navmap::live {
namespace {

TEST(StreamEndpoint, ParsesTcpAndSerialAndNamesBadInput) {
  const auto t = StreamEndpoint::Parse("tcp://localhost:2112", "--sick");
  EXPECT_EQ(t.host, "localhost");
  EXPECT_EQ(t.port, "2112");
  EXPECT_EQ(StreamEndpoint::Parse("tcp://scanner", "--sick").port, "2111");
  const auto s = StreamEndpoint::Parse("/dev/ttyUSB0:500000", "--serial");
  EXPECT_EQ(s.kind, StreamEndpoint::Kind::kSerial);
  EXPECT_EQ(s.device, "/dev/ttyUSB0");
  EXPECT_EQ(s.baud, 500000u);
  for (const char* bad : {"tcp://:2111", "tcp://host:port", "ttyUSB0:38400", "/dev/ttyS0:fast"}) {
    try {
      StreamEndpoint::Parse(bad, "--serial");
      ADD_FAILURE() << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("--serial: ", 0), 0u) << e.what();
    }
  }
}

namespace asio = boost::asio;

// A silent peer (accepts, never writes) is an idle timeout and a reconnect; the second
// connection gets its bytes; the start command reaches the peer on every connection.
TEST(StreamClient, SilentPeerTimesOutAndTheClientReconnects) {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
  StreamClientParams p;
  p.endpoint = StreamEndpoint::Parse(
      "tcp://127.0.0.1:" + std::to_string(acceptor.local_endpoint().port()), "test");
  p.start_command = {'g', 'o'};
  p.idle_timeout_s = 0.2;
  p.initial_backoff_s = 0.05;
  std::string received;
  int resets = 0;
  StreamClient client(io, p,
                      {[&](const std::uint8_t* d, std::size_t n) {
                         received.append(reinterpret_cast<const char*>(d), n);
                         if (received == "hello") io.stop();
                       },
                       [&] { ++resets; },
                       {}});
  asio::ip::tcp::socket first(io), second(io);
  std::array<char, 2> command1{}, command2{};
  acceptor.async_accept(first, [&](const boost::system::error_code& ec) {
    ASSERT_FALSE(ec);
    asio::async_read(first, asio::buffer(command1),
                     [](const boost::system::error_code&, std::size_t) {});
    acceptor.async_accept(second, [&](const boost::system::error_code& ec2) {
      ASSERT_FALSE(ec2);
      asio::read(second, asio::buffer(command2));
      asio::write(second, asio::buffer(std::string("hello")));
    });
  });
  client.Start();
  asio::steady_timer guard(io, std::chrono::seconds(10));
  guard.async_wait([&](const boost::system::error_code& ec) {
    if (!ec) io.stop();
  });
  io.run();
  EXPECT_EQ(received, "hello");
  EXPECT_EQ(std::string(command1.data(), 2), "go");
  EXPECT_EQ(std::string(command2.data(), 2), "go");
  EXPECT_EQ(client.stats().idle_timeouts, 1);
  EXPECT_EQ(client.stats().connects, 2);
  EXPECT_EQ(resets, 1);
}

TEST(StreamClient, RefusedConnectionsAreRetriedWithBackoff) {
  asio::io_context io;
  unsigned short port = 0;
  {
    asio::ip::tcp::acceptor probe(io, {asio::ip::make_address("127.0.0.1"), 0});
    port = probe.local_endpoint().port();
  }  // closed: connects are refused
  StreamClientParams p;
  p.endpoint = StreamEndpoint::Parse("tcp://127.0.0.1:" + std::to_string(port), "test");
  p.initial_backoff_s = 0.02;
  p.max_backoff_s = 0.04;
  StreamClient client(io, p, {});
  client.Start();
  asio::steady_timer stop(io, std::chrono::milliseconds(300));
  stop.async_wait([&](const boost::system::error_code&) { client.Stop(); });
  io.run();
  EXPECT_GE(client.stats().failures, 3);
  EXPECT_EQ(client.stats().connects, 0);
  EXPECT_NE(client.stats().last_error.find("connect tcp://127.0.0.1:"), std::string::npos)
      << client.stats().last_error;
}

// A pseudo-terminal stands in for the serial line: the client opens the slave as a serial port
// (baud rate, 8N1), the test writes on the master; closing the master is a hang-up, which ends
// the client with stop_on_eof.
TEST(StreamClient, ReadsASerialPortAndEndsOnHangUp) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave = ptsname(master);
  asio::io_context io;
  StreamClientParams p;
  p.endpoint = StreamEndpoint::Parse(slave + ":500000", "test");
  p.stop_on_eof = true;
  p.start_command = {0x02, 0x00};
  std::string received;
  bool ended = false;
  StreamClient client(io, p,
                      {[&](const std::uint8_t* d, std::size_t n) {
                         received.append(reinterpret_cast<const char*>(d), n);
                       },
                       {},
                       [&] {
                         ended = true;
                         io.stop();
                       }});
  client.Start();
  ASSERT_EQ(client.stats().connects, 1) << client.stats().last_error;
  std::thread writer([master] {
    char command[2];
    std::size_t got = 0;
    while (got < 2) {
      const ssize_t n = read(master, command + got, 2 - got);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    const std::string data = got == 2 && command[0] == 0x02 ? "serial bytes" : "no command";
    EXPECT_EQ(write(master, data.data(), data.size()), static_cast<ssize_t>(data.size()));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    close(master);
  });
  asio::steady_timer guard(io, std::chrono::seconds(10));
  guard.async_wait([&](const boost::system::error_code& ec) {
    if (!ec) io.stop();
  });
  io.run_for(std::chrono::seconds(10));
  writer.join();
  EXPECT_EQ(received, "serial bytes");
  EXPECT_TRUE(ended);
  EXPECT_TRUE(client.stats().ended);
  EXPECT_EQ(client.stats().lost, 0);  // the end asked for (stop_on_eof) is no loss
  EXPECT_TRUE(client.stats().last_error.empty()) << client.stats().last_error;
}

// A pseudo-terminal's master, as the scanner's end of a serial line.
struct PtyPeer {
  int master = posix_openpt(O_RDWR | O_NOCTTY);
  std::string slave;
  PtyPeer() {
    if (master >= 0 && grantpt(master) == 0 && unlockpt(master) == 0) slave = ptsname(master);
  }
  // Reads exactly n bytes within 10 s (empty on failure or time-out).
  [[nodiscard]] std::string Read(std::size_t n) const {
    std::string got(n, '\0');
    for (std::size_t k = 0; k < n;) {
      pollfd p{master, POLLIN, 0};
      if (poll(&p, 1, 10000) != 1) return {};
      const ssize_t r = read(master, got.data() + k, n - k);
      if (r <= 0) return {};
      k += static_cast<std::size_t>(r);
    }
    return got;
  }
  // The speed the client set on the line.
  [[nodiscard]] speed_t Speed() const {
    termios t{};
    return tcgetattr(master, &t) == 0 ? cfgetospeed(&t) : B0;
  }
};

// The client opens at 9600 baud, writes the switch command, waits for the complete answer (or
// none), takes the endpoint's 500000 baud and only then writes the start command. The answer
// comes in two parts 300 ms apart, as a slow scanner's ACK and reply might: a quiet line is not
// taken for its end.
void ExpectSpeedSwitch(bool answered) {
  SCOPED_TRACE(answered ? "answered" : "unanswered");
  PtyPeer peer;
  ASSERT_FALSE(peer.slave.empty());
  asio::io_context io;
  StreamClientParams p;
  p.endpoint = StreamEndpoint::Parse(peer.slave + ":500000", "test");
  p.stop_on_eof = true;
  p.open_baud = 9600;
  p.switch_command = {'S', '1'};
  p.switch_answer = [](const std::vector<std::uint8_t>& a) {
    return std::string(a.begin(), a.end()).find("okay") != std::string::npos;
  };
  // Long enough for a loaded machine; the answered case ends well before it.
  p.switch_timeout_s = answered ? 8.0 : 1.0;
  p.start_command = {'G', 'O'};
  std::string received;
  StreamClient client(io, p,
                      {[&](const std::uint8_t* d, std::size_t n) {
                         received.append(reinterpret_cast<const char*>(d), n);
                       },
                       {},
                       [&] { io.stop(); }});
  const auto start = std::chrono::steady_clock::now();
  client.Start();
  std::thread scanner([&peer, answered] {
    EXPECT_EQ(peer.Read(2), "S1");
    EXPECT_EQ(peer.Speed(), B9600);
    if (answered) {
      EXPECT_EQ(write(peer.master, "ok", 2), 2);  // not for the sink
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      EXPECT_EQ(write(peer.master, "ay", 2), 2);
    }
    EXPECT_EQ(peer.Read(2), "GO");
    EXPECT_EQ(peer.Speed(), B500000);
    EXPECT_EQ(write(peer.master, "scans", 5), 5);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    close(peer.master);
  });
  io.run_for(std::chrono::seconds(20));
  scanner.join();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(received, "scans");
  EXPECT_EQ(client.stats().speed_switches, 1);
  EXPECT_EQ(client.stats().switches_unanswered, answered ? 0 : 1);
  EXPECT_EQ(client.stats().switch_bytes, answered ? 4 : 0);
  if (answered) {
    EXPECT_LT(elapsed_s, 6.0);  // ended by the answer, not the timeout
  }
}

TEST(StreamClient, SwitchesTheSerialSpeedOnceTheAnswerIsComplete) { ExpectSpeedSwitch(true); }
TEST(StreamClient, SwitchesTheSerialSpeedWhenNothingAnswers) { ExpectSpeedSwitch(false); }

}  // namespace
}  // namespace navmap::live
