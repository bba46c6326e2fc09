#pragma once
// Line-oriented reading of the text files of src/eval (TUM trajectories, relations): one line at
// a time within limits::kMaxLineBytes, named numeric fields, errors naming file, line and field.

#include <cstddef>
#include <fstream>
#include <istream>
#include <string>
#include <string_view>

#include "navmap/error.hpp"
#include "navmap/eval/trajectory.hpp"

namespace navmap::eval::detail {

/// Parses a line of exactly `count` named numeric fields into `out` (`layout` names them in
/// the error message). Returns false for a blank or comment line; throws ParseError naming the
/// line and the field otherwise.
bool ParseFields(std::string_view text, const char* const* names, std::size_t count,
                 const char* layout, const std::string& file, long line, double* out);

/// Throws ParseError naming `field` unless |value| <= bound (`limit` names the bound).
void CheckLimit(double value, double bound, const char* field, const char* limit,
                const std::string& file, long line);

/// Reads one line (without its '\n') of at most limits::kMaxLineBytes into `text`; false at
/// the end of the input. A longer line is read to its end without being buffered, then throws
/// ParseError(file, line), so that the next call reads the next line.
bool ReadLine(std::istream& in, std::string& text, const std::string& file, long line);

/// Calls parse(text, line) for every line of `in`. A bad line (a ParseError from `parse`, or a
/// line over limits::kMaxLineBytes) ends the read when `skipped` is null; otherwise it is added
/// to `skipped` and the read goes on. A read error of the stream always throws.
template <typename Parse>
void ForEachLine(std::istream& in, const std::string& name, SkippedLines* skipped,
                 Parse&& parse) {
  std::string text;
  long line = 0;
  while (true) {
    try {
      if (!ReadLine(in, text, name, line + 1)) break;
      ++line;
      parse(std::string_view(text), line);
    } catch (const ParseError& e) {
      if (skipped == nullptr) throw;
      line = e.line();
      skipped->Add(e);
    }
  }
  if (in.bad()) throw ParseError(name, line + 1, "read error");
}

/// Opens `path` for reading; throws ParseError(path, 0, ...) if it cannot.
std::ifstream OpenText(const std::string& path);

}  // namespace navmap::eval::detail
