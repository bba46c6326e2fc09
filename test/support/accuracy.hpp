#pragma once
// Precision and recall of line extractors against simulated ground truth (Nguyen et al. 2005
// metric, navmap/sim/line_metrics.hpp), over named presets: a simulated sensor and the worlds
// it scans. The scans reach the extractors as a log would hand them over: the log does not
// state the range noise (SensorModel::range_noise_m = 0), nor, for the outdoor preset whose
// scanner writes a no-echo code, the maximum range (+infinity), unless the preset says the
// code is known. The scans then go through the readers' sensor-model resolution, as a log
// streaming through io::OpenLog would: the no-return code is found in the data and the range
// noise estimated (navmap::RangeNoiseEstimator).

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "navmap/geometry/line_fit.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/scan/range_noise.hpp"
#include "navmap/segmentation/segment.hpp"
#include "navmap/sim/line_metrics.hpp"
#include "navmap/sim/simulator.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::test {

/// Which worlds a preset scans.
enum class Scene {
  kIndoor,   ///< AccuracyWorlds(): the three ready-made worlds and seeded random rooms
  kOutdoor,  ///< OutdoorWorlds(): seeded sparse outdoor scenes (sim::OutdoorWorld)
};

/// One named preset: the simulated scanner, the scene, and what the log states.
struct AccuracyPreset {
  std::string name;             ///< e.g. "sick_2cm"
  sim::SimSensorParams sensor;  ///< noise, dropouts and mixed pixels included
  Scene scene = Scene::kIndoor;
  /// For sensor.no_echo == kCode: whether the log states the code (max_range_m = the code, so
  /// the code is a no-return) or not (max_range_m = +infinity, the code reaches the extractor
  /// as a reading unless something detects it). Other presets keep the simulator's max range.
  bool code_stated = false;

  /// The true range noise [m] (one sigma at every range in these presets).
  [[nodiscard]] double true_sigma_m() const { return sensor.range_noise_m; }
  [[nodiscard]] bool has_dropouts() const {
    return sensor.dropout_probability > 0.0 || sensor.mixed_pixel_probability > 0.0;
  }
};

/// A SICK PLS / LMS2xx-like indoor scanner (361 beams over 180 deg, 50 m) with range noise
/// `sigma_m` at every range; no echo reads max range.
inline sim::SimSensorParams SickLike(double sigma_m) {
  sim::SimSensorParams p = sim::SickPls();
  p.name = "SICK-like";
  p.range_noise_m = p.far_range_noise_m = sigma_m;
  return p;
}

/// A Hokuyo UTM-30LX-like scanner (1081 beams over 270 deg, 30 m) with range noise `sigma_m` at
/// every range (the real one has 3 cm beyond 10 m: one sigma keeps the estimate comparable
/// with the truth); no echo reads 0.
inline sim::SimSensorParams HokuyoLike(double sigma_m) {
  sim::SimSensorParams p = sim::HokuyoUtm30lx();
  p.name = "Hokuyo-like";
  p.range_noise_m = p.far_range_noise_m = sigma_m;
  return p;
}

/// A SICK LMS291-like outdoor scanner: 361 beams over 180 deg, echoes up to 80 m, range noise
/// `sigma_m`; a beam without echo reads the code 81.91 m.
inline sim::SimSensorParams SickOutdoorLike(double sigma_m) {
  sim::SimSensorParams p = SickLike(sigma_m);
  p.name = "SICK-like outdoor";
  p.max_range_m = 80.0;
  p.far_range_m = 80.0;
  p.no_echo = sim::NoEchoReading::kCode;
  p.no_echo_code_m = 81.91;
  return p;
}

/// The presets of the accuracy test: range noise 1, 2 and 5 cm; a high-resolution scanner; 2 %
/// dropouts with mixed pixels at half the depth jumps; an outdoor scene with a no-echo code,
/// unstated and known. Only `dropouts` has dropouts or mixed pixels.
inline std::vector<AccuracyPreset> AccuracyPresets() {
  std::vector<AccuracyPreset> presets = {
      {"sick_1cm", SickLike(0.01), Scene::kIndoor, false},
      {"sick_2cm", SickLike(0.02), Scene::kIndoor, false},
      {"sick_5cm", SickLike(0.05), Scene::kIndoor, false},
      {"hokuyo_1cm", HokuyoLike(0.01), Scene::kIndoor, false},
      {"dropouts", HokuyoLike(0.01), Scene::kIndoor, false},
      {"outdoor_code_unstated", SickOutdoorLike(0.01), Scene::kOutdoor, false},
      {"outdoor_code_known", SickOutdoorLike(0.01), Scene::kOutdoor, true},
  };
  presets[4].sensor.dropout_probability = 0.02;
  presets[4].sensor.mixed_pixel_probability = 0.5;
  return presets;
}

