/// @file
/// Format names, format detection and the format-dispatching OpenLog.

#include "navmap/io/log_reader.hpp"

#include <zlib.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "navmap/error.hpp"

namespace navmap::io {
namespace {

/// How much of the (decompressed) content DetectFormat looks at.
constexpr unsigned kSniffBytes = 4096;

/// True if `byte` cannot appear in a CARMEN text log: a control character other than the
/// usual whitespace. Bytes >= 0x80 are allowed (comments may be UTF-8).
bool IsBinaryByte(unsigned char byte) {
  if (byte == '\t' || byte == '\n' || byte == '\v' || byte == '\f' || byte == '\r') return false;
  return byte < 0x20 || byte == 0x7f;
}

/// True if `data` starts with an MRPT object header: 0x80 | n then an n-letter class name, or
/// (before MRPT 0.5.5) a 32-bit little-endian name length below 128.
bool StartsWithMrptHeader(const unsigned char* data, int size) {
  if (size >= 4 && data[0] > 0 && data[0] < 0x80) {
    return data[1] == 0 && data[2] == 0 && data[3] == 0;
  }
  const int length = data[0] & 0x7f;
  if (!(data[0] & 0x80) || length == 0 || length > 120 || size < 1 + length) return false;
  for (int i = 1; i <= length; ++i) {
    if (!(std::isalnum(data[i]) || data[i] == '_' || data[i] == ':')) return false;
  }
  return true;
}

}  // namespace

const char* ToString(LogFormat format) {
  switch (format) {
    case LogFormat::kCarmen: return "carmen";
    case LogFormat::kMrptRawlog: return "mrpt-rawlog";
  }
  return "unknown";
}

LogFormat DetectFormat(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParseError(path, 0, "is a directory");
  // gzread reads plain files transparently, so one code path sniffs both.
  errno = 0;
  gzFile file = gzopen(path.c_str(), "rb");
  if (file == nullptr) {
    throw ParseError(path, 0, std::string("cannot open: ") +
                                  (errno != 0 ? std::strerror(errno) : "out of memory"));
  }
  unsigned char buffer[kSniffBytes];
  const int size = gzread(file, buffer, kSniffBytes);
  const int read_errno = errno;
  std::string error;
  if (size < 0) {
    int code = Z_OK;
    const char* message = gzerror(file, &code);
    error = code == Z_ERRNO ? std::strerror(read_errno) : (message != nullptr ? message : "");
  }
  gzclose(file);
  if (size < 0) throw ParseError(path, 0, "cannot read: " + error);
  if (size == 0) throw ParseError(path, 0, "empty file");
  // A text first line is CARMEN even if a stray control character follows; other binary
  // content is left to the rawlog reader, which reports what it cannot parse.
  if (StartsWithMrptHeader(buffer, size)) return LogFormat::kMrptRawlog;
  bool first_line = true;
  for (int i = 0; i < size && first_line; ++i) {
    if (IsBinaryByte(buffer[i])) return LogFormat::kMrptRawlog;
    first_line = buffer[i] != '\n';
  }
  return LogFormat::kCarmen;
}

std::unique_ptr<LogReader> OpenLog(const std::string& path, const ReaderOptions& options) {
  switch (DetectFormat(path)) {
    case LogFormat::kCarmen: return OpenCarmenLog(path, options);
    case LogFormat::kMrptRawlog: return OpenMrptRawlog(path, options);
  }
  throw ParseError(path, 0, "unknown log format");
}

}  // namespace navmap::io
