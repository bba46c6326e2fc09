#pragma once
// A small JSON reader and writer for the map file: a flat document (16 bytes a value, the text
// kept in place) that remembers the line of every value, typed access that names the field
// ("segments[3].line") in every ParseError (json_reader.hpp), and locale-independent shortest
// round-trip numbers (std::to_chars / std::from_chars). Parsing is linear in the text and
// bounded by navmap/limits.hpp: nesting depth (kMaxJsonDepth), keys of one object
// (kMaxJsonObjectKeys), elements of one array and values in the document
// (kMaxJsonArrayElements); beyond a limit it stops with a ParseError naming the line.

#include <charconv>
#include <cstdint>
#include <deque>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

namespace navmap::map_detail::json {

/// One value. Numbers and strings without escapes refer to the text (offset, size); a string
/// with escapes to its decoded copy in Document::strings; containers to their children in
/// Document::children (an object's as key, value, key, value, ...).
struct Node {
  enum class Type : std::uint8_t { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  bool decoded = false;  ///< a string held in Document::strings[a]
  std::uint32_t line = 0;
  std::uint32_t a = 0;  ///< text offset, strings index, or first child
  std::uint32_t b = 0;  ///< text size, or number of children
};

struct Document {
  std::string_view text;
  std::vector<Node> nodes;  ///< nodes[0] is the root
  std::vector<std::uint32_t> children;
  std::deque<std::string> strings;

  /// A number as written, or a string's contents.
  [[nodiscard]] std::string_view Text(const Node& n) const {
    return n.decoded ? std::string_view(strings[n.a]) : text.substr(n.a, n.b);
  }
};

class Parser {
 public:
  Parser(std::string_view text, std::string file) : file_(std::move(file)) { doc_.text = text; }
  /// The document; the text must outlive it.
  Document Parse();

 private:
  [[noreturn]] void Fail(const std::string& what) const;
  void SkipSpace();
  bool Eat(char c);
  void Expect(char c);
  bool Word(std::string_view w);
  std::uint32_t NewNode(Node::Type type);
  std::uint32_t ParseValue(int depth);
  // The children go on stack_ while they are parsed (nested containers push theirs above), and
  // are moved to Document::children, contiguous, when the container closes: linear in all.
  std::uint32_t ParseContainer(Node::Type type, int depth);
  // Small objects are searched; from kLinearKeys keys on, a hash set keeps the check linear.
  bool IsDuplicate(std::size_t base, std::unordered_set<std::string_view>& keys,
                   std::uint32_t key);
  std::uint32_t ParseNumber();
  // A string without escapes stays in the text; one with escapes is decoded into strings.
  std::uint32_t ParseString();
  void AppendEscape(std::string& out);
  unsigned ParseHex4();
  static void AppendUtf8(std::string& out, unsigned cp);

  Document doc_;
  std::string file_;
  std::vector<std::uint32_t> stack_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

/// Shortest text that reads back as the same double (or float).
template <typename T>
std::string Num(T v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace navmap::map_detail::json
