#pragma once
/// @file
/// Opening an input file of the readers, in one place: the file itself for reading (a
/// ParseError naming it when it cannot be), or its first bytes (to detect its format).

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "navmap/error.hpp"

namespace navmap::io::detail {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

/// `path` opened for binary reading. Throws ParseError(path, 0, ...): "is a directory", or
/// "cannot open: <the system's reason>".
inline FilePtr OpenInput(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParseError(path, 0, "is a directory");
  errno = 0;
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) {
    throw ParseError(path, 0, std::string("cannot open: ") +
                                  (errno != 0 ? std::strerror(errno) : "out of memory"));
  }
  return file;
}

/// The first `max_bytes` bytes of `path` (fewer when the file is shorter); nullopt when it
/// cannot be opened.
inline std::optional<std::string> ReadPrefix(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string bytes(max_bytes, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

}  // namespace navmap::io::detail
