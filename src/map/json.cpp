// The JSON parser of the map file (json.hpp): one pass over the text, bounded by
// navmap/limits.hpp.
#include "json.hpp"

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_set>
#include <utility>

#include "navmap/error.hpp"
#include "navmap/limits.hpp"

namespace navmap::map_detail::json {

Document Parser::Parse() {
  if (doc_.text.size() > UINT32_MAX) Fail("document larger than 4 GiB");
  ParseValue(0);
  SkipSpace();
  if (pos_ != doc_.text.size()) Fail("unexpected text after the document");
  return std::move(doc_);
}

void Parser::Fail(const std::string& what) const { throw ParseError(file_, line_, what); }

void Parser::SkipSpace() {
  const std::string_view s = doc_.text;
  while (pos_ < s.size() &&
         (s[pos_] == ' ' || s[pos_] == '\t' || s[pos_] == '\n' || s[pos_] == '\r')) {
    if (s[pos_] == '\n') ++line_;
    ++pos_;
  }
}

bool Parser::Eat(char c) {
  SkipSpace();
  if (pos_ < doc_.text.size() && doc_.text[pos_] == c) {
    ++pos_;
    return true;
  }
  return false;
}

void Parser::Expect(char c) {
  if (!Eat(c)) Fail(std::string("expected '") + c + "'");
}

bool Parser::Word(std::string_view w) {
  if (doc_.text.substr(pos_, w.size()) != w) return false;
  pos_ += w.size();
  return true;
}

std::uint32_t Parser::NewNode(Node::Type type) {
  if (doc_.nodes.size() >= limits::kMaxJsonArrayElements) {
    Fail("more than " + std::to_string(limits::kMaxJsonArrayElements) + " values");
  }
  Node n;
  n.type = type;
  n.line = static_cast<std::uint32_t>(line_);
  doc_.nodes.push_back(n);
  return static_cast<std::uint32_t>(doc_.nodes.size() - 1);
}

std::uint32_t Parser::ParseValue(int depth) {
  if (depth >= limits::kMaxJsonDepth) {
    Fail("nested deeper than " + std::to_string(limits::kMaxJsonDepth) + " levels");
  }
  SkipSpace();
  if (pos_ >= doc_.text.size()) Fail("unexpected end of file");
  const char c = doc_.text[pos_];
  if (c == '{') return ParseContainer(Node::Type::kObject, depth);
  if (c == '[') return ParseContainer(Node::Type::kArray, depth);
  if (c == '"') return ParseString();
  if (Word("true")) {
    const std::uint32_t i = NewNode(Node::Type::kBool);
    doc_.nodes[i].boolean = true;
    return i;
  }
  if (Word("false")) return NewNode(Node::Type::kBool);
  if (Word("null")) return NewNode(Node::Type::kNull);
  return ParseNumber();
}

// The children go on stack_ while they are parsed (nested containers push theirs above), and
// are moved to Document::children, contiguous, when the container closes: linear in all.
std::uint32_t Parser::ParseContainer(Node::Type type, int depth) {
  const bool object = type == Node::Type::kObject;
  const std::uint32_t self = NewNode(type);
  const std::size_t base = stack_.size();
  ++pos_;
  if (!Eat(object ? '}' : ']')) {
    std::unordered_set<std::string_view> keys;  // used once the object has kLinearKeys keys
    do {
      const std::size_t count = (stack_.size() - base) / (object ? 2 : 1);
      if (object) {
        if (count == limits::kMaxJsonObjectKeys) {
          Fail("an object of more than " + std::to_string(limits::kMaxJsonObjectKeys) +
               " keys");
        }
        SkipSpace();
        if (pos_ >= doc_.text.size() || doc_.text[pos_] != '"') Fail("expected a key string");
        const std::uint32_t key = ParseString();
        if (IsDuplicate(base, keys, key)) {
          Fail("duplicate key \"" + std::string(doc_.Text(doc_.nodes[key])) + "\"");
        }
        stack_.push_back(key);
        Expect(':');
      } else if (count == limits::kMaxJsonArrayElements) {
        Fail("an array of more than " + std::to_string(limits::kMaxJsonArrayElements) +
             " elements");
      }
      stack_.push_back(ParseValue(depth + 1));
    } while (Eat(','));
    Expect(object ? '}' : ']');
  }
  Node& n = doc_.nodes[self];
  n.a = static_cast<std::uint32_t>(doc_.children.size());
  n.b = static_cast<std::uint32_t>(stack_.size() - base);
  doc_.children.insert(doc_.children.end(), stack_.begin() + static_cast<std::ptrdiff_t>(base),
                       stack_.end());
  stack_.resize(base);
  return self;
}

// Small objects are searched; from kLinearKeys keys on, a hash set keeps the check linear.
bool Parser::IsDuplicate(std::size_t base, std::unordered_set<std::string_view>& keys,
                         std::uint32_t key) {
  constexpr std::size_t kLinearKeys = 32;
  const std::string_view k = doc_.Text(doc_.nodes[key]);
  const std::size_t count = (stack_.size() - base) / 2;
  if (count < kLinearKeys) {
    for (std::size_t i = base; i < stack_.size(); i += 2) {
      if (doc_.Text(doc_.nodes[stack_[i]]) == k) return true;
    }
    return false;
  }
  if (keys.empty()) {
    for (std::size_t i = base; i < stack_.size(); i += 2) {
      keys.insert(doc_.Text(doc_.nodes[stack_[i]]));
    }
  }
  return !keys.insert(k).second;
}

std::uint32_t Parser::ParseNumber() {
  constexpr std::string_view kNumberChars = "+-0123456789.eE";
  const std::size_t start = pos_;
  while (pos_ < doc_.text.size() &&
         kNumberChars.find(doc_.text[pos_]) != std::string_view::npos) {
    ++pos_;
  }
  const std::string_view t = doc_.text.substr(start, pos_ - start);
  double d = 0.0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), d);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) Fail("invalid value");
  const std::uint32_t i = NewNode(Node::Type::kNumber);
  doc_.nodes[i].a = static_cast<std::uint32_t>(start);
  doc_.nodes[i].b = static_cast<std::uint32_t>(t.size());
  return i;
}

