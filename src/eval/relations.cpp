/// @file
/// The relations metric: reading relations files, matching relation times to trajectory stamps,
/// the per-relation error E = (T^_1_2)^-1 * T_1_2 and its statistics.

#include "navmap/eval/relations.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <istream>
#include <iterator>
#include <limits>
#include <numeric>
#include <string>
#include <system_error>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "text_lines.hpp"

namespace navmap::eval {
namespace {

constexpr double kRadToDeg = 180.0 / kPi;

/// Trajectory stamps in increasing order, each with the index of its pose.
class StampIndex {
 public:
  explicit StampIndex(const Trajectory& trajectory) : order_(trajectory.size()) {
    std::iota(order_.begin(), order_.end(), std::size_t{0});
    std::stable_sort(order_.begin(), order_.end(), [&](std::size_t a, std::size_t b) {
      return trajectory[a].stamp_s < trajectory[b].stamp_s;
    });
    stamps_.reserve(order_.size());
    for (const std::size_t i : order_) stamps_.push_back(trajectory[i].stamp_s);
  }

  struct Match {
    std::size_t pose = 0;
    double dt_s = std::numeric_limits<double>::infinity();
  };

  /// The pose nearest in time to `t_s` (the earlier one on a tie).
  [[nodiscard]] Match Nearest(double t_s) const {
    Match match;
    const auto it = std::lower_bound(stamps_.begin(), stamps_.end(), t_s);
    const auto consider = [&](std::vector<double>::const_iterator c) {
      const double dt = std::abs(*c - t_s);
      if (dt < match.dt_s) {
        match.dt_s = dt;
        match.pose = order_[static_cast<std::size_t>(c - stamps_.begin())];
      }
    };
    if (it != stamps_.begin()) consider(std::prev(it));
    if (it != stamps_.end()) consider(it);
    return match;
  }

 private:
  std::vector<std::size_t> order_;
  std::vector<double> stamps_;
};

/// Two-pass mean and population standard deviation, and the maximum.
ErrorStats Statistics(const std::vector<double>& values) {
  ErrorStats stats;
  if (values.empty()) return stats;
  const auto n = static_cast<double>(values.size());
  stats.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double sum_sq = 0.0;
  for (const double v : values) sum_sq += (v - stats.mean) * (v - stats.mean);
  stats.std = std::sqrt(sum_sq / n);
  stats.max = *std::max_element(values.begin(), values.end());
  return stats;
}

/// `value` as a JSON number, or null when it is not finite.
std::string JsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", value);
  return buf;
}

std::string JsonStats(const ErrorStats& s) {
  return "{\"mean\": " + JsonNumber(s.mean) + ", \"std\": " + JsonNumber(s.std) +
         ", \"max\": " + JsonNumber(s.max) + "}";
}

}  // namespace

std::vector<Relation> ReadRelations(std::istream& in, const std::string& name,
                                    SkippedLines* skipped) {
  static const char* const kFields[] = {"t1", "t2", "x", "y", "z", "roll", "pitch", "yaw"};
  constexpr std::size_t kCount = sizeof kFields / sizeof kFields[0];
  std::vector<Relation> relations;
  detail::ForEachLine(in, name, skipped, [&](std::string_view text, long line) {
    double v[kCount];
    if (!detail::ParseFields(text, kFields, kCount, "t1 t2 x y z roll pitch yaw", name, line, v)) {
      return;
    }
    for (int k = 0; k < 2; ++k) {
      detail::CheckLimit(v[k], limits::kMaxStampS, kFields[k], "limits::kMaxStampS", name, line);
      detail::CheckLimit(v[2 + k], limits::kMaxCoordinateM, kFields[2 + k],
                         "limits::kMaxCoordinateM", name, line);
    }
    detail::CheckLimit(v[7], limits::kMaxHeadingRad, kFields[7], "limits::kMaxHeadingRad", name,
                       line);
    relations.push_back({v[0], v[1], Pose2(v[2], v[3], v[7]), line});
  });
  return relations;
}

std::vector<Relation> ReadRelations(const std::string& path, SkippedLines* skipped) {
  std::ifstream in = detail::OpenText(path);
  return ReadRelations(in, path, skipped);
}

RelationsResult EvaluateRelations(const Trajectory& trajectory,
                                  const std::vector<Relation>& relations,
                                  const RelationsParams& params) {
  ThrowIfInvalid(params.Validate());
  const StampIndex index(trajectory);
  RelationsResult result;
  result.max_dt_s = params.max_dt_s;
  std::vector<double> translational_m, rotational_deg;
  for (std::size_t r = 0; r < relations.size(); ++r) {
    const Relation& relation = relations[r];
    const StampIndex::Match m1 = index.Nearest(relation.t1_s);
    const StampIndex::Match m2 = index.Nearest(relation.t2_s);
    if (!(m1.dt_s <= params.max_dt_s && m2.dt_s <= params.max_dt_s)) {
      result.skipped_relations.push_back({r, m1.dt_s, m2.dt_s});
      continue;
    }
    result.max_matched_dt_s = std::max({result.max_matched_dt_s, m1.dt_s, m2.dt_s});
    // E = (T^_1_2)^-1 * T_1_2, with T^_1_2 = T_w_1^-1 * T_w_2 from the trajectory.
    const Pose2 T_est_1_2 =
        trajectory[m1.pose].T_world_robot.Between(trajectory[m2.pose].T_world_robot);
    RelationError error;
    error.relation = r;
    error.pose1 = m1.pose;
    error.pose2 = m2.pose;
    error.E = T_est_1_2.Inverse() * relation.T_1_2;
    error.translational_m = error.E.translation().norm();
    error.rotational_rad = std::abs(error.E.theta());
    translational_m.push_back(error.translational_m);
    rotational_deg.push_back(error.rotational_rad * kRadToDeg);
    result.errors.push_back(error);
  }
  result.used = static_cast<long>(result.errors.size());
  result.skipped = static_cast<long>(result.skipped_relations.size());
  result.translational_m = Statistics(translational_m);
  result.rotational_deg = Statistics(rotational_deg);
  return result;
}

std::string ToJson(const RelationsResult& result) {
  std::string out = "{\"used\": " + std::to_string(result.used) +
                    ", \"skipped\": " + std::to_string(result.skipped) +
                    ", \"max_dt_s\": " + JsonNumber(result.max_dt_s) +
                    ", \"max_matched_dt_s\": " + JsonNumber(result.max_matched_dt_s) +
                    ", \"translational_m\": " + JsonStats(result.translational_m) +
                    ", \"rotational_deg\": " + JsonStats(result.rotational_deg) +
                    ", \"skipped_relations\": [";
  for (std::size_t i = 0; i < result.skipped_relations.size(); ++i) {
    const SkippedRelation& s = result.skipped_relations[i];
    out += (i > 0 ? ", " : "") + std::string("{\"relation\": ") + std::to_string(s.relation) +
           ", \"dt1_s\": " + JsonNumber(s.dt1_s) + ", \"dt2_s\": " + JsonNumber(s.dt2_s) + "}";
  }
  return out + "]}";
}

}  // namespace navmap::eval
