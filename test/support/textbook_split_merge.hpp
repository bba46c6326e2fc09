#pragma once
// A textbook line extractor, the baseline of the accuracy test (segmentation_accuracy_test):
// split-and-merge as compared by Nguyen et al., "A comparison of line extraction algorithms
// using 2D laser rangefinder for indoor mobile robotics" (IROS 2005), on the clusters of the
// adaptive breakpoint detector of Borges & Aldon, "Line extraction in 2D range images for mobile
// robotics" (JIRS 2004). Written from the papers, independently of navmap's segmenters (only
// navmap::Segment, Line and Scan are shared), so that the same metric scores both.
//
//   1. Clusters: a cluster ends at an invalid beam, or where the gap between successive points
//      exceeds D_max = r_{n-1} sin(dphi) / sin(lambda - dphi) + 3 sigma_r (Borges & Aldon).
//   2. Split (iterative end-point fit, recursive): the point farthest from the chord of a set
//      splits it when its distance exceeds the threshold; the split point is the shared end of
//      both halves (as in Ramer-Douglas-Peucker).
//   3. Merge: neighbours of one cluster whose joint total-least-squares line keeps every point
//      within the same threshold become one (one greedy pass, left to right).
//   4. Total-least-squares fit of each set, end points projected onto the line, and the
//      minimum points / length filters.
//
// The threshold (TextbookSplitMergeParams): one value at every range and for the whole log,
// max(5 cm, 3 sigma), with sigma the range noise the navmap segmenters get. 3 sigma is the
// usual choice from the noise; 5 cm is the default `min_split_dist` of the ROS package
// laser_line_extraction (kam3k). 3 sigma alone over-splits long walls at 1 cm of noise (the
// largest of 200 Gaussian residuals is about 3 sigma), 5 cm alone shreds every wall at 5 cm of
// noise; the larger of the two is what a user of either default ends up with. (Chosen
// before any run. A sweep over 3 sigma, 4 sigma, 5 cm and this on the accuracy presets ranks
// none first everywhere: 4 sigma is a little better indoors, 3 sigma outdoors, and 5 cm alone
// collapses at 5 cm of noise.) Unlike navmap's segmenters, no mixed-pixel trimming and no
// threshold growing with the range: neither is in the papers.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line.hpp"
#include "navmap/scan/scan.hpp"
#include "navmap/segmentation/segment.hpp"

namespace navmap::test {

struct TextbookSplitMergeParams {

  /// Split / merge threshold at every range [m]: max(split_threshold_m, noise_sigmas * sigma).
  double split_threshold_m = 0.05;
  double noise_sigmas = 3.0;  ///< see split_threshold_m [1]
  double lambda_rad = 10.0 * kPi / 180.0;  ///< Borges & Aldon's lambda [rad]
  double sigma_m = 0.0;   ///< range noise [m]; 0 takes the scan's SensorModel::range_noise_m
  int min_points = 5;     ///< fewer points: dropped (navmap's PostParams default)
  double min_length_m = 0.1;  ///< shorter: dropped [m] (navmap's PostParams default)
};

class TextbookSplitMerge {
 public:
  explicit TextbookSplitMerge(const TextbookSplitMergeParams& params = {}) : params_(params) {}

  /// The segments of `scan`, in beam order, in the sensor frame.
  [[nodiscard]] std::vector<Segment> Run(const Scan& scan) const {
    const double sigma = params_.sigma_m > 0.0 ? params_.sigma_m : scan.sensor.range_noise_m;
    const double threshold_m = std::max(params_.split_threshold_m, params_.noise_sigmas * sigma);
    std::vector<Eigen::Vector2d> xy(scan.size());
    for (std::size_t i = 0; i < scan.size(); ++i) xy[i] = scan.Point(i);
    std::vector<Segment> out;
    for (const Set& cluster : Clusters(scan, xy, sigma)) {
      std::vector<Set> sets;
      Split(xy, cluster, threshold_m, sets);
      Merge(xy, threshold_m, sets);
      for (const Set& s : sets) {
        Segment seg;
        if (Fit(xy, s, seg)) out.push_back(seg);
      }
    }
    return out;
  }

 private:
  struct Set {  // beams [first, last], all valid
    int first = 0;
    int last = 0;
    [[nodiscard]] int size() const { return last - first + 1; }
  };
  struct Tls {  // total-least-squares line of a set and its largest residual
    Line line;
    double max_residual_m = 0.0;
  };

