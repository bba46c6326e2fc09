#pragma once
/// @file
/// The exception hierarchy thrown at the API boundary (bad configuration, unreadable files).
/// Bad sensor data never throws: it is filtered and counted in diagnostics structs.

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace navmap {

/// Base of every exception navmap throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One broken rule of a parameter struct: the field, its value and the rule it breaks.
struct Violation {
  std::string field;  ///< e.g. "SefParams.jump_threshold_m"
  std::string value;  ///< the offending value, printed
  std::string rule;   ///< e.g. "must be > 0"
};

/// Invalid configuration: the message lists every violation, one per line.
class InvalidArgument : public Error {
 public:
  explicit InvalidArgument(std::vector<Violation> violations)
      : Error(Format(violations)), violations_(std::move(violations)) {}
  explicit InvalidArgument(const std::string& what) : Error(what) {}

  [[nodiscard]] const std::vector<Violation>& violations() const { return violations_; }

  static std::string Format(const std::vector<Violation>& violations) {
    std::string out = "invalid parameters:";
    for (const auto& v : violations) out += "\n  " + v.field + " = " + v.value + ": " + v.rule;
    return out;
  }

 private:
  std::vector<Violation> violations_;
};

/// A file that cannot be opened, read or parsed. `line()` is the 1-based line (text logs) or
/// entry index (binary logs); 0 when the error is about the file as a whole.
class ParseError : public Error {
 public:
  ParseError(std::string file, long line, const std::string& what)
      : Error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what),
        file_(std::move(file)),
        line_(line) {}

  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] long line() const { return line_; }

 private:
  std::string file_;
  long line_;
};

/// Throws InvalidArgument when `violations` is not empty.
inline void ThrowIfInvalid(std::vector<Violation> violations) {
  if (!violations.empty()) throw InvalidArgument(std::move(violations));
}

}  // namespace navmap
