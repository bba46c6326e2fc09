// The range noise of a log's scanner, range band by range band: the neighbour-prediction
// residuals of navmap/scan/range_noise.hpp over every scan, grouped by range band
// (RangeNoiseBand), each band's trimmed σ, and what the readers infer (σ and its growth with
// range, as the summaries of navmap_replay and navmap_segment print them).
//
//   noise_profile LOG [LOG...]

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "navmap/scan/range_noise.hpp"

int main(int argc, char** argv) {
  using navmap::kRangeNoiseBands;
  if (argc < 2) {
    std::fprintf(stderr, "usage: noise_profile LOG [LOG...]\n");
    return 2;
  }
  std::printf("| log | scans | sigma [mm] | growth [mm/m] |");
  for (int b = 0; b < kRangeNoiseBands; ++b) {
    const double lo = b == 0 ? 0.0 : 1 << b, hi = 1 << (b + 1);
    if (b + 1 < kRangeNoiseBands) {
      std::printf(" %g-%g m: sigma [mm] (triples) |", lo, hi);
    } else {
      std::printf(" >= %g m |", lo);
    }
  }
  std::printf("\n|---|---|---|---|");
  for (int b = 0; b < kRangeNoiseBands; ++b) std::printf("---|");
  std::printf("\n");
  int status = 0;
  for (int i = 1; i < argc; ++i) {
    try {
      auto reader = navmap::io::OpenLog(argv[i]);
      std::vector<double> band[kRangeNoiseBands], residuals, ranges;
      navmap::Scan scan;
      long scans = 0;
      while (reader->Next(scan)) {
        ++scans;
        residuals.clear();
        ranges.clear();
        navmap::RangeNoiseResiduals(scan, residuals, &ranges);
        for (std::size_t k = 0; k < residuals.size(); ++k) {
          band[navmap::RangeNoiseBand(ranges[k])].push_back(residuals[k]);
        }
      }
      const navmap::io::SensorReport& s = reader->sensor_report();
      std::printf("| %s | %ld | %.1f (%s) | ", argv[i], scans, 1000.0 * s.range_noise_m,
                  navmap::io::ToString(s.range_noise_source));
      if (s.range_noise_per_m >= 0.0) {
        std::printf("%.2f (%s) |", 1000.0 * s.range_noise_per_m,
                    navmap::io::ToString(s.range_noise_per_m_source));
      } else {
        std::printf("not known |");
      }
      for (std::vector<double>& e : band) {
        const std::size_t n = e.size();
        if (n < 20) {
          std::printf(" – (%zu) |", n);
        } else {
          std::printf(" %.1f (%zu) |", 1000.0 * navmap::detail::TrimmedSigma(e), n);
        }
      }
      std::printf("\n");
      std::fflush(stdout);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "noise_profile: %s\n", e.what());
      status = 1;
    }
  }
  return status;
}