/// Presets beyond those of the accuracy issue, without targets: how the segmenters generalise
/// to scanners, noise and scenes they were not designed on (printed by SegmenterAccuracy.Table,
/// discussed in docs/benchmarks.md). Range noise of 0.5, 3 and 8 cm; a Hokuyo at 3 cm, and
/// one with the UTM-30LX's own noise (1 cm to 10 m, 3 cm beyond); a SICK with 1 cm to 5 m and
/// 3 cm beyond; 5 % and 10 % dropouts with mixed pixels; the sparse outdoor scene at 5 cm, seen
/// by a SICK at 0.25 deg and by Hokuyos.
inline std::vector<AccuracyPreset> GeneralisationPresets() {
  std::vector<AccuracyPreset> presets = {
      {"sick_0.5cm", SickLike(0.005), Scene::kIndoor, false},
      {"sick_3cm", SickLike(0.03), Scene::kIndoor, false},
      {"sick_8cm", SickLike(0.08), Scene::kIndoor, false},
      {"hokuyo_3cm", HokuyoLike(0.03), Scene::kIndoor, false},
      {"hokuyo_utm_noise", sim::HokuyoUtm30lx(), Scene::kIndoor, false},
      {"sick_1cm_3cm_beyond_5m", SickLike(0.01), Scene::kIndoor, false},
      {"sick_dropouts_5pc", SickLike(0.01), Scene::kIndoor, false},
      {"hokuyo_2cm_dropouts_10pc", HokuyoLike(0.02), Scene::kIndoor, false},
      {"outdoor_5cm", SickOutdoorLike(0.05), Scene::kOutdoor, false},
      {"outdoor_sick_0.25deg", SickOutdoorLike(0.01), Scene::kOutdoor, false},
      {"outdoor_hokuyo_2cm", HokuyoLike(0.02), Scene::kOutdoor, false},
      {"outdoor_hokuyo_utm_noise", sim::HokuyoUtm30lx(), Scene::kOutdoor, false},
  };
  presets[5].sensor.far_range_m = 5.0;
  presets[5].sensor.far_range_noise_m = 0.03;
  presets[6].sensor.dropout_probability = 0.05;
  presets[6].sensor.mixed_pixel_probability = 0.5;
  presets[7].sensor.dropout_probability = 0.10;
  presets[7].sensor.mixed_pixel_probability = 0.5;
  presets[9].sensor.num_beams = 721;
  presets[9].sensor.angle_increment_rad = kPi / 720.0;
  return presets;
}

/// AccuracyPresets() followed by GeneralisationPresets().
inline std::vector<AccuracyPreset> AllAccuracyPresets() {
  std::vector<AccuracyPreset> all = AccuracyPresets();
  for (AccuracyPreset& p : GeneralisationPresets()) all.push_back(std::move(p));
  return all;
}

/// The indoor worlds: the three ready-made ones and `random_worlds` seeded random ones.
inline std::vector<sim::World> AccuracyWorlds(int random_worlds) {
  std::vector<sim::World> worlds = {sim::RoomWithBoxesWorld(), sim::LShapedOfficeWorld(),
                                    sim::LongCorridorWorld()};
  for (int w = 1; w <= random_worlds; ++w) {
    worlds.push_back(sim::RandomWorld(sim::RandomWorldParams{}, static_cast<std::uint64_t>(w)));
  }
  return worlds;
}

/// `count` seeded outdoor worlds (seeds 1..count).
inline std::vector<sim::World> OutdoorWorlds(int count) {
  std::vector<sim::World> worlds;
  for (int w = 1; w <= count; ++w) {
    worlds.push_back(sim::OutdoorWorld(sim::OutdoorWorldParams{}, static_cast<std::uint64_t>(w)));
  }
  return worlds;
}

/// The scans of a simulated log, handed over one at a time as a log reader would.
class ScanListReader final : public io::LogReader {
 public:
  explicit ScanListReader(std::vector<Scan> scans) : scans_(std::move(scans)) {}
  bool Next(Scan& scan) override {
    if (next_ >= scans_.size()) return false;
    scan = scans_[next_++];
    ++diagnostics_.records;
    ++diagnostics_.scans;
    return true;
  }
  [[nodiscard]] const io::ReadDiagnostics& diagnostics() const override { return diagnostics_; }
  [[nodiscard]] io::LogFormat format() const override { return io::LogFormat::kCarmen; }
  [[nodiscard]] const std::string& path() const override { return path_; }

 private:
  std::vector<Scan> scans_;
  std::size_t next_ = 0;
  io::ReadDiagnostics diagnostics_;
  std::string path_ = "(simulated)";
};

/// The simulated scans of one preset, as the extractors get them, and the noise estimate.
struct PresetScans {
  AccuracyPreset preset;
  std::vector<sim::SimulatedScan> scans;  ///< scan.sensor as the log states it, sigma estimated
  double estimated_sigma_m = 0.0;  ///< the estimator's value after the last scan (0: none)
  double estimated_per_m = -1.0;   ///< its growth with range after the last scan (< 0: none)
  double min_applied_sigma_m = std::numeric_limits<double>::infinity();  ///< over the scans
  double max_applied_sigma_m = 0.0;                                       ///< that got one
  int scans_without_sigma = 0;  ///< scans without an estimate (the default noise used)
  std::optional<double> no_return_code_m;  ///< the code the reader found, if any
};

