#pragma once
/// @file
/// Correlative scan matching: an exhaustive search over (x, y, theta) for the pose at which a
/// scan best fits a likelihood raster of the map (Olson, "Real-time correlative scan matching",
/// ICRA 2009), made fast by branch and bound over a multi-resolution raster: a cell of level h
/// holds the largest likelihood of the 2^h x 2^h finest cells from it, so the score of a scan
/// on level h bounds the score of every translation below it (the scheme of Cartographer's fast
/// correlative scan matcher). The mapper runs it when the prediction is too uncertain for the
/// Ceres refinement's gates, and seeds the refinement with its best pose; a loop-closure search
/// uses the same two calls (raster in, best poses with scores out).
///
/// The search is exact on its grid (every pose of the window is scored or bounded below the
/// best), and bounded: it stops after `max_lookups` raster reads and returns the best poses
/// found so far (SearchStats::exhausted), so its time has a ceiling on any map.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/params/table.hpp"

namespace navmap {

struct CorrelativeSearchParams {
  bool enabled = true;            ///< false: the mapper never searches
  /// Finest raster cell [m], > 0. The search seeds a refinement whose last gate is
  /// CorrelatorParams::final_gate_m (0.15 m): a cell of 0.1 m puts the seed within it. Coarser
  /// when the region searched is wider than max_cells_per_side cells.
  double resolution_m = 0.10;
  /// Spread of a map point's likelihood [m], > 0: one cell, so that the search's grid of poses
  /// (one cell; in heading, one cell at the farthest point) lands within one sigma of the best.
  double sigma_m = 0.10;
  int max_cells_per_side = 1024;  ///< raster size bound (1 MiB per level), >= 16
  int max_points = 200;           ///< scan points scored (evenly chosen), >= 3
  double point_spacing_m = 0.10;  ///< least distance between scored scan points [m], >= 0
  /// The window is this many sigmas of the prediction in each of x, y and theta, and a
  /// prediction is uncertain (searched) when this many sigmas of its displacement at the scan's
  /// RMS range exceed the correlator's first gate, > 0.
  double window_sigmas = 3.0;
  double min_window_m = 0.3;      ///< least half-width of the window in x and y [m], > 0
  double max_window_m = 2.0;      ///< largest half-width in x and y [m], >= min_window_m
  double min_window_rad = 0.1;    ///< least half-width in theta [rad], > 0
  double max_window_rad = 0.8;    ///< largest half-width in theta [rad], in [min, pi]
  /// A pose scoring less (mean likelihood of the scored points, 0-1) is no seed, (0, 1].
  double min_score = 0.25;
  /// Work bound: raster reads per search (about 1 ns each), >= 1000.
  int max_lookups = 20'000'000;

  [[nodiscard]] std::vector<Violation> Validate() const;
};

template <>
struct params::Table<CorrelativeSearchParams> {
  static constexpr const char* kName = "CorrelativeSearchParams";
  using C = CorrelativeSearchParams;
  using R = params::Range<C>;
  static constexpr auto kFields = std::make_tuple(
      params::Flag("enabled", &C::enabled, "false: the mapper never searches"),
      params::Number("resolution_m", &C::resolution_m, "m", R::Gt(0), "finest raster cell"),
      params::Number("sigma_m", &C::sigma_m, "m", R::Gt(0), "spread of a map point's likelihood"),
      params::Number("max_cells_per_side", &C::max_cells_per_side, "count", R::Ge(16),
                     "raster size bound"),
      params::Number("max_points", &C::max_points, "count", R::Ge(3), "scan points scored"),
      params::Number("point_spacing_m", &C::point_spacing_m, "m", R::Ge(0),
                     "least distance between scored scan points"),
      params::Number("window_sigmas", &C::window_sigmas, "1", R::Gt(0),
                     "window half-width, and the uncertainty searched, in prediction sigmas"),
      params::Number("min_window_m", &C::min_window_m, "m", R::Gt(0),
                     "least half-width of the window in x and y"),
      params::Number("max_window_m", &C::max_window_m, "m",
                     R::GeField(&C::min_window_m, "min_window_m"),
                     "largest half-width of the window in x and y"),
      params::Number("min_window_rad", &C::min_window_rad, "rad", R::Gt(0),
                     "least half-width of the window in theta"),
      params::Number("max_window_rad", &C::max_window_rad, "rad",
                     R::GeField(&C::min_window_rad, "min_window_rad").Le(kPi, "pi"),
                     "largest half-width of the window in theta"),
      params::Number("min_score", &C::min_score, "1", R::Gt(0).Le(1),
                     "a pose scoring less is no seed"),
      params::Number("max_lookups", &C::max_lookups, "count", R::Ge(1000),
                     "raster reads per search"));
};

inline std::vector<Violation> CorrelativeSearchParams::Validate() const {
  return params::ValidateFields(*this);
}

/// The likelihood of the map at every cell of a grid, at several resolutions. Level 0 holds
/// exp(-d^2 / 2 sigma^2) of the distance d from the cell's centre to the nearest map point
/// (quantised to 0-255, 0 beyond 3 sigma); level h holds the maximum of level 0 over the
/// 2^h x 2^h cells whose lowest corner is the cell.
class LikelihoodRaster {
 public:
  /// The raster of `points_map` (map frame) over their bounding box and a 3 sigma margin, with
  /// `levels` levels (1-16), and 2^(levels-1) empty cells before each axis (so that a block of
  /// the coarsest level starting outside still bounds the map cells it covers). The resolution
  /// is coarsened when the box is wider than max_cells_per_side cells. Throws InvalidArgument for a resolution or sigma that is not
  /// positive and finite.
  LikelihoodRaster(const std::vector<Eigen::Vector2d>& points_map, double resolution_m,
                   double sigma_m, int max_cells_per_side, int levels);
  /// The same over `region` only (map frame): points outside it are left out, and the raster
  /// spans the region (with the margin), not the points' box.
  LikelihoodRaster(const std::vector<Eigen::Vector2d>& points_map, const Eigen::AlignedBox2d& region,
                   double resolution_m, double sigma_m, int max_cells_per_side, int levels);

