/// @file
/// Format names, format detection and the format-dispatching OpenLog.

#include "navmap/io/log_reader.hpp"

#include <cctype>
#include <optional>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "carmen_fields.hpp"
#include "navmap/error.hpp"
#include "text_input.hpp"

namespace navmap::io {
namespace detail {
/// ROS 1 bag, ROS 2 bag directory, MCAP or sqlite3 file, from the path and the first bytes
/// (bag_reader.cpp).
std::optional<LogFormat> DetectBagFormat(const std::string& path);
}  // namespace detail

namespace {

/// How much of the (decompressed) content DetectFormat looks at: many lines of any text log.
constexpr std::size_t kSniffBytes = std::size_t{1} << 16;
/// A text log may hold this share of stray control bytes and still be text.
constexpr double kMaxBinaryShare = 0.01;

/// True if `byte` cannot appear in a CARMEN text log: a control character other than the
/// usual whitespace. Bytes >= 0x80 are allowed (comments may be UTF-8).
bool IsBinaryByte(unsigned char byte) {
  if (byte == '\t' || byte == '\n' || byte == '\v' || byte == '\f' || byte == '\r') return false;
  return byte < 0x20 || byte == 0x7f;
}

/// True if `line` is a good CARMEN line: no control byte, a message name, then a blank and more.
bool IsCarmenLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  for (const char c : line) {
    if (IsBinaryByte(static_cast<unsigned char>(c))) return false;
  }
  const std::size_t blank = line.find_first_of(" \t");
  return blank != std::string_view::npos && blank + 1 < line.size() &&
         detail::IsMessageName(line.substr(0, blank));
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

/// A text log, even with stray control bytes: few of them, or good CARMEN lines among them (a
/// rawlog's binary data almost never holds a whole printable line that starts with a name).
bool LooksLikeText(std::string_view head) {
  std::size_t binary = 0;
  for (const char c : head) binary += IsBinaryByte(static_cast<unsigned char>(c)) ? 1 : 0;
  if (static_cast<double>(binary) <= kMaxBinaryShare * static_cast<double>(head.size())) return true;
  long lines = 0, carmen = 0;
  for (std::size_t begin = 0; begin < head.size();) {
    std::size_t end = head.find('\n', begin);
    if (end == std::string_view::npos) end = head.size();
    ++lines;
    carmen += IsCarmenLine(head.substr(begin, end - begin)) ? 1 : 0;
    begin = end + 1;
  }
  return carmen >= 2 || (carmen == 1 && lines <= 2);
}

}  // namespace

const char* ToString(LogFormat format) {
  switch (format) {
    case LogFormat::kCarmen: return "carmen";
    case LogFormat::kMrptRawlog: return "mrpt-rawlog";
    case LogFormat::kRos1Bag: return "ros1-bag";
    case LogFormat::kRos2Bag: return "ros2-bag";
  }
  return "unknown";
}

LogFormat DetectFormat(const std::string& path) {
  if (const std::optional<LogFormat> bag = detail::DetectBagFormat(path)) return *bag;
  detail::DecodedInput input(detail::OpenRawFile(path));
  std::vector<char> buffer(kSniffBytes);
  std::size_t size = 0;
  while (size < buffer.size()) {
    const std::size_t n = input.Read(buffer.data() + size, buffer.size() - size);
    if (n == 0) break;
    size += n;
  }
  if (size == 0 && !input.error().empty()) throw ParseError(path, 0, "cannot read: " + input.error());
  if (size == 0) throw ParseError(path, 0, "empty file");
  const auto* bytes = reinterpret_cast<const unsigned char*>(buffer.data());
  if (StartsWithMrptHeader(bytes, static_cast<int>(size))) return LogFormat::kMrptRawlog;
  return LooksLikeText(std::string_view(buffer.data(), size)) ? LogFormat::kCarmen
                                                              : LogFormat::kMrptRawlog;
}

std::unique_ptr<LogReader> OpenLog(const std::string& path, const ReaderOptions& options) {
  switch (DetectFormat(path)) {
    case LogFormat::kCarmen: return OpenCarmenLog(path, options);
    case LogFormat::kMrptRawlog: return OpenMrptRawlog(path, options);
    case LogFormat::kRos1Bag:
    case LogFormat::kRos2Bag: return OpenRosBag(path, options);
  }
  throw ParseError(path, 0, "unknown log format");
}

}  // namespace navmap::io
