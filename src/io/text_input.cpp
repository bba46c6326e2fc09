/// @file
/// Plain and gzip input through zlib's inflate(), and bounded text lines (text_input.hpp).

#include "text_input.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include "navmap/error.hpp"
#include "open_input.hpp"

namespace navmap::io::detail {
namespace {

constexpr std::size_t kChunkBytes = std::size_t{1} << 16;
constexpr unsigned char kGzipMagic[2] = {0x1f, 0x8b};
/// inflateInit2's window bits for a gzip stream (15-bit window, +16: gzip wrapper only).
constexpr int kGzipWindowBits = 15 + 16;

class FileInput final : public RawInput {
 public:
  FileInput(FilePtr file, double size) : file_(std::move(file)), size_(size) {}
  std::size_t Read(unsigned char* out, std::size_t size) override {
    if (!file_) return 0;
    errno = 0;
    const std::size_t n = std::fread(out, 1, size, file_.get());
    consumed_ += static_cast<double>(n);
    if (n == 0 && std::ferror(file_.get()) != 0) {
      error_ = errno != 0 ? std::strerror(errno) : "read error";
      file_.reset();
    }
    return n;
  }
  [[nodiscard]] double consumed() const override { return consumed_; }
  [[nodiscard]] double size() const override { return size_; }

 private:
  FilePtr file_;
  double size_ = 0.0, consumed_ = 0.0;
};

class BufferInput final : public RawInput {
 public:
  explicit BufferInput(std::string_view data) : data_(data) {}
  std::size_t Read(unsigned char* out, std::size_t size) override {
    const std::size_t n = std::min(size, data_.size() - offset_);
    std::memcpy(out, data_.data() + offset_, n);
    offset_ += n;
    return n;
  }
  [[nodiscard]] double consumed() const override { return static_cast<double>(offset_); }
  [[nodiscard]] double size() const override { return static_cast<double>(data_.size()); }

