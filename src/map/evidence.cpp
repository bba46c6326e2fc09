// Negative evidence (evidence.hpp): beams through map segments and well-fitted scan segments
// across them, counted against the segments a scan did not merge into.
#include "evidence.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "segment_ops.hpp"

namespace navmap::map_detail {

namespace {

/// The map segments a well-fitted observation runs through: their midpoint is within
/// contradiction_distance_m of it and they face the sensor.
void AddCrossed(const MapState& map, const Observation& o, const Eigen::Vector2d& sensor,
                std::vector<int>& crossed, std::vector<int>& near) {
  const double d = map.params.contradiction_distance_m;
  CollectNear(map, o.segment.midpoint(), 0.5 * o.segment.length() + d, near);
  for (const int id : near) {
    const Segment& s = map.segments[static_cast<std::size_t>(id)].segment;
    if (o.segment.DistanceTo(s.midpoint()) <= d && s.line.SignedDistance(sensor) < 0.0) {
      crossed.push_back(id);
    }
  }
}

}  // namespace

double RayCrossing(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Segment& s,
                   double& u) {
  const Eigen::Vector2d e = s.end - s.start, w = s.start - o;
  const double den = d.x() * e.y() - d.y() * e.x();
  if (std::abs(den) < 1e-12) return -1.0;  // parallel: grazing rays pass
  const double t = (w.x() * e.y() - w.y() * e.x()) / den;
  u = (w.x() * d.y() - w.y() * d.x()) / den;
  return t >= 0.0 && u >= 0.0 && u <= 1.0 ? t : -1.0;
}

std::unordered_map<int, int> BeamsThrough(const MapState& map, const Scan& scan,
                                          const Pose2& T_map_sensor) {
  const double margin = std::max(map.params.see_through_margin_m, 3.0 * SensorRangeNoise(scan));
  const std::size_t n = std::min(scan.ranges_m.size(), scan.angles_rad.size());
  std::unordered_map<int, int> beams;
  std::vector<int> tested;  // segments tested for the current beam (it spans several cells)
  const Eigen::Vector2d o = T_map_sensor.translation();
  for (std::size_t i = 0; i < n; ++i) {
    if (!BeamValid(scan, i) || scan.ranges_m[i] <= margin) continue;
    const double reach = scan.ranges_m[i] - margin;
    const double a = scan.angles_rad[i] + T_map_sensor.theta();
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    tested.clear();
    GridWalker walk(o, o + reach * d, map.params.cell_size_m);
    do {
      const std::vector<int>* ids = map.segment_index.Find(walk.cell());
      if (ids == nullptr) continue;
      for (const int id : *ids) {
        if (std::find(tested.begin(), tested.end(), id) != tested.end()) continue;
        tested.push_back(id);
        const Segment& s = map.segments[static_cast<std::size_t>(id)].segment;
        double u = 0.0;
        const double t = RayCrossing(o, d, s, u);
        if (t >= 0.0 && t <= reach && std::min(u, 1.0 - u) * s.length() >= margin) ++beams[id];
      }
    } while (walk.Next());
  }
  return beams;
}

IdRemap ApplyNegativeEvidence(MapState& map, const Scan& scan, const Pose2& T_map_sensor,
                              const std::vector<Observation>& obs,
                              const std::vector<int>& merged, int& removed) {
  std::vector<int> contradicted;
  for (const auto& [id, beams] : BeamsThrough(map, scan, T_map_sensor)) {
    if (beams >= 2) contradicted.push_back(id);
  }
  std::vector<int> near;
  const double max_sigma = map.params.new_max_angle_sigma_rad;
  for (const Observation& o : obs) {
    if (o.var_alpha <= max_sigma * max_sigma)
      AddCrossed(map, o, T_map_sensor.translation(), contradicted, near);
  }
  std::sort(contradicted.begin(), contradicted.end());
  contradicted.erase(std::unique(contradicted.begin(), contradicted.end()), contradicted.end());
  std::vector<int> dead;
  for (const int id : contradicted) {
    if (std::binary_search(merged.begin(), merged.end(), id)) continue;
    const auto uid = static_cast<std::size_t>(id);
    if (++map.states[uid].contradictions > map.segments[uid].observations + 1) dead.push_back(id);
  }
  removed = static_cast<int>(dead.size());
  return RemoveSegments(map, dead);
}

}  // namespace navmap::map_detail
