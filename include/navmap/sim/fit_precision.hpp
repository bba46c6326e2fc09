#pragma once
/// @file
/// How precisely an ideal least-squares fit of a visible wall portion's own valid beams can
/// give its line, from the range noise and where the beams fall on the wall: the metric's
/// noise-aware expectation (line_metrics.hpp) expects only the portions a perfect segmentation
/// could find within the gates.
///
/// In the wall's frame (t along the wall from the foot of the perpendicular from the sensor,
/// y along the normal), beam i hits at t_i with a range error of sigma(r_i), which moves the
/// point off the line by e_i, sd sigma_i = sigma(r_i) |n . u_i| (u_i the beam direction: the
/// range noise projects on the normal by the cosine of the incidence angle). The least-squares
/// line y = a + b (t - tm) of n points (tm their mean, S = sum (t_i - tm)^2) has
///   var(b) = sum (t_i - tm)^2 sigma_i^2 / S^2                     (the angle, b ~ d alpha)
///   var(a) = sum sigma_i^2 / n^2,  cov(a, b) = sum (t_i - tm) sigma_i^2 / (n S)
///   var(rho) = var(a - b tm) = var(a) + tm^2 var(b) - 2 tm cov(a, b)   (the offset at t = 0)
/// which for equal sigma_i is the textbook sigma / sqrt(S) and sigma sqrt(1 / n + tm^2 / S).
/// The total-least-squares fit the segmenters use agrees to first order in the noise; to second
/// order it has a bias: the range error also moves the point along the wall, by e_i (d . u_i),
/// and on a wall seen obliquely the two components correlate with one sign for all points:
///   bias(b) = sum sigma(r_i)^2 (d . u_i)(n . u_i) / S,  bias(rho) = -tm bias(b),
/// which on a short oblique wall at 5 cm is a third of the spread. The errors reported are the
/// root mean squares sqrt(var + bias^2): what the gates see.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "navmap/sim/simulator.hpp"

namespace navmap::sim {

/// Predicted root-mean-square errors of a portion's line from its own valid beams.
struct FitPrecision {
  int num_points = 0;  ///< valid beams on the portion (no dropout, no mixed pixel)
  double sigma_alpha_rad = std::numeric_limits<double>::infinity();  ///< of the line's angle
  double sigma_rho_m = std::numeric_limits<double>::infinity();      ///< of its distance
};

/// The precision of the least-squares line of `wall`'s valid beams in `s` (those with a valid
/// reading, an echo and no mixed pixel, as test::TruthPartitionSegments takes them), under the
/// range noise of `sensor` (SimSensorParams::SigmaAt the true range). Fewer than 3 points:
/// infinite errors.
inline FitPrecision PredictFitPrecision(const SimulatedScan& s, const VisibleWall& wall,
                                        const SimSensorParams& sensor) {
  const Eigen::Vector2d n = wall.line.normal(), d = wall.line.direction();
  double sum_t = 0.0, sum_t2 = 0.0, sum_v = 0.0, sum_tv = 0.0, sum_t2v = 0.0, sum_c = 0.0;
  FitPrecision out;
  for (int i = wall.first_beam; i <= wall.last_beam; ++i) {
    const auto b = static_cast<std::size_t>(i);
    if (!s.scan.valid(b) || !s.truth[b].echo || s.truth[b].mixed_pixel) continue;
    const Eigen::Vector2d p = s.TruePoint(b);
    const double r = p.norm();
    if (!(r > 0.0)) continue;
    const double sigma_r = sensor.SigmaAt(r), cos_n = n.dot(p) / r, cos_d = d.dot(p) / r;
    const double t = d.dot(p), v = sigma_r * sigma_r * cos_n * cos_n;
    sum_c += sigma_r * sigma_r * cos_d * cos_n;
    sum_t += t;
    sum_t2 += t * t;
    sum_v += v;
    sum_tv += t * v;
    sum_t2v += t * t * v;
    ++out.num_points;
  }
  if (out.num_points < 3) return out;
  const double m = out.num_points, tm = sum_t / m;
  const double S = sum_t2 - m * tm * tm;
  if (!(S > 0.0)) return out;
  // sum (t - tm)^2 v and sum (t - tm) v from the raw sums.
  const double sum_dt2v = sum_t2v - 2.0 * tm * sum_tv + tm * tm * sum_v;
  const double sum_dtv = sum_tv - tm * sum_v;
  const double var_b = sum_dt2v / (S * S);
  const double var_a = sum_v / (m * m), cov_ab = sum_dtv / (m * S);
  const double bias_b = sum_c / S, bias_rho = -tm * bias_b;
  out.sigma_alpha_rad = std::sqrt(var_b + bias_b * bias_b);
  out.sigma_rho_m = std::sqrt(std::max(0.0, var_a + tm * tm * var_b - 2.0 * tm * cov_ab) +
                              bias_rho * bias_rho);
  return out;
}

}  // namespace navmap::sim
