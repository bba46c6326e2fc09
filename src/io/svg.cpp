// The SVG writer (navmap/io/svg.hpp).
#include "navmap/io/svg.hpp"

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "navmap/error.hpp"

namespace navmap::io {

namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

}  // namespace

void SvgWriter::Line(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                     const std::string& style) {
  Grow(a);
  Grow(b);
  items_.push_back({Kind::kLine, {a, b}, style, {}});
}

void SvgWriter::Polyline(const std::vector<Eigen::Vector2d>& pts, const std::string& style) {
  for (const auto& p : pts) Grow(p);
  items_.push_back({Kind::kPolyline, pts, style, {}});
}

void SvgWriter::Circle(const Eigen::Vector2d& c, double radius_px, const std::string& style) {
  Grow(c);
  items_.push_back({Kind::kCircle, {c, {radius_px, 0.0}}, style, {}});
}

void SvgWriter::Save(const std::string& path, double width_px) const {
  std::ofstream out(path);
  if (!out) throw Error("cannot write " + path);
  const double margin = 20.0, caption_h = 18.0 * static_cast<double>(captions_.size());
  const Eigen::Vector2d span = (max_ - min_).cwiseMax(Eigen::Vector2d(1e-6, 1e-6));
  const double scale = (width_px - 2 * margin) / span.x();
  const double height = span.y() * scale + 2 * margin + caption_h;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "viewBox=\"0 0 %.0f %.0f\">\n"
                "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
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

void SvgWriter::Grow(const Eigen::Vector2d& p) {
  min_ = min_.cwiseMin(p);
  max_ = max_.cwiseMax(p);
}

}  // namespace navmap::io
