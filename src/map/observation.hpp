#pragma once
// A scan segment prepared for merging: placed in the map frame, with the moments of its points
// and the labels of its two ends, read from the neighbouring beams of the scan.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/limits.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/segment.hpp"
#include "segment_ops.hpp"

namespace navmap::map_detail {

struct Observation {
  Segment segment;     ///< map frame, start -> end along the normal turned +90 deg
  LineMoments moments;  ///< of its points, map frame
  EndpointKind start_kind = EndpointKind::kUnknown;
  EndpointKind end_kind = EndpointKind::kUnknown;
  float range_noise_m = 0.0f;  ///< range noise of the sensor
  double var_alpha = 0.0;  ///< variance of the line angle from the segmenter (0 if unknown)
};

/// The scan's range noise sigma, 0 when the sensor model does not give a usable one.
inline double SensorRangeNoise(const Scan& scan) {
  const double range_noise_m = scan.sensor.range_noise_m;
  return std::isfinite(range_noise_m) && range_noise_m > 0.0 ? range_noise_m : 0.0;
}

/// A valid beam with an angle within two turns and a range within limits::kMaxRangeM, whatever
/// the status says: a scan built by a caller may claim more (the map's work is bounded by these
/// limits).
inline bool BeamValid(const Scan& scan, std::size_t i) {
  if (i >= scan.ranges_m.size() || i >= scan.angles_rad.size()) return false;
  const bool valid = scan.status.size() == scan.ranges_m.size()
                         ? scan.valid(i)
                         : ClassifyBeam(scan.ranges_m[i], scan.sensor) == BeamStatus::kValid;
  return valid && std::fabs(scan.angles_rad[i]) <= 2.0 * limits::kMaxFieldOfViewRad &&
         scan.ranges_m[i] > 0.0 && scan.ranges_m[i] <= limits::kMaxRangeM;
}
inline BeamStatus StatusOf(const Scan& scan, std::size_t i) {
  if (scan.status.size() == scan.ranges_m.size()) return scan.status[i];
  return ClassifyBeam(scan.ranges_m[i], scan.sensor);
}

/// Range at which the ray of angle `angle_rad` meets `line` (sensor frame), or +inf.
inline double RangeAlong(const Line& line, double angle_rad) {
  const double den = line.a() * std::cos(angle_rad) + line.b() * std::sin(angle_rad);
  const double r = den > 1e-9 ? -line.c() / den : -1.0;
  return r > 0.0 ? r : std::numeric_limits<double>::infinity();
}

/// True when the beams go all round (the last beam's neighbour is the first one).
inline bool FullCircle(const Scan& scan) {
  const std::size_t n = std::min(scan.ranges_m.size(), scan.angles_rad.size());
  if (n < 3) return false;
  const double step = std::abs(scan.angles_rad[1] - scan.angles_rad[0]);
  const double gap =
      2.0 * kPi - std::abs(scan.angles_rad[n - 1] - scan.angles_rad[0]);
  return gap <= 1.5 * step;
}

/// What ends segment `s` (sensor frame) at `beam`, looking at the beams beyond it in the
/// direction `step` (-1 before the first beam, +1 after the last; all round for 360 deg scans):
/// - the field-of-view edge or an invalid / no-return neighbour: kRangeEnd (below the minimum
///   range: something very near, kOcclusion);
/// - a neighbour nearer than both the end and the wall's continuation: kOcclusion;
/// - a neighbour farther than the end that is not the wall's continuation: kEdge;
/// - otherwise (no depth jump: a corner or points the segmenter dropped) kUnknown.
/// A second neighbour is looked at when the first one is inconclusive (mixed pixels).
inline EndpointKind LabelEnd(const Scan& scan, const Segment& s, int beam, int step,
                             double jump_m) {
  const long n = static_cast<long>(std::min(scan.ranges_m.size(), scan.angles_rad.size()));
  if (beam < 0 || beam >= n || !BeamValid(scan, static_cast<std::size_t>(beam))) {
    return EndpointKind::kUnknown;
  }
  const double r_end = scan.ranges_m[static_cast<std::size_t>(beam)];
  const bool wrap = FullCircle(scan);
  for (int k = 1; k <= 2; ++k) {
    long j = beam + k * step;
    if (wrap) j = (j + n) % n;
    if (j < 0 || j >= n) return k == 1 ? EndpointKind::kRangeEnd : EndpointKind::kUnknown;
    const auto uj = static_cast<std::size_t>(j);
    if (!BeamValid(scan, uj)) {
      if (k > 1) return EndpointKind::kUnknown;
      return StatusOf(scan, uj) == BeamStatus::kBelowMin ? EndpointKind::kOcclusion
                                                         : EndpointKind::kRangeEnd;
    }
    const double r = scan.ranges_m[uj];
    const double r_wall = RangeAlong(s.line, scan.angles_rad[uj]);
    if (r < std::min(r_end, r_wall) - jump_m) return EndpointKind::kOcclusion;
    if (r > r_end + jump_m && !(std::abs(r - r_wall) <= jump_m)) return EndpointKind::kEdge;
  }
  return EndpointKind::kUnknown;
}

inline bool Finite(const Eigen::Vector2d& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y());
}
inline bool Finite(const Pose2& T_a_b) {
  return std::isfinite(T_a_b.x()) && std::isfinite(T_a_b.y()) && std::isfinite(T_a_b.theta());
}
/// A pose the map accepts: finite and within limits::kMaxCoordinateM, so that every cell index
/// and every walk over the grid stays bounded.
inline bool WithinLimits(const Pose2& T_a_b) { return Scan::PoseWithinLimits(T_a_b); }

