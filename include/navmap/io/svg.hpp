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
  void Line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::string& style) {
    Grow(a);
    Grow(b);
    items_.push_back({Kind::kLine, {a, b}, style, {}});
  }
  void Polyline(const std::vector<Eigen::Vector2d>& pts, const std::string& style) {
    for (const auto& p : pts) Grow(p);
    items_.push_back({Kind::kPolyline, pts, style, {}});
  }
  void Circle(const Eigen::Vector2d& c, double radius_px, const std::string& style) {
    Grow(c);
    items_.push_back({Kind::kCircle, {c, {radius_px, 0.0}}, style, {}});
  }
  /// Text at a corner of the picture (in pixels from the top left).
  void Caption(const std::string& text) { captions_.push_back(text); }

  /// Writes the picture, `width_px` wide. Throws Error if the file cannot be written.
  void Save(const std::string& path, double width_px = 1200.0) const {
    std::ofstream out(path);
    if (!out) throw Error("cannot write " + path);
    const double margin = 20.0, caption_h = 18.0 * static_cast<double>(captions_.size());
    const Eigen::Vector2d span = (max_ - min_).cwiseMax(Eigen::Vector2d(1e-6, 1e-6));
    const double scale = (width_px - 2 * margin) / span.x();
    const double height = span.y() * scale + 2 * margin + caption_h;
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                  "viewBox=\"0 0 %.0f %.0f\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                  width_px, height, width_px, height);
    out << buf;
    auto px = [&](const Eigen::Vector2d& p) {
      return Eigen::Vector2d(margin + (p.x() - min_.x()) * scale,
                             margin + caption_h + (max_.y() - p.y()) * scale);
    };
    for (const Item& it : items_) {
      if (it.kind == Kind::kLine) {
        const auto a = px(it.pts[0]), b = px(it.pts[1]);
        std::snprintf(buf, sizeof buf, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" ",
                      a.x(), a.y(), b.x(), b.y());
        out << buf << "style=\"" << it.style << "\"/>\n";
      } else if (it.kind == Kind::kCircle) {
        const auto c = px(it.pts[0]);
        std::snprintf(buf, sizeof buf, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\" ", c.x(), c.y(),
                      it.pts[1].x());
        out << buf << "style=\"" << it.style << "\"/>\n";
      } else {
        out << "<polyline points=\"";
        for (const auto& p : it.pts) {
          const auto q = px(p);
          std::snprintf(buf, sizeof buf, "%.2f,%.2f ", q.x(), q.y());
          out << buf;
        }
        out << "\" style=\"fill:none;" << it.style << "\"/>\n";
      }
    }
    for (std::size_t i = 0; i < captions_.size(); ++i) {
      out << "<text x=\"" << margin << "\" y=\"" << (margin + 14.0 * static_cast<double>(i + 1))
          << "\" font-family=\"sans-serif\" font-size=\"14\">" << Escape(captions_[i]) << "</text>\n";
    }
    out << "</svg>\n";
    if (!out) throw Error("cannot write " + path);
  }

 private:
  enum class Kind { kLine, kPolyline, kCircle };
  struct Item {
    Kind kind;
    std::vector<Eigen::Vector2d> pts;
    std::string style;
    std::string text;
  };
  void Grow(const Eigen::Vector2d& p) {
    min_ = min_.cwiseMin(p);
    max_ = max_.cwiseMax(p);
  }
  static std::string Escape(const std::string& s) {
    std::string out;
    for (char c : s) {
      if (c == '<') out += "&lt;";
      else if (c == '>') out += "&gt;";
      else if (c == '&') out += "&amp;";
      else out += c;
    }
    return out;
  }

  std::vector<Item> items_;
  std::vector<std::string> captions_;
  Eigen::Vector2d min_{1e300, 1e300}, max_{-1e300, -1e300};
};

}  // namespace navmap::io
