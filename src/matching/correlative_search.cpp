// Correlative scan matching by branch and bound over a multi-resolution likelihood raster.

#include "navmap/matching/correlative_search.hpp"

#include <algorithm>
#include <cmath>
#include <queue>

#include "navmap/geometry/angles.hpp"

namespace navmap {

namespace {

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

LikelihoodRaster::LikelihoodRaster(const std::vector<Eigen::Vector2d>& points_map,
                                   double resolution_m, double sigma_m,
                                   int max_cells_per_side, int levels) {
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  if (!points_map.empty()) {
    lo = hi = points_map.front();
    for (const Eigen::Vector2d& p : points_map) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  Build(points_map, lo, hi, resolution_m, sigma_m, max_cells_per_side, levels);
}

LikelihoodRaster::LikelihoodRaster(const std::vector<Eigen::Vector2d>& points_map,
                                   const Eigen::AlignedBox2d& region, double resolution_m,
                                   double sigma_m, int max_cells_per_side, int levels) {
  const bool usable = !region.isEmpty() && region.min().allFinite() && region.max().allFinite();
  std::vector<Eigen::Vector2d> inside;
  if (usable) {  // with the points within 3 sigma of it, whose likelihood reaches into it
    const Eigen::Vector2d margin = Eigen::Vector2d::Constant(3.0 * sigma_m);
    const Eigen::AlignedBox2d reach(region.min() - margin, region.max() + margin);
    for (const Eigen::Vector2d& p : points_map) {
      if (reach.contains(p)) inside.push_back(p);
    }
  }
  const Eigen::Vector2d lo = usable ? region.min() : Eigen::Vector2d::Zero();
  const Eigen::Vector2d hi = usable ? region.max() : Eigen::Vector2d::Zero();
  Build(inside, lo, hi, resolution_m, sigma_m, max_cells_per_side, levels);
}

void LikelihoodRaster::Build(const std::vector<Eigen::Vector2d>& points_map, Eigen::Vector2d lo,
                             Eigen::Vector2d hi, double resolution_m, double sigma_m,
                             int max_cells_per_side, int levels) {
  if (!PositiveFinite(resolution_m) || !PositiveFinite(sigma_m) || max_cells_per_side < 1 ||
      levels < 1 || levels > 16) {
    throw InvalidArgument("LikelihoodRaster: resolution_m and sigma_m must be positive and finite, "
                          "max_cells_per_side >= 1 and levels 1-16");
  }
  const double margin_m = 3.0 * sigma_m;
  lo.array() -= margin_m;
  hi.array() += margin_m;
  const double side_m = (hi - lo).maxCoeff();
  resolution_m_ = std::max(resolution_m, side_m / static_cast<double>(max_cells_per_side));
  // Below and left of the map, as many empty cells as the coarsest level's block is wide: a
  // block that starts before the raster then still covers every map cell it reaches.
  const long pad = 1L << (levels - 1);
  origin_ = lo - Eigen::Vector2d::Constant(static_cast<double>(pad) * resolution_m_);
  width_ = static_cast<long>(std::ceil((hi.x() - lo.x()) / resolution_m_)) + 1 + pad;
  height_ = static_cast<long>(std::ceil((hi.y() - lo.y()) / resolution_m_)) + 1 + pad;
  Splat(points_map, sigma_m);
  while (static_cast<int>(levels_.size()) < levels) AddLevel();
}

Eigen::Matrix<long, 2, 1> LikelihoodRaster::Cell(const Eigen::Vector2d& p_map) const {
  const Eigen::Vector2d c = (p_map - origin_) / resolution_m_;
  // Far outside the raster (or not finite): a cell outside it, never an overflow.
  const auto clamp = [](double v) {
    constexpr double kFar = 1e15;
    return static_cast<long>(std::floor(std::isfinite(v) ? std::clamp(v, -kFar, kFar) : -kFar));
  };
  return Eigen::Matrix<long, 2, 1>(clamp(c.x()), clamp(c.y()));
}

// Level 0: each map point raises the cells within 3 sigma of its cell to the likelihood at the
// distance between the cells' centres (a kernel computed once; the point's place within its
// cell is rounded to the centre, at most half a diagonal).
void LikelihoodRaster::Splat(const std::vector<Eigen::Vector2d>& points_map, double sigma_m) {
  std::vector<std::uint8_t> level(static_cast<std::size_t>(width_ * height_), 0);
  const long r = static_cast<long>(std::ceil(3.0 * sigma_m / resolution_m_));
  const long side = 2 * r + 1;
  std::vector<std::uint8_t> kernel(static_cast<std::size_t>(side * side));
  for (long dy = -r; dy <= r; ++dy) {
    for (long dx = -r; dx <= r; ++dx) {
      const double d2 = static_cast<double>(dx * dx + dy * dy) * resolution_m_ * resolution_m_;
      const double v = d2 <= 9.0 * sigma_m * sigma_m ? 255.0 * std::exp(-0.5 * d2 / (sigma_m * sigma_m)) : 0.0;
      kernel[static_cast<std::size_t>((dy + r) * side + dx + r)] = static_cast<std::uint8_t>(std::lround(v));
    }
  }
  // Each occupied cell once (the map keeps up to a few points per cell of the raster).
  std::vector<long> occupied;
  std::vector<bool> seen(level.size(), false);
  for (const Eigen::Vector2d& p : points_map) {
    const Eigen::Matrix<long, 2, 1> c = Cell(p);
    if (c.x() < 0 || c.y() < 0 || c.x() >= width_ || c.y() >= height_) continue;
    const long index = c.y() * width_ + c.x();
    if (seen[static_cast<std::size_t>(index)]) continue;
    seen[static_cast<std::size_t>(index)] = true;
    occupied.push_back(index);
  }
  for (const long index : occupied) {
    const Eigen::Matrix<long, 2, 1> c(index % width_, index / width_);
    const long x0 = std::max(0L, c.x() - r), x1 = std::min(width_ - 1, c.x() + r);
    const long y0 = std::max(0L, c.y() - r), y1 = std::min(height_ - 1, c.y() + r);
    for (long y = y0; y <= y1; ++y) {
      std::uint8_t* row = &level[static_cast<std::size_t>(y * width_)];
      const std::uint8_t* k = &kernel[static_cast<std::size_t>((y - c.y() + r) * side)];
      for (long x = x0; x <= x1; ++x) row[x] = std::max(row[x], k[x - c.x() + r]);
    }
  }
  levels_.push_back(std::move(level));
}

// Level h from level h-1: the maximum over offsets 0 and s = 2^(h-1) in x, then in y, so that
// each cell covers 2^h x 2^h cells of level 0 from its own.
void LikelihoodRaster::AddLevel() {
  const long s = 1L << (levels_.size() - 1);
  const std::vector<std::uint8_t>& prev = levels_.back();
  std::vector<std::uint8_t> rows(prev.size()), next(prev.size());
  for (long y = 0; y < height_; ++y) {
    const std::uint8_t* in = &prev[static_cast<std::size_t>(y * width_)];
    std::uint8_t* out = &rows[static_cast<std::size_t>(y * width_)];
    for (long x = 0; x < width_; ++x) out[x] = x + s < width_ ? std::max(in[x], in[x + s]) : in[x];
  }
  for (long y = 0; y < height_; ++y) {
    const std::uint8_t* in = &rows[static_cast<std::size_t>(y * width_)];
    std::uint8_t* out = &next[static_cast<std::size_t>(y * width_)];
    if (y + s < height_) {
      const std::uint8_t* below = in + s * width_;
      for (long x = 0; x < width_; ++x) out[x] = std::max(in[x], below[x]);
    } else {
      std::copy(in, in + width_, out);
    }
  }
  levels_.push_back(std::move(next));
}

std::vector<Eigen::Vector2d> SearchPoints(const std::vector<Eigen::Vector2d>& points_sensor,
                                          const CorrelativeSearchParams& params) {
  std::vector<Eigen::Vector2d> spaced;
  const double spacing2 = params.point_spacing_m * params.point_spacing_m;
  for (const Eigen::Vector2d& p : points_sensor) {
    if (!p.allFinite()) continue;
    if (spaced.empty() || (p - spaced.back()).squaredNorm() >= spacing2) spaced.push_back(p);
  }
  const auto max_points = static_cast<std::size_t>(std::max(1, params.max_points));
  if (spaced.size() <= max_points) return spaced;
  std::vector<Eigen::Vector2d> chosen;
  chosen.reserve(max_points);
  for (std::size_t k = 0; k < max_points; ++k) chosen.push_back(spaced[k * spaced.size() / max_points]);
  return chosen;
}

namespace {

/// The box of the arc of radius r from heading a0 to a1 (a0 <= a1, a1 - a0 <= 2 pi), centred at
/// the origin: its ends and every axis direction it passes.
Eigen::AlignedBox2d ArcBox(double r, double a0, double a1) {
  Eigen::AlignedBox2d box;
  box.extend(Eigen::Vector2d(r * std::cos(a0), r * std::sin(a0)));
  box.extend(Eigen::Vector2d(r * std::cos(a1), r * std::sin(a1)));
  constexpr double kHalfPi = kPi / 2.0;
  for (double k = std::ceil(a0 / kHalfPi); k * kHalfPi <= a1; k += 1.0) {
    const double a = k * kHalfPi;
    box.extend(Eigen::Vector2d(r * std::cos(a), r * std::sin(a)));
  }
  return box;
}

}  // namespace

Eigen::AlignedBox2d SearchRegion(const std::vector<Eigen::Vector2d>& points_sensor,
                                 const Pose2& centre, const SearchWindow& window) {
  const double w = std::clamp(window.angular_rad, 0.0, kPi);
  Eigen::AlignedBox2d box;
  for (const Eigen::Vector2d& p : points_sensor) {
    const double r = p.norm();
    const double a = std::atan2(p.y(), p.x()) + centre.theta();
    if (!std::isfinite(r) || !std::isfinite(a)) continue;
    box.extend(ArcBox(r, a - w, a + w));
  }
  if (box.isEmpty()) return box;
  const Eigen::Vector2d t(centre.x(), centre.y());
  const Eigen::Vector2d reach = Eigen::Vector2d::Constant(std::max(0.0, window.linear_m));
  return Eigen::AlignedBox2d(box.min() + t - reach, box.max() + t + reach);
}

int SearchLevels(const SearchWindow& window, double resolution_m) {
  const double cells = std::ceil(std::max(0.0, window.linear_m) / resolution_m);
  const double span = 2.0 * std::min(cells, 1e4) + 1.0;
  return std::min(16, 1 + static_cast<int>(std::ceil(std::log2(span))));
}

namespace {

/// A set of translations of one heading: offsets [ox, ox + 2^level) x [oy, oy + 2^level)
/// cells from the window's centre, and the score bound of the set (a score at level 0). The
/// heading is the centre's plus `angle` heading steps.
struct Candidate {
  int angle = 0;
  long ox = 0, oy = 0;
  long score = 0;
};

// Higher scores first; among equal scores the pose nearer the window's centre (in a corridor
// the scores tie along the axis, and the prediction is the better guess there), then a fixed
// order, so that the search is deterministic.
bool Better(const Candidate& a, const Candidate& b) {
  if (a.score != b.score) return a.score > b.score;
  const long da = a.ox * a.ox + a.oy * a.oy, db = b.ox * b.ox + b.oy * b.oy;
  if (da != db) return da < db;
  if (a.angle != b.angle) return std::abs(a.angle) != std::abs(b.angle) ? std::abs(a.angle) < std::abs(b.angle) : a.angle < b.angle;
  return a.ox != b.ox ? a.ox < b.ox : a.oy < b.oy;
}

class BranchAndBound {
 public:
  BranchAndBound(const LikelihoodRaster& raster, const std::vector<Eigen::Vector2d>& points,
                 const Pose2& centre, const SearchWindow& window,
                 const CorrelativeSearchParams& params, int best_k, SearchStats& stats)
      : raster_(raster), params_(params), best_k_(std::max(1, best_k)), stats_(stats),
        centre_(centre), n_(static_cast<long>(points.size())) {
    const double res = raster.resolution_m();
    double r_max = res;
    for (const Eigen::Vector2d& p : points) r_max = std::max(r_max, p.norm());
    half_cells_ = static_cast<long>(std::min(1e4, std::ceil(std::max(0.0, window.linear_m) / res)));
    top_ = std::min(raster.levels(), SearchLevels(window, res)) - 1;
    // The heading step that moves the farthest point by one cell (Cartographer's rule), made
    // coarser when the headings' first scores alone would take more than half the work bound
    // (or more than kMaxAngles headings).
    step_rad_ = std::max(1e-12, std::acos(std::clamp(1.0 - res * res / (2.0 * r_max * r_max), -1.0, 1.0)));
    const double angular = std::clamp(window.angular_rad, 0.0, kPi);
    const double per_angle = std::pow(std::ceil(static_cast<double>(2 * half_cells_ + 1) /
                                                static_cast<double>(1L << top_)), 2) *
                             static_cast<double>(std::max(1L, n_));
    const double max_angles = std::clamp(0.5 * static_cast<double>(params.max_lookups) / per_angle,
                                         1.0, static_cast<double>(kMaxAngles));
    const double half = std::ceil(angular / step_rad_);  // may be huge, or inf for a far point
    half_angles_ = static_cast<int>(std::min(half, static_cast<double>(kMaxAngles)));
    if (!(2.0 * half + 1.0 <= max_angles)) {
      half_angles_ = static_cast<int>((max_angles - 1.0) / 2.0);
      if (half_angles_ > 0) step_rad_ = angular / half_angles_;
    }
    need_ = static_cast<long>(std::ceil(params.min_score * 255.0 * static_cast<double>(n_)));
    Discretise(points);
    stats_.angles = 2 * half_angles_ + 1;
    stats_.points = static_cast<int>(n_);
  }

  std::vector<ScoredPose> Run() {
    std::vector<Candidate> top;
    const long step = 1L << top_;
    for (int a = -half_angles_; a <= half_angles_; ++a) {
      for (long ox = -half_cells_; ox <= half_cells_; ox += step) {
        for (long oy = -half_cells_; oy <= half_cells_; oy += step) {
          if (!Affordable()) return Results();
          top.push_back({a, ox, oy, Score(top_, a, ox, oy)});
        }
      }
    }
    std::sort(top.begin(), top.end(), Better);
    Descend(top, top_);
    return Results();
  }

 private:
  static constexpr int kMaxAngles = 8192;

  /// A cell index; one outside the raster reads 0, however far.
  struct CellIndex {
    std::int32_t x = 0, y = 0;
  };

  void Discretise(const std::vector<Eigen::Vector2d>& points) {
    const int angles = 2 * half_angles_ + 1;
    cells_.resize(static_cast<std::size_t>(angles) * static_cast<std::size_t>(n_));
    constexpr long kOutside = 1L << 30;  // beyond any raster and any offset added to it
    for (int a = 0; a < angles; ++a) {
      const Pose2 T_map_sensor(centre_.x(), centre_.y(), Heading(a - half_angles_));
      for (long i = 0; i < n_; ++i) {
        const Eigen::Matrix<long, 2, 1> c = raster_.Cell(T_map_sensor * points[static_cast<std::size_t>(i)]);
        cells_[static_cast<std::size_t>(a * n_ + i)] = {
            static_cast<std::int32_t>(std::clamp(c.x(), -kOutside, kOutside)),
            static_cast<std::int32_t>(std::clamp(c.y(), -kOutside, kOutside))};
      }
    }
  }

  double Heading(int a) const { return centre_.theta() + a * step_rad_; }

  bool Affordable() {
    if (stats_.lookups + static_cast<std::size_t>(n_) <= static_cast<std::size_t>(std::max(0, params_.max_lookups))) return true;
    stats_.exhausted = true;
    return false;
  }

  long Score(int level, int a, long ox, long oy) {
    stats_.lookups += static_cast<std::size_t>(n_);
    long sum = 0;
    const CellIndex* c = &cells_[static_cast<std::size_t>((a + half_angles_) * n_)];
    for (long i = 0; i < n_; ++i) sum += raster_.At(level, c[i].x + ox, c[i].y + oy);
    return sum;
  }

  // A candidate set can still hold a result: its bound reaches min_score and beats the k-th best.
  bool Promising(long bound) const {
    if (bound < need_) return false;
    return static_cast<int>(best_.size()) < best_k_ || bound > best_.top().score;
  }

  void Descend(const std::vector<Candidate>& candidates, int level) {
    for (const Candidate& c : candidates) {
      if (!Promising(c.score)) return;  // sorted: no later one is either
      if (level == 0) {
        Keep(c);
        continue;
      }
      const long half = 1L << (level - 1);
      std::vector<Candidate> children;
      for (const long dx : {0L, half}) {
        for (const long dy : {0L, half}) {
          if (c.ox + dx > half_cells_ || c.oy + dy > half_cells_) continue;
          if (!Affordable()) return;
          children.push_back({c.angle, c.ox + dx, c.oy + dy, Score(level - 1, c.angle, c.ox + dx, c.oy + dy)});
        }
      }
      std::sort(children.begin(), children.end(), Better);
      Descend(children, level - 1);
      if (stats_.exhausted) return;
    }
  }

  void Keep(const Candidate& c) {
    best_.push(c);
    if (static_cast<int>(best_.size()) > best_k_) best_.pop();
  }

  std::vector<ScoredPose> Results() {
    std::vector<Candidate> kept;
    while (!best_.empty()) {
      kept.push_back(best_.top());
      best_.pop();
    }
    std::sort(kept.begin(), kept.end(), Better);
    std::vector<ScoredPose> out;
    const double res = raster_.resolution_m();
    for (const Candidate& c : kept) {
      const Pose2 T_map_sensor(centre_.x() + static_cast<double>(c.ox) * res,
                    centre_.y() + static_cast<double>(c.oy) * res, Heading(c.angle));
      out.push_back({T_map_sensor, static_cast<double>(c.score) / (255.0 * static_cast<double>(n_))});
    }
    return out;
  }

  // The worst kept result on top.
  struct Worse {
    bool operator()(const Candidate& a, const Candidate& b) const { return Better(a, b); }
  };

  const LikelihoodRaster& raster_;
  const CorrelativeSearchParams& params_;
  const int best_k_;
  SearchStats& stats_;
  const Pose2 centre_;
  const long n_;
  double step_rad_ = 0.0;
  int half_angles_ = 0;
  long half_cells_ = 0;
  int top_ = 0;
  long need_ = 0;
  std::vector<CellIndex> cells_;  ///< per heading, each point's cell at the window's centre
  std::priority_queue<Candidate, std::vector<Candidate>, Worse> best_;
};

}  // namespace

std::vector<ScoredPose> SearchPoses(const LikelihoodRaster& raster,
                                    const std::vector<Eigen::Vector2d>& points_sensor,
                                    const Pose2& centre, const SearchWindow& window,
                                    const CorrelativeSearchParams& params, int best_k,
                                    SearchStats* stats) {
  SearchStats local;
  SearchStats& s = stats != nullptr ? *stats : local;
  s = SearchStats{};
  if (points_sensor.empty() || !std::isfinite(centre.x()) || !std::isfinite(centre.y()) ||
      !std::isfinite(centre.theta())) {
    return {};
  }
  return BranchAndBound(raster, points_sensor, centre, window, params, best_k, s).Run();
}

}  // namespace navmap
