#pragma once
// `--config FILE` of navmap_replay and navmap_live: `key = value` lines ('#' comments) that set
// MapperParams fields by name. Unknown and duplicated keys are errors naming the file and
// line; `--print-config` prints every key with its effective value, so a run can be reproduced.

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "common/sensor_flags.hpp"
#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/matching/incremental_mapper.hpp"

namespace navmap_apps {

class ConfigKeys {
 public:
  explicit ConfigKeys(navmap::MapperParams& p) {
    auto& s = p.segmenter;
    Add("segmenter.iepf.distance.base_m", s.iepf.distance.base_m);
    Add("segmenter.iepf.distance.per_range", s.iepf.distance.per_range);
    Add("segmenter.iepf.distance.noise_sigmas", s.iepf.distance.noise_sigmas);
    Add("segmenter.iepf.merge_distance.base_m", s.iepf.merge_distance.base_m);
    Add("segmenter.iepf.merge_distance.per_range", s.iepf.merge_distance.per_range);
    Add("segmenter.iepf.noise_alpha", s.iepf.noise_alpha);
    Add("segmenter.iepf.post.min_points", s.iepf.post.min_points);
    Add("segmenter.iepf.post.min_length_m", s.iepf.post.min_length_m);
    Add("segmenter.lt.distance.base_m", s.lt.distance.base_m);
    Add("segmenter.lt.distance.per_range", s.lt.distance.per_range);
    Add("segmenter.lt.post.min_points", s.lt.post.min_points);
    Add("segmenter.sef.jump.base_m", s.sef.jump.base_m);
    Add("segmenter.sef.jump.per_range", s.sef.jump.per_range);
    Add("segmenter.sef.post.min_points", s.sef.post.min_points);
    auto& c = p.correlator;
    Add("correlator.initial_gate_m", c.initial_gate_m);
    Add("correlator.final_gate_m", c.final_gate_m);
    Add("correlator.rounds", c.rounds);
    Add("correlator.gate_rounds", c.gate_rounds);
    Add("correlator.max_iterations", c.max_iterations);
    Add("correlator.max_normal_angle_rad", c.max_normal_angle_rad);
    Add("correlator.point_sigma_m", c.point_sigma_m);
    Add("correlator.huber_sigmas", c.huber_sigmas);
    Add("correlator.point_stride", c.point_stride);
    Add("correlator.min_matches", c.min_matches);
    Add("correlator.max_prior_mahalanobis", c.max_prior_mahalanobis);
    Add("correlator.degenerate_ratio", c.degenerate_ratio);
    Add("correlator.strong_match_fraction", c.strong_match_fraction);
    auto& m = p.map;
    Add("map.merge_angle_rad", m.merge_angle_rad);
    Add("map.merge_offset_m", m.merge_offset_m);
    Add("map.merge_gap_m", m.merge_gap_m);
    Add("map.corner_distance_m", m.corner_distance_m);
    Add("map.cell_size_m", m.cell_size_m);
    Add("map.point_cell_m", m.point_cell_m);
    Add("map.occupied_distance_m", m.occupied_distance_m);
    Add("map.merge_angle_sigmas", m.merge_angle_sigmas);
    Add("map.merge_max_angle_rad", m.merge_max_angle_rad);
    Add("map.end_window_m", m.end_window_m);
    Add("map.new_max_angle_sigma_rad", m.new_max_angle_sigma_rad);
    Add("map.corner_min_angle_rad", m.corner_min_angle_rad);
    Add("map.occlusion_jump_m", m.occlusion_jump_m);
    Add("map.see_through_margin_m", m.see_through_margin_m);
    Add("map.contradiction_distance_m", m.contradiction_distance_m);
    Add("map.no_return_free_m", m.no_return_free_m);
    Add("map.visibility_tolerance_m", m.visibility_tolerance_m);
    Add("map.visibility_min_distance_m", m.visibility_min_distance_m);
    Add("map.visibility_min_angle_rad", m.visibility_min_angle_rad);
    Add("map.visibility_min_new_fraction", m.visibility_min_new_fraction);
    auto& o = p.motion;
    Add("motion.sigma_xy_min_m", o.sigma_xy_min_m);
    Add("motion.sigma_xy_per_m", o.sigma_xy_per_m);
    Add("motion.sigma_theta_min_rad", o.sigma_theta_min_rad);
    Add("motion.sigma_theta_per_rad", o.sigma_theta_per_rad);
    Add("motion.sigma_theta_per_m", o.sigma_theta_per_m);
    Add("motion.max_speed_mps", o.max_speed_mps);
    Add("motion.max_turn_rate_radps", o.max_turn_rate_radps);
    Add("motion.max_jump_m", o.max_jump_m);
    Add("motion.max_jump_rad", o.max_jump_rad);
    Add("motion.constant_velocity_scale", o.constant_velocity_scale);
    Add("motion.step_jump_factor", o.step_jump_factor);
    Add("use_prior", p.use_prior);
  }

