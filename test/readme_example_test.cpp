#include <cstdio>
#include <vector>

#include <navmap/io/log_reader.hpp>
#include <navmap/map/map_io.hpp>
#include <navmap/matching/incremental_mapper.hpp>
#include <navmap/matching/loop_closure.hpp>

int main() {
  // Stream a log (CARMEN or MRPT rawlog, detected from the content).
  auto reader = navmap::io::OpenLog(NAVMAP_DATA_DIR "/sena_telecom_one_loop.rawlog");

  // Segment every scan (IEPF), correlate it with the map (segment-point, Ceres, odometry
  // prior) and merge it in. Every parameter has a default; bad ones throw InvalidArgument.
  navmap::MapperParams params;
  params.segmenter.algorithm = navmap::Algorithm::kIepf;
  params.correlator.matcher = navmap::Matcher::kSegmentPoint;
  navmap::IncrementalMapper mapper(params);
  navmap::LoopCloser closer(params);  // optional: loop closure once the log is done

  navmap::Scan scan;
  long scans = 0, matched = 0;
  while (reader->Next(scan)) {
    const navmap::StepResult step = mapper.Process(scan);
    // step.T_map_robot: the corrected pose; step.match: status, covariance, inliers.
    if (step.match.usable()) ++matched;
    closer.Add(scan, step, &mapper.segments());  // the segments the mapper used
    ++scans;
  }

  // Query the map: segments near a point, ray casts, free / occupied / unknown.
  const navmap::NavMap& map = mapper.map();
  const auto hit = map.RayCast({0.0, 0.0}, {1.0, 0.0}, 30.0);
  std::printf("%ld scans, %ld matched, %zu map segments, first wall ahead at %.2f m, %s\n", scans,
              matched, map.segments().size(), hit ? hit->range_m : -1.0,
              map.Classify({0.5, 0.0}) == navmap::Occupancy::kFree ? "free" : "not free");
  navmap::SaveMap(map, "/tmp/navmap_readme_map.json");

  // Where the robot came back: the poses corrected by the loops found, and the map at them
  // (what navmap_replay writes by default).
  navmap::LoopClosureStats loops;
  const std::vector<navmap::Pose2> corrected = closer.Close(&loops);
  navmap::SaveMap(closer.RebuildMap(corrected), "/tmp/navmap_readme_closed_map.json");
  std::printf("%ld loops closed\n", loops.loops);
  return scans == 225 && matched > 200 && hit && loops.loops > 0 ? 0 : 1;
}