  [[nodiscard]] double resolution_m() const { return resolution_m_; }
  [[nodiscard]] int levels() const { return static_cast<int>(levels_.size()); }
  [[nodiscard]] long width() const { return width_; }
  [[nodiscard]] long height() const { return height_; }
  /// The map point of the lowest corner of cell (0, 0).
  [[nodiscard]] const Eigen::Vector2d& origin() const { return origin_; }
  /// The cell holding `p_map` (it may lie outside the raster).
  [[nodiscard]] Eigen::Matrix<long, 2, 1> Cell(const Eigen::Vector2d& p_map) const;
  /// The value (0-255) of cell (ix, iy) at `level`; 0 outside the raster.
  [[nodiscard]] std::uint8_t At(int level, long ix, long iy) const {
    if (ix < 0 || iy < 0 || ix >= width_ || iy >= height_) return 0;
    return levels_[static_cast<std::size_t>(level)][static_cast<std::size_t>(iy * width_ + ix)];
  }

 private:
  void Build(const std::vector<Eigen::Vector2d>& points_map, Eigen::Vector2d lo, Eigen::Vector2d hi,
             double resolution_m, double sigma_m, int max_cells_per_side, int levels);
  void Splat(const std::vector<Eigen::Vector2d>& points_map, double sigma_m);
  void AddLevel();

  double resolution_m_ = 0.0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  long width_ = 0, height_ = 0;
  std::vector<std::vector<std::uint8_t>> levels_;
};

/// Half-widths of a search window around its centre pose.
struct SearchWindow {
  double linear_m = 0.5;    ///< in x and in y [m], >= 0
  double angular_rad = 0.2; ///< in theta [rad], >= 0
};

/// A pose of the search and the mean likelihood (0-1) of the scored scan points there.
struct ScoredPose {
  Pose2 T_map_sensor;
  double score = 0.0;
};

/// What one search did.
struct SearchStats {
  std::size_t lookups = 0;  ///< raster reads
  int angles = 0;           ///< headings of the window
  int points = 0;           ///< scan points scored
  bool exhausted = false;   ///< stopped at max_lookups: the best found so far is returned
};

/// The scan points to score: every valid beam's point of `points_sensor`, at least
/// point_spacing_m apart along the scan, at most max_points of them (evenly chosen).
std::vector<Eigen::Vector2d> SearchPoints(const std::vector<Eigen::Vector2d>& points_sensor,
                                          const CorrelativeSearchParams& params);

/// Where the scan points can land in the map over the window: the box of every point's arc
/// over the headings of the window, widened by the window's translation (map frame). A raster
/// of this region is all a search reads.
Eigen::AlignedBox2d SearchRegion(const std::vector<Eigen::Vector2d>& points_sensor,
                                 const Pose2& centre, const SearchWindow& window);

/// The raster levels a search over `window` needs at the raster's resolution: the coarsest
/// level's cell spans the window's translations.
int SearchLevels(const SearchWindow& window, double resolution_m);

/// The `best_k` best poses of `points_sensor` (sensor frame, e.g. from SearchPoints) on `raster`
/// within `window` of `centre` (the map-frame sensor pose), best first; only poses scoring at
/// least params.min_score. Translations step by the raster's resolution, headings by the angle
/// that moves the farthest point one cell.
std::vector<ScoredPose> SearchPoses(const LikelihoodRaster& raster,
                                    const std::vector<Eigen::Vector2d>& points_sensor,
                                    const Pose2& centre, const SearchWindow& window,
                                    const CorrelativeSearchParams& params, int best_k,
                                    SearchStats* stats = nullptr);

}  // namespace navmap
