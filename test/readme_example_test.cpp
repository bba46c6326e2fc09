#include <cstdio>

#include <navmap/io/log_reader.hpp>
#include <navmap/segmentation/segmenter.hpp>

int main() {
  // Stream a log (CARMEN or MRPT rawlog, detected from the content) ...
  auto reader = navmap::io::OpenLog(NAVMAP_DATA_DIR "/sena_telecom_one_loop.rawlog");

  // ... and segment every scan with IEPF (split-and-merge), the default.
  navmap::SegmenterParams params;
  params.algorithm = navmap::Algorithm::kIepf;
  params.iepf.distance.base_m = 0.03;  // T(r) = max(0.03 m + 0.005 r, 3 sigma)
  navmap::Segmenter segmenter(params);  // throws navmap::InvalidArgument on bad params

  navmap::Scan scan;
  navmap::SegmentationResult result;  // reused: no allocation per scan
  long scans = 0, segments = 0;
  while (reader->Next(scan)) {
    segmenter.Run(scan, result);
    for (const navmap::Segment& s : result.segments) {
      // Sensor frame, metres; line a x + b y + c = 0 with a^2 + b^2 = 1.
      (void)s.line.SignedDistance(s.midpoint());
    }
    segments += static_cast<long>(result.segments.size());
    ++scans;
  }
  std::printf("%ld scans, %.1f segments per scan, %ld corrupt records skipped\n", scans,
              static_cast<double>(segments) / static_cast<double>(scans),
              reader->diagnostics().corrupt);
  return scans == 225 && segments > 225 ? 0 : 1;
}
