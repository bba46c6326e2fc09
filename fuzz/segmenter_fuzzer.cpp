/// @file
/// The three segmenters on arbitrary scans: any range (NaN, inf, negative, 1e308), any beam
/// spacing and any noise figure the sensor model accepts must give a result, never a crash or
/// a hang. Input: 2 bytes of settings, then 8-byte little-endian doubles (the ranges).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"
#include "navmap/segmentation/segmenter.hpp"

using navmap::kPi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t settings = data[0];
  const std::uint8_t spacing = data[1];
  std::vector<double> ranges_m((size - 2) / sizeof(double));
  if (ranges_m.size() > navmap::limits::kMaxBeamsPerScan) return 0;
  if (!ranges_m.empty()) std::memcpy(ranges_m.data(), data + 2, ranges_m.size() * sizeof(double));

  navmap::SensorModel sensor;
  sensor.max_range_m = (settings & 0x08) != 0 ? 81.9 : 30.0;
  sensor.range_noise_m = 0.001 * double(settings >> 4);  // 0 (unknown) to 15 mm
  const double increment_rad = (1.0 + double(spacing)) * kPi / 180.0 / 8.0;
  const double start_rad = -0.5 * increment_rad * double(ranges_m.size());
  const navmap::Scan scan =
      navmap::Scan::FromUniform(start_rad, increment_rad, std::move(ranges_m), sensor);

  navmap::SegmenterParams params;
  params.algorithm = static_cast<navmap::Algorithm>(settings % 3);
  navmap::Segmenter segmenter(params);
  const navmap::SegmentationResult result = segmenter.Run(scan);
  for (const auto& segment : result.segments) {
    const bool in_scan = segment.first_beam >= 0 && segment.last_beam >= segment.first_beam &&
                         static_cast<std::size_t>(segment.last_beam) < scan.size();
    if (!in_scan || !segment.start.allFinite() || !segment.end.allFinite()) __builtin_trap();
  }
  return 0;
}