/// Simulates `poses_per_world` scans in each of `worlds` (poses seeded 500 + world index, noise
/// 77 * world + scan index), hides what the log does not state, and streams the scans through
/// the readers' sensor-model resolution (io::ResolveSensorModel): the no-return code found in
/// the data, the range noise estimated.
inline PresetScans SimulatePreset(const AccuracyPreset& preset,
                                  const std::vector<sim::World>& worlds, int poses_per_world) {
  PresetScans out;
  out.preset = preset;
  const sim::Simulator simulator(preset.sensor);
  std::uint64_t scan_index = 0;
  for (std::size_t w = 0; w < worlds.size(); ++w) {
    for (const Pose2& pose : sim::SampleFreePoses(worlds[w], poses_per_world, 500 + w)) {
      sim::SimulatedScan s = simulator.Simulate(worlds[w], pose, 77 * w + scan_index++);
      s.scan.sensor.range_noise_m = 0.0;  // not stated
      if (preset.sensor.no_echo == sim::NoEchoReading::kCode) {
        s.scan.sensor.max_range_m = preset.code_stated ? preset.sensor.no_echo_code_m
                                                       : std::numeric_limits<double>::infinity();
        s.scan.Classify();
      }
      out.scans.push_back(std::move(s));
    }
  }
  // Through the readers' sensor-model resolution, as a log would go: the no-return code is
  // found in the data and the range noise estimated, scan by scan.
  std::vector<Scan> raw;
  for (const sim::SimulatedScan& s : out.scans) raw.push_back(s.scan);
  const auto reader = io::ResolveSensorModel(std::make_unique<ScanListReader>(std::move(raw)));
  for (sim::SimulatedScan& s : out.scans) {
    reader->Next(s.scan);
    const double sigma_m = s.scan.sensor.range_noise_m;
    if (reader->sensor_report().range_noise_source == io::ValueSource::kInferred) {
      out.min_applied_sigma_m = std::min(out.min_applied_sigma_m, sigma_m);
      out.max_applied_sigma_m = std::max(out.max_applied_sigma_m, sigma_m);
    } else {
      ++out.scans_without_sigma;
    }
  }
  out.estimated_sigma_m = reader->sensor_report().range_noise_m;
  out.estimated_per_m = reader->sensor_report().range_noise_per_m;
  out.no_return_code_m = reader->sensor_report().no_return_code_m;
  return out;
}

/// The line matches of `extract` over every scan of `scans`. `extract` is a callable
/// std::vector<Segment>(const sim::SimulatedScan&); an extractor looks at the scan only. The
/// expected portions follow match.expectation, under the preset's true range noise.
template <class Extract>
sim::LineMatchResult EvaluateAccuracy(const PresetScans& scans, Extract&& extract,
                                      const sim::LineMatchParams& match = {}) {
  sim::LineMatchResult total;
  int scan_index = 0;
  for (const sim::SimulatedScan& s : scans.scans) {
    const std::vector<bool> expected = sim::ExpectedPortions(s, scans.preset.sensor, match);
    total.Accumulate(sim::MatchLines(extract(s), s.visible_walls, expected, match),
                     scan_index++);
  }
  return total;
}

/// The ceiling of the metric: one total-least-squares segment per visible wall portion, fitted
/// to exactly its beams with a valid reading on the wall (no dropout, no mixed pixel), as a
/// perfect partition of the scan would give. A portion this misses is lost to the range noise
/// (the fit of its own beams misses the 2 deg / 5 cm gates), not to a segmenter.
inline std::vector<Segment> TruthPartitionSegments(const sim::SimulatedScan& s) {
  std::vector<Segment> out;
  std::vector<Eigen::Vector2d> pts;
  for (const sim::VisibleWall& v : s.visible_walls) {
    pts.clear();
    for (int i = v.first_beam; i <= v.last_beam; ++i) {
      const auto b = static_cast<std::size_t>(i);
      if (s.scan.valid(b) && s.truth[b].echo && !s.truth[b].mixed_pixel) {
        pts.push_back(s.scan.Point(b));
      }
    }
    if (pts.size() < 2) continue;
    Segment seg;
    seg.line = LineMoments::Of(pts.data(), static_cast<long>(pts.size())).Fit();
    seg.start = seg.line.Project(pts.front());
    seg.end = seg.line.Project(pts.back());
    seg.num_points = static_cast<int>(pts.size());
    seg.first_beam = v.first_beam;
    seg.last_beam = v.last_beam;
    out.push_back(seg);
  }
  return out;
}

/// The harmonic mean of precision and recall, 2 TP / (2 TP + FP + FN); 0 without any TP.
inline double F1(const sim::LineMatchResult& r) {
  const long d = 2 * r.true_positives + r.false_positives + r.false_negatives;
  return d > 0 && r.true_positives > 0 ? 2.0 * static_cast<double>(r.true_positives) /
                                             static_cast<double>(d)
                                       : 0.0;
}

}  // namespace navmap::test
