/// @file
/// The three segmenters on arbitrary scans: any range (NaN, inf, negative, 1e308), any beam
/// spacing and any noise figure the sensor model accepts must give a result, never a crash or
/// a hang, and SEF and LT streamed beam by beam too (segments in the scan, in order, finite, each
/// returned once complete). Input: 2 bytes of settings, then 8-byte little-endian doubles (the
/// ranges).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"
#include "navmap/segmentation/lt.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "navmap/segmentation/sef.hpp"

using navmap::kPi;

namespace {

// Every segment lies in the scan, after the one before, with finite ends.
void CheckSegments(const std::vector<navmap::Segment>& segments, const navmap::Scan& scan) {
  int last = -1;
  for (const navmap::Segment& segment : segments) {
    const bool in_scan = segment.first_beam > last && segment.last_beam >= segment.first_beam &&
                         static_cast<std::size_t>(segment.last_beam) < scan.size();
    if (!in_scan || !segment.start.allFinite() || !segment.end.allFinite()) __builtin_trap();
    last = segment.last_beam;
  }
}

// The segments of `scan` streamed through `seg`, beam by beam.
template <class Successive>
std::vector<navmap::Segment> Stream(Successive& seg, const navmap::Scan& scan) {
  std::vector<navmap::Segment> streamed;
  seg.Begin(scan.sensor);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (auto s = seg.Push(scan.ranges_m[i], scan.angles_rad[i])) {
      if (s->last_beam >= static_cast<int>(i)) __builtin_trap();  // not completed yet
      streamed.push_back(*s);
    }
  }
  while (auto s = seg.End()) streamed.push_back(*s);
  return streamed;
}

}  // namespace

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
  CheckSegments(result.segments, scan);
  if (params.algorithm == navmap::Algorithm::kLt) {
    navmap::LtSegmenter lt(params.lt);
    CheckSegments(Stream(lt, scan), scan);
  } else if (params.algorithm == navmap::Algorithm::kSef) {
    navmap::SefSegmenter sef(params.sef);
    CheckSegments(Stream(sef, scan), scan);
  }
  return 0;
}
