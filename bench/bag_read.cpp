// How fast a bag is read: every scan of a log through OpenLog (container, decompression,
// message decoding, odometry interpolation, sensor-model resolution), timed; the rate against
// the log's own duration.
//
//   bag_read LOG [LOG...]

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "navmap/io/log_reader.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bag_read LOG [LOG...]\n");
    return 2;
  }
  std::printf("| log | scans | beams | log duration [s] | read time [s] | scans/s | x real time |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (int i = 1; i < argc; ++i) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      auto reader = navmap::io::OpenLog(argv[i]);
      navmap::Scan scan;
      long scans = 0, beams = 0;
      double first = 0.0, last = 0.0;
      while (reader->Next(scan)) {
        if (scans == 0) first = scan.stamp_s;
        last = scan.stamp_s;
        beams += static_cast<long>(scan.size());
        ++scans;
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double duration = last - first;
      std::printf("| %s | %ld | %ld | %.1f | %.2f | %.0f | %.0f |\n", argv[i], scans, beams, duration, s,
                  static_cast<double>(scans) / s, duration / s);
      std::fflush(stdout);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bag_read: %s\n", e.what());
      return 1;
    }
  }
  return 0;
}
