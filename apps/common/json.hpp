#pragma once
// JSON text for the tools' summaries: numbers and strings.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "navmap/error.hpp"

namespace navmap_apps {

/// A JSON number, or null when not finite.
inline std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// A JSON string: quotes, backslashes and control bytes escaped.
inline std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// A JSON array of strings.
inline std::string JsonStringArray(const std::vector<std::string>& texts) {
  std::string out;
  for (const std::string& t : texts) out += (out.empty() ? "" : ", ") + JsonString(t);
  return "[" + out + "]";
}

/// The file of a tool's --summary-json: opened when the tool starts, so that a path that cannot
/// be written fails at once, and written when it ends.
class SummaryFile {
 public:
  explicit SummaryFile(std::string path) : path_(std::move(path)), out_(path_) {
    if (!out_) throw navmap::Error("cannot write " + path_);
  }
  /// Writes the summary, a JSON object with its newline.
  void Write(const std::string& json) {
    out_ << json;
    out_.flush();
    if (!out_) throw navmap::Error("cannot write " + path_);
  }

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace navmap_apps
