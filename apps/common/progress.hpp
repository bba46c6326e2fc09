#pragma once
// A progress bar on stderr for long logs, redrawn at most ten times a second.

#include <chrono>
#include <cstdio>

namespace navmap_apps {

class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), start_(Clock::now()), last_(start_) {}

  void Update(double fraction, long scans) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    Draw(fraction, scans, now);
  }
  void Finish(long scans) {
    if (!enabled_) return;
    Draw(1.0, scans, Clock::now());
    std::fputc('\n', stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  void Draw(double fraction, long scans, Clock::time_point now) const {
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0 ? static_cast<double>(scans) / s : 0.0;
    if (fraction < 0) {
      std::fprintf(stderr, "\r%ld scans, %.0f scans/s", scans, rate);
    } else {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(fraction * kWidth + 0.5);
      char bar[kWidth + 1];
      for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
      bar[kWidth] = '\0';
      std::fprintf(stderr, "\r[%s] %3.0f%%  %ld scans, %.0f scans/s", bar, 100.0 * fraction, scans,
                   rate);
    }
    std::fflush(stderr);
  }

  bool enabled_;
  Clock::time_point start_, last_;
};

}  // namespace navmap_apps