  // Step 1: Borges & Aldon's adaptive breakpoint detector; invalid beams end a cluster.
  std::vector<Set> Clusters(const Scan& scan, const std::vector<Eigen::Vector2d>& xy,
                            double sigma) const {
    std::vector<Set> clusters;
    const int n = static_cast<int>(scan.size());
    for (int i = 0; i < n;) {
      if (!scan.valid(static_cast<std::size_t>(i))) {
        ++i;
        continue;
      }
      Set c{i, i};
      for (int k = i + 1; k < n && scan.valid(static_cast<std::size_t>(k)); ++k) {
        const auto a = static_cast<std::size_t>(k - 1), b = static_cast<std::size_t>(k);
        const double dphi = std::abs(scan.angles_rad[b] - scan.angles_rad[a]);
        const double d_max = scan.ranges_m[a] * std::sin(dphi) /
                                 std::sin(params_.lambda_rad - dphi) + 3.0 * sigma;
        if ((xy[b] - xy[a]).norm() > d_max) break;
        c.last = k;
      }
      clusters.push_back(c);
      i = c.last + 1;
    }
    return clusters;
  }

  // Step 2: recursive split at the point farthest from the chord.
  static void Split(const std::vector<Eigen::Vector2d>& xy, Set s, double threshold_m,
                    std::vector<Set>& out) {
    const Eigen::Vector2d a = xy[static_cast<std::size_t>(s.first)];
    const Eigen::Vector2d d = xy[static_cast<std::size_t>(s.last)] - a;
    const double len = d.norm();
    int k = -1;
    double worst = threshold_m;
    for (int i = s.first + 1; len > 0.0 && i < s.last; ++i) {
      const Eigen::Vector2d q = xy[static_cast<std::size_t>(i)] - a;
      const double dist = std::abs(d.x() * q.y() - d.y() * q.x()) / len;
      if (dist > worst) {
        worst = dist;
        k = i;
      }
    }
    if (k < 0) {
      out.push_back(s);
      return;
    }
    Split(xy, {s.first, k}, threshold_m, out);
    Split(xy, {k, s.last}, threshold_m, out);
  }

  // Step 3: merge neighbours (of one cluster) whose joint line keeps every point within.
  static void Merge(const std::vector<Eigen::Vector2d>& xy, double threshold_m,
                    std::vector<Set>& sets) {
    if (sets.size() < 2) return;
    std::size_t kept = 0;
    for (std::size_t i = 1; i < sets.size(); ++i) {
      const Set joined{sets[kept].first, sets[i].last};
      if (FitLine(xy, joined).max_residual_m <= threshold_m) {
        sets[kept] = joined;
      } else {
        sets[++kept] = sets[i];
      }
    }
    sets.resize(kept + 1);
  }

  // The total-least-squares line: alpha = atan2(-2 Sxy, Syy - Sxx) / 2 about the centroid.
  static Tls FitLine(const std::vector<Eigen::Vector2d>& xy, Set s) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int i = s.first; i <= s.last; ++i) mean += xy[static_cast<std::size_t>(i)];
    mean /= static_cast<double>(s.size());
    double sxx = 0.0, syy = 0.0, sxy = 0.0;
    for (int i = s.first; i <= s.last; ++i) {
      const Eigen::Vector2d q = xy[static_cast<std::size_t>(i)] - mean;
      sxx += q.x() * q.x();
      syy += q.y() * q.y();
      sxy += q.x() * q.y();
    }
    const double alpha = 0.5 * std::atan2(-2.0 * sxy, syy - sxx);
    const double rho = mean.x() * std::cos(alpha) + mean.y() * std::sin(alpha);
    Tls fit;
    fit.line = rho >= 0.0 ? Line::FromPolar(alpha, rho) : Line::FromPolar(alpha + kPi, -rho);
    for (int i = s.first; i <= s.last; ++i) {
      fit.max_residual_m =
          std::max(fit.max_residual_m, fit.line.Distance(xy[static_cast<std::size_t>(i)]));
    }
    return fit;
  }

  // Step 4: fit and filters.
  bool Fit(const std::vector<Eigen::Vector2d>& xy, Set s, Segment& seg) const {
    if (s.size() < params_.min_points || s.size() < 2) return false;
    const Tls fit = FitLine(xy, s);
    seg.line = fit.line;
    seg.start = fit.line.Project(xy[static_cast<std::size_t>(s.first)]);
    seg.end = fit.line.Project(xy[static_cast<std::size_t>(s.last)]);
    if (seg.length() < params_.min_length_m) return false;
    seg.num_points = s.size();
    seg.first_beam = s.first;
    seg.last_beam = s.last;
    double sum = 0.0;
    for (int i = s.first; i <= s.last; ++i) sum += seg.DistanceTo(xy[static_cast<std::size_t>(i)]);
    seg.mean_residual_m = sum / s.size();
    seg.max_residual_m = fit.max_residual_m;
    return true;  // (covariance left zero: the metric does not use it)
  }

  TextbookSplitMergeParams params_;
};

}  // namespace navmap::test
