// A program outside the navmap tree, built against the installed package.
#include <cstdio>

#include <navmap/io/log_reader.hpp>
#include <navmap/segmentation/segmenter.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  auto reader = navmap::io::OpenLog(argv[1]);
  navmap::Segmenter segmenter;
  navmap::Scan scan;
  long scans = 0, segments = 0;
  while (reader->Next(scan)) {
    segments += static_cast<long>(segmenter.Run(scan).segments.size());
    ++scans;
  }
  std::printf("%ld scans, %ld segments\n", scans, segments);
  return scans > 0 && segments > scans ? 0 : 1;
}
