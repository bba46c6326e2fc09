// navmap_python_segment_dump LOG ALGORITHM: the segments of every scan of LOG (read as OpenLog
// reads it, default options), segmented by a default Segmenter of ALGORITHM (sef, lt, iepf), as
// JSON lines at full precision: {"index": i, "segments": [[x0, y0, x1, y1, points], ...]}.
// test_segment.py compares the Python bindings' segments with these.

#include <cstdio>
#include <exception>

#include "navmap/io/log_reader.hpp"
#include "navmap/segmentation/segmenter.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: navmap_python_segment_dump LOG sef|lt|iepf\n");
    return 2;
  }
  try {
    navmap::SegmenterParams params;
    const auto algorithm = navmap::ParseAlgorithm(argv[2]);
    if (!algorithm) throw navmap::Error(std::string("unknown algorithm ") + argv[2]);
    params.algorithm = *algorithm;
    navmap::Segmenter segmenter(params);
    auto reader = navmap::io::OpenLog(argv[1]);
    navmap::Scan scan;
    navmap::SegmentationResult result;
    long index = 0;
    while (reader->Next(scan)) {
      segmenter.Run(scan, result);
      std::printf("{\"index\": %ld, \"segments\": [", index++);
      for (std::size_t i = 0; i < result.segments.size(); ++i) {
        const navmap::Segment& s = result.segments[i];
        std::printf("%s[%.17g, %.17g, %.17g, %.17g, %d]", i ? ", " : "", s.start.x(), s.start.y(),
                    s.end.x(), s.end.y(), s.num_points);
      }
      std::printf("]}\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "navmap_python_segment_dump: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
