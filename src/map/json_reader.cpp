// Typed, checked access to a parsed JSON document (json_reader.hpp).
#include "json_reader.hpp"

#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

#include "navmap/error.hpp"

namespace navmap::map_detail::json {

void Reader::Fail(const std::string& what) const {
  throw ParseError(file_, static_cast<long>(N().line),
                   (path_.empty() ? std::string("document") : path_) + ": " + what);
}

Reader Reader::Field(const std::string& name) const {
  if (N().type != Node::Type::kObject) Fail("expected an object");
  for (std::uint32_t k = 0; k < N().b; k += 2) {
    if (Key(k) == name) return Child(k + 1, path_.empty() ? name : path_ + "." + name);
  }
  Fail("missing field \"" + name + "\"");
}

void Reader::OnlyFields(const std::vector<std::string>& allowed) const {
  if (N().type != Node::Type::kObject) Fail("expected an object");
  for (std::uint32_t k = 0; k < N().b; k += 2) {
    bool known = false;
    for (const auto& a : allowed) known = known || a == Key(k);
    if (!known) {
      const std::string key(Key(k));
      Child(k + 1, path_.empty() ? key : path_ + "." + key).Fail("unknown field");
    }
  }
}

std::size_t Reader::Size() const {
  if (N().type != Node::Type::kArray) Fail("expected an array");
  return N().b;
}

void Reader::ExpectSize(std::size_t n) const {
  if (Size() != n) Fail("expected an array of " + std::to_string(n) + " elements");
}

Reader Reader::At(std::size_t i) const {
  if (i >= Size()) Fail("index " + std::to_string(i) + " out of range");
  return Child(static_cast<std::uint32_t>(i), path_ + "[" + std::to_string(i) + "]");
}

double Reader::Number() const {
  double d = 0.0;
  const std::string_view t = NumberText();
  std::from_chars(t.data(), t.data() + t.size(), d);
  if (!std::isfinite(d)) Fail("number out of range");
  return d;
}

float Reader::Float() const {
  float f = 0.0f;
  const std::string_view t = NumberText();
  const auto r = std::from_chars(t.data(), t.data() + t.size(), f);
  if (r.ec != std::errc() || !std::isfinite(f)) Fail("number out of range for float");
  return f;
}

long Reader::Integer(long lo, long hi) const {
  const double d = Number();
  if (d != std::floor(d) || d < static_cast<double>(lo) || d > static_cast<double>(hi)) {
    Fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<long>(d);
}

std::string Reader::String() const {
  if (N().type != Node::Type::kString) Fail("expected a string");
  return std::string(doc_.Text(N()));
}

std::string_view Reader::NumberText() const {
  if (N().type != Node::Type::kNumber) Fail("expected a number");
  return doc_.Text(N());
}

}  // namespace navmap::map_detail::json
