#pragma once
// Typed, checked access to a parsed JSON document (json.hpp): every failure throws ParseError
// naming the file, the value's line and its path ("segments[3].line").

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "json.hpp"

namespace navmap::map_detail::json {

class Reader {
 public:
  Reader(const Document& doc, std::uint32_t node, std::string path, const std::string& file)
      : doc_(doc), node_(node), path_(std::move(path)), file_(file) {}

  /// Throws ParseError naming the file, this value's line and its path.
  [[noreturn]] void Fail(const std::string& what) const;
  [[nodiscard]] const std::string& path() const { return path_; }
  /// Member `name` of this object (missing: error), after checking that it is an object.
  [[nodiscard]] Reader Field(const std::string& name) const;
  /// Rejects members not in `allowed`.
  void OnlyFields(const std::vector<std::string>& allowed) const;
  [[nodiscard]] std::size_t Size() const;
  /// An array of exactly `n` elements.
  void ExpectSize(std::size_t n) const;
  [[nodiscard]] Reader At(std::size_t i) const;
  [[nodiscard]] double Number() const;
  [[nodiscard]] float Float() const;
  [[nodiscard]] long Integer(long lo, long hi) const;
  [[nodiscard]] std::string String() const;

 private:
  [[nodiscard]] const Node& N() const { return doc_.nodes[node_]; }
  [[nodiscard]] std::uint32_t ChildIndex(std::uint32_t k) const { return doc_.children[N().a + k]; }
  [[nodiscard]] std::string_view Key(std::uint32_t k) const {
    return doc_.Text(doc_.nodes[ChildIndex(k)]);
  }
  [[nodiscard]] Reader Child(std::uint32_t k, std::string path) const {
    return Reader(doc_, ChildIndex(k), std::move(path), file_);
  }
  [[nodiscard]] std::string_view NumberText() const;

  const Document& doc_;
  std::uint32_t node_;
  std::string path_;
  const std::string& file_;
};

}  // namespace navmap::map_detail::json
