#pragma once
/// @file
/// The fields of MCAP records (https://mcap.dev/spec): little-endian integers, strings and
/// byte arrays with a uint32 length, maps with a uint32 byte length. Every read checks the
/// bytes left; a failed read leaves the cursor failed and every later read fails too.

#include <cstdint>
#include <cstring>
#include <string>

namespace navmap::io::bag::mcap {

enum class Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kDataEnd = 0x0F,
};

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
/// Opcode and length of every record.
inline constexpr std::uint64_t kRecordHeaderBytes = 9;
/// A Footer record: summary start, summary offset start, summary CRC.
inline constexpr std::uint64_t kFooterBodyBytes = 20;
/// A Message record's fields before its data: channel id, sequence, log and publish time.
inline constexpr std::uint64_t kMessageHeaderBytes = 22;
/// The longest string field kept (names, topics, encodings): longer ones make a record corrupt.
inline constexpr std::uint32_t kMaxStringBytes = 4096;

class Fields {
 public:
  Fields(const std::uint8_t* data, std::uint64_t size) : data_(data), size_(size) {}

  std::uint64_t Uint(int bytes) {
    const auto n = static_cast<std::uint64_t>(bytes);
    if (!Take(n)) return 0;
    std::uint64_t v = 0;
    for (std::uint64_t i = n; i > 0; --i) v = (v << 8) | data_[pos_ - n + i - 1];
    return v;
  }
  std::uint16_t U16() { return static_cast<std::uint16_t>(Uint(2)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(Uint(4)); }
  std::uint64_t U64() { return Uint(8); }
  std::string String() {
    const std::uint32_t n = U32();
    if (n > kMaxStringBytes || !Take(n)) {
      ok_ = false;
      return {};
    }
    return std::string(reinterpret_cast<const char*>(data_ + pos_ - n), n);
  }
  /// Skips a uint32-length-prefixed field (bytes, maps).
  void SkipPrefixed() { Take(U32()); }
  bool Take(std::uint64_t n) {
    if (!ok_ || n > size_ - pos_) {
      ok_ = false;
      return false;
    }
    pos_ += n;
    return true;
  }
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] std::uint64_t left() const { return size_ - pos_; }
  [[nodiscard]] const std::uint8_t* here() const { return data_ + pos_; }

 private:
  const std::uint8_t* data_;
  std::uint64_t size_;
  std::uint64_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace navmap::io::bag::mcap
