#pragma once
/// @file
/// A small SVG writer for pictures of scans and maps. World coordinates are in metres with y
/// up; the writer fits them into the picture with y flipped and a margin.

#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "navmap/error.hpp"

namespace navmap::io {

class SvgWriter {
 public:
  /// Collect the drawing first; the bounds are taken from everything drawn.
  void Line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::string& style);
  /// An open polyline through `pts` (not filled unless `style` says so).
  void Polyline(const std::vector<Eigen::Vector2d>& pts, const std::string& style);
  /// A circle of `radius_px` pixels (whatever the scale) at `c`.
  void Circle(const Eigen::Vector2d& c, double radius_px, const std::string& style);
  /// Text at a corner of the picture (in pixels from the top left).
  void Caption(const std::string& text) { captions_.push_back(text); }

  /// Writes the picture, `width_px` wide. Throws Error if the file cannot be written.
  void Save(const std::string& path, double width_px = 1200.0) const;

 private:
  enum class Kind { kLine, kPolyline, kCircle };
  struct Item {
    Kind kind;
    std::vector<Eigen::Vector2d> pts;
    std::string style;
    std::string text;
  };
  void Grow(const Eigen::Vector2d& p);

  std::vector<Item> items_;
  std::vector<std::string> captions_;
  Eigen::Vector2d min_{1e300, 1e300}, max_{-1e300, -1e300};
};

}  // namespace navmap::io