 private:
  std::string_view data_;
  std::size_t offset_ = 0;
};

}  // namespace

std::unique_ptr<RawInput> OpenRawFile(const std::string& path) {
  FilePtr file = OpenInput(path);
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return std::make_unique<FileInput>(std::move(file), ec ? 0.0 : static_cast<double>(size));
}

std::unique_ptr<RawInput> MemoryInput(std::string_view data) {
  return std::make_unique<BufferInput>(data);
}

DecodedInput::DecodedInput(std::unique_ptr<RawInput> raw) : raw_(std::move(raw)) {
  in_.reserve(kChunkBytes);
}

DecodedInput::~DecodedInput() {
  if (zs_ready_) inflateEnd(&zs_);
}

double DecodedInput::Fraction() const {
  const double total = raw_->size();
  if (!(total > 0.0)) return -1.0;
  return std::min(1.0, raw_->consumed() / total);
}

/// Refills the raw buffer when it is empty; false at the end of the raw input.
bool DecodedInput::FillInput() {
  if (zs_.avail_in > 0) return true;
  in_.resize(kChunkBytes);
  const std::size_t n = raw_->Read(in_.data(), in_.size());
  in_.resize(n);
  zs_.next_in = in_.data();
  zs_.avail_in = static_cast<uInt>(n);
  return n > 0;
}

std::size_t DecodedInput::Read(char* out, std::size_t size) {
  if (done_ || size == 0) return 0;
  if (!started_) {
    started_ = true;
    FillInput();
    gzip_ = zs_.avail_in >= 2 && zs_.next_in[0] == kGzipMagic[0] && zs_.next_in[1] == kGzipMagic[1];
    if (gzip_) {
      if (inflateInit2(&zs_, kGzipWindowBits) != Z_OK) {
        error_ = "cannot start the gzip decoder: out of memory";
        done_ = true;
        return 0;
      }
      zs_ready_ = true;
    }
  }
  if (gzip_) return Inflate(out, size);
  if (!FillInput()) {
    done_ = true;
    error_ = raw_->error();
    return 0;
  }
  const std::size_t n = std::min<std::size_t>(size, zs_.avail_in);
  std::memcpy(out, zs_.next_in, n);
  zs_.next_in += n;
  zs_.avail_in -= static_cast<uInt>(n);
  return n;
}

/// Inflates into `out` until it holds some bytes or the stream ends; the bytes inflated before
/// an error are returned, the error is kept for the next call.
std::size_t DecodedInput::Inflate(char* out, std::size_t size) {
  zs_.next_out = reinterpret_cast<Bytef*>(out);
  zs_.avail_out = static_cast<uInt>(std::min<std::size_t>(size, kChunkBytes));
  const uInt room = zs_.avail_out;
  while (zs_.avail_out == room && !done_) {
    if (!FillInput()) {
      done_ = true;
      truncated_ = raw_->error().empty();
      error_ = truncated_ ? "gzip stream truncated: the file ends inside the compressed data, "
                            "after " + std::to_string(static_cast<long long>(decoded_bytes_)) +
                                " decompressed bytes"
                          : raw_->error();
      break;
    }
    const int code = inflate(&zs_, Z_NO_FLUSH);
    if (code == Z_STREAM_END) {
      if (!NextMember()) done_ = true;
    } else if (code != Z_OK && code != Z_BUF_ERROR) {
      FailInflate(code);
    }
  }
  const std::size_t produced = room - zs_.avail_out;
  decoded_bytes_ += static_cast<double>(produced);
  return produced;
}

/// After a member's end: true if another gzip member follows (then the decoder is reset).
/// Anything else after the last member is ignored, as zcat does.
bool DecodedInput::NextMember() {
  if (!FillInput()) return false;
  if (zs_.avail_in < 2 && zs_.next_in[0] == kGzipMagic[0]) {
    // The magic straddles two raw chunks: keep the byte, read the next one behind it.
    const unsigned char first = zs_.next_in[0];
    zs_.avail_in = 0;
    if (!FillInput()) return false;
    in_.insert(in_.begin(), first);
    zs_.next_in = in_.data();
    zs_.avail_in += 1;
  }
  if (zs_.avail_in < 2 || zs_.next_in[0] != kGzipMagic[0] || zs_.next_in[1] != kGzipMagic[1]) {
    return false;
  }
  return inflateReset(&zs_) == Z_OK;
}

void DecodedInput::FailInflate(int code) {
  done_ = true;
  const std::string detail = zs_.msg != nullptr ? zs_.msg : "unknown";
  const std::string where = " (at compressed byte " +
                            std::to_string(static_cast<long long>(raw_->consumed()) -
                                           static_cast<long long>(zs_.avail_in)) +
                            ", after " + std::to_string(static_cast<long long>(decoded_bytes_)) +
                            " decompressed bytes)";
  if (code == Z_MEM_ERROR) {
    error_ = "gzip decoder: out of memory" + where;
  } else if (detail == "incorrect data check") {
    error_ = "gzip CRC error: the CRC-32 of the decompressed data does not match the one stored "
             "in the file" + where;
  } else if (detail == "incorrect length check") {
    error_ = "gzip length error: the decompressed size does not match the one stored in the file" +
             where;
  } else {
    error_ = "gzip data error: " + detail + where;
  }
}

TextLines::TextLines(std::unique_ptr<RawInput> raw, std::size_t max_bytes)
    : input_(std::move(raw)), max_bytes_(max_bytes), chunk_(kChunkBytes) {}

bool TextLines::Refill() {
  end_ = input_.Read(chunk_.data(), chunk_.size());
  begin_ = 0;
  return end_ > 0;
}

bool TextLines::Next(std::string& line, LineEnd& end, double& skipped_bytes) {
  line.clear();
  skipped_bytes = 0.0;
  bool overlong = false;
  while (true) {
    if (begin_ == end_ && !Refill()) {
      end = overlong ? LineEnd::kOverlong : LineEnd::kEndOfInput;
      return overlong || !line.empty();
    }
    const char* start = chunk_.data() + begin_;
    const std::size_t available = end_ - begin_;
    const void* newline = std::memchr(start, '\n', available);
    const std::size_t used =
        newline != nullptr ? static_cast<std::size_t>(static_cast<const char*>(newline) - start)
                           : available;
    if (!overlong && line.size() + used > max_bytes_) {
      overlong = true;
      skipped_bytes = static_cast<double>(line.size());
      line.clear();
      line.shrink_to_fit();
    }
    if (overlong) {
      skipped_bytes += static_cast<double>(used);
    } else {
      line.append(start, used);
    }
    if (newline != nullptr) {
      begin_ += used + 1;
      end = overlong ? LineEnd::kOverlong : LineEnd::kNewline;
      return true;
    }
    begin_ = end_;
  }
}

}  // namespace navmap::io::detail
