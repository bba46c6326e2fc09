#pragma once
/// @file
/// Random access to the bytes of a storage file, or of a buffer (the fuzzers' and tests' entry
/// point): MCAP is read from both ends, its summary and footer first.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "navmap/error.hpp"

namespace navmap::io::bag {

class ByteInput {
 public:
  virtual ~ByteInput() = default;
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  /// Reads exactly `n` bytes at `offset` into `out`; false when they are not all there.
  virtual bool Read(std::uint64_t offset, void* out, std::size_t n) = 0;
};

/// A regular file, read with pread (opened without blocking, so a FIFO is refused, not waited
/// on). Throws ParseError when it cannot be opened or is no regular file.
class FileInput final : public ByteInput {
 public:
  explicit FileInput(const std::string& path)
      : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)) {
    struct stat st {};
    if (fd_ < 0 || ::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      const std::string why = fd_ < 0 ? std::strerror(errno) : "not a regular file";
      if (fd_ >= 0) ::close(fd_);
      throw ParseError(path, 0, "cannot open: " + why);
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~FileInput() override { ::close(fd_); }
  FileInput(const FileInput&) = delete;
  FileInput& operator=(const FileInput&) = delete;

  [[nodiscard]] std::uint64_t size() const override { return size_; }
  bool Read(std::uint64_t offset, void* out, std::size_t n) override {
    if (offset > size_ || n > size_ - offset) return false;
    auto* dst = static_cast<char*>(out);
    while (n > 0) {
      const ssize_t got = ::pread(fd_, dst, n, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;
      dst += got;
      n -= static_cast<std::size_t>(got);
      offset += static_cast<std::uint64_t>(got);
    }
    return true;
  }

 private:
  int fd_;
  std::uint64_t size_ = 0;
};

/// A copy of a buffer.
class MemoryInput final : public ByteInput {
 public:
  MemoryInput(const std::uint8_t* data, std::size_t size) : bytes_(data, data + size) {}
  [[nodiscard]] std::uint64_t size() const override { return bytes_.size(); }
  bool Read(std::uint64_t offset, void* out, std::size_t n) override {
    if (offset > bytes_.size() || n > bytes_.size() - offset) return false;
    if (n > 0) std::memcpy(out, bytes_.data() + offset, n);
    return true;
  }

 private:
  std::vector<std::uint8_t> bytes_;
};

}  // namespace navmap::io::bag