  /// Also the sensor keys (sensor.max_range_m, ...; "auto" leaves a value to the log and the
  /// data), as the flags of the same names.
  void AddSensor(navmap::io::SensorOverrides& o) {
    AddOptional("sensor.max_range_m", o.max_range_m, 1.0);
    AddOptional("sensor.min_range_m", o.min_range_m, 1.0);
    AddOptional("sensor.range_noise_m", o.range_noise_m, 1.0);
    AddOptional("sensor.fov_deg", o.fov_rad, 1.0 / kDegPerRad);
    auto& pose = o.T_robot_sensor;
    setters_["sensor.pose"] = [&pose](const std::string& text) {
      if (text == "auto") {
        pose.reset();
        return true;
      }
      navmap::Pose2 p;
      if (!ParsePoseText(text, p).empty()) return false;
      pose = p;
      return true;
    };
    getters_["sensor.pose"] = [&pose] {
      if (!pose) return std::string("auto");
      char buf[100];
      std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g", pose->x(), pose->y(), pose->theta());
      return std::string(buf);
    };
  }

  /// Reads FILE; throws navmap::ParseError(file, line, what) on any bad line.
  void Load(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw navmap::ParseError(path, 0, "cannot open");
    std::set<std::string> seen;
    std::string text;
    for (long line = 1; std::getline(in, text); ++line) {
      const std::string body = Trim(text.substr(0, text.find('#')));
      if (body.empty()) continue;
      const auto eq = body.find('=');
      if (eq == std::string::npos) throw navmap::ParseError(path, line, "expected key = value");
      const std::string key = Trim(body.substr(0, eq)), value = Trim(body.substr(eq + 1));
      const auto it = setters_.find(key);
      if (it == setters_.end()) throw navmap::ParseError(path, line, "unknown key '" + key + "'");
      if (!seen.insert(key).second) throw navmap::ParseError(path, line, "duplicate key '" + key + "'");
      if (!it->second(value)) throw navmap::ParseError(path, line, key + ": bad value '" + value + "'");
    }
  }

  void Print(FILE* f) const {
    for (const auto& [key, get] : getters_) std::fprintf(f, "%s = %s\n", key.c_str(), get().c_str());
  }

 private:
  static std::string Trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  }
  void Add(const std::string& key, double& v) {
    setters_[key] = [&v](const std::string& text) {
      char* end = nullptr;
      const double x = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0') return false;
      v = x;
      return true;
    };
    getters_[key] = [&v] {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.9g", v);
      return std::string(buf);
    };
  }
  // An optional value in a unit `scale` times the stored one (degrees for radians): "auto" or a
  // finite number.
  void AddOptional(const std::string& key, std::optional<double>& v, double scale) {
    setters_[key] = [&v, scale](const std::string& text) {
      if (text == "auto") {
        v.reset();
        return true;
      }
      char* end = nullptr;
      const double x = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(x)) return false;
      v = x * scale;
      return true;
    };
    getters_[key] = [&v, scale] {
      if (!v) return std::string("auto");
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.9g", *v / scale);
      return std::string(buf);
    };
  }
  void Add(const std::string& key, int& v) {
    setters_[key] = [&v](const std::string& text) {
      char* end = nullptr;
      const long x = std::strtol(text.c_str(), &end, 10);
      if (end == text.c_str() || *end != '\0') return false;
      v = static_cast<int>(x);
      return true;
    };
    getters_[key] = [&v] { return std::to_string(v); };
  }
  void Add(const std::string& key, bool& v) {
    setters_[key] = [&v](const std::string& text) {
      if (text != "true" && text != "false") return false;
      v = text == "true";
      return true;
    };
    getters_[key] = [&v] { return std::string(v ? "true" : "false"); };
  }

  std::map<std::string, std::function<bool(const std::string&)>> setters_;
  std::map<std::string, std::function<std::string()>> getters_;
};

}  // namespace navmap_apps