/// The moments of the valid beams first..last of `scan`, in the map frame; when the beams do not
/// index the scan (segments from elsewhere), of num_points points spread evenly over `placed`.
inline LineMoments ObservationMoments(const Segment& s, const Scan& scan, const Pose2& T_map_sensor,
                                     const Segment& placed) {
  std::vector<Eigen::Vector2d> pts;
  if (s.first_beam >= 0 && s.first_beam <= s.last_beam &&
      static_cast<std::size_t>(s.last_beam) < scan.size()) {
    for (int i = s.first_beam; i <= s.last_beam; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (BeamValid(scan, ui)) pts.push_back(T_map_sensor * scan.Point(ui));
    }
  }
  if (pts.size() < 2) {
    pts.clear();
    const int count = std::clamp(s.num_points, 2, 1000);
    for (int i = 0; i < count; ++i) {
      const double f = static_cast<double>(i) / static_cast<double>(count - 1);
      pts.push_back(placed.start + f * (placed.end - placed.start));
    }
  }
  return LineMoments::Of(pts.data(), static_cast<long>(pts.size()));
}

/// A scan segment placed in the map, or nothing for non-finite or zero-length input.
inline std::optional<Observation> Observe(const Segment& s, const Scan& scan,
                                          const Pose2& T_map_sensor, const MapParams& params) {
  // Sensor-frame segments lie within the scanner's reach (twice limits::kMaxRangeM leaves room
  // for a fitted line's ends); one beyond comes from no scan and would cost grid work.
  constexpr double kMaxReachM = 2.0 * limits::kMaxRangeM;
  const bool finite = Finite(s.start) && Finite(s.end) && std::isfinite(s.line.a()) &&
                      std::isfinite(s.line.b()) && std::isfinite(s.line.c());
  if (!finite || !(s.length() > 1e-6)) return std::nullopt;
  if (!(s.start.norm() <= kMaxReachM && s.end.norm() <= kMaxReachM)) return std::nullopt;
  const double jump_m = std::max(params.occlusion_jump_m, 3.0 * SensorRangeNoise(scan));
  Observation o;
  o.start_kind = LabelEnd(scan, s, s.first_beam, -1, jump_m);
  o.end_kind = LabelEnd(scan, s, s.last_beam, +1, jump_m);
  Segment& m = o.segment;
  m = s;
  // Oriented away from the sensor, the side the wall was seen from (segmenter output already is).
  m.line = (s.line.c() > 0.0 ? s.line.Flipped() : s.line).TransformedBy(T_map_sensor);
  m.start = T_map_sensor * s.start;
  m.end = T_map_sensor * s.end;
  o.var_alpha = std::isfinite(s.covariance(0, 0)) ? std::max(0.0, s.covariance(0, 0)) : 0.0;
  m.covariance = LineCovariance::Zero();  // recomputed from the moments in the map frame
  if ((m.end - m.start).dot(AlongLine(m.line)) < 0.0) {
    std::swap(m.start, m.end);
    std::swap(o.start_kind, o.end_kind);
  }
  o.moments = ObservationMoments(s, scan, T_map_sensor, m);
  o.range_noise_m = static_cast<float>(SensorRangeNoise(scan));
  return o;
}

}  // namespace navmap::map_detail