// A string without escapes stays in the text; one with escapes is decoded into strings.
std::uint32_t Parser::ParseString() {
  const std::uint32_t i = NewNode(Node::Type::kString);
  const std::size_t start = ++pos_;  // after the opening quote
  std::string out;
  bool escaped = false;
  while (true) {
    if (pos_ >= doc_.text.size()) Fail("unterminated string");
    const char c = doc_.text[pos_++];
    if (c == '"') break;
    if (static_cast<unsigned char>(c) < 0x20) Fail("control character in a string");
    if (c != '\\') {
      out += c;
      continue;
    }
    escaped = true;
    AppendEscape(out);
  }
  Node& n = doc_.nodes[i];
  if (escaped) {
    n.decoded = true;
    n.a = static_cast<std::uint32_t>(doc_.strings.size());
    doc_.strings.push_back(std::move(out));
  } else {
    n.a = static_cast<std::uint32_t>(start);
    n.b = static_cast<std::uint32_t>(pos_ - 1 - start);
  }
  return i;
}

void Parser::AppendEscape(std::string& out) {
  if (pos_ >= doc_.text.size()) Fail("unterminated string");
  const char e = doc_.text[pos_++];
  constexpr std::string_view kFrom = "\"\\/bfnrt", kTo = "\"\\/\b\f\n\r\t";
  if (const auto k = kFrom.find(e); k != std::string_view::npos) {
    out += kTo[k];
  } else if (e == 'u') {
    AppendUtf8(out, ParseHex4());
  } else {
    Fail("invalid escape in a string");
  }
}

unsigned Parser::ParseHex4() {
  if (pos_ + 4 > doc_.text.size()) Fail("invalid \\u escape");
  unsigned cp = 0;
  const char* p = doc_.text.data() + pos_;
  const auto r = std::from_chars(p, p + 4, cp, 16);
  if (r.ec != std::errc() || r.ptr != p + 4) Fail("invalid \\u escape");
  pos_ += 4;
  return cp;
}

void Parser::AppendUtf8(std::string& out, unsigned cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

}  // namespace navmap::map_detail::json
