/// @file
/// bz2, zstd and LZ4 frame decompression into bounded buffers (decompress.hpp).

#include "decompress.hpp"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <climits>
#include <memory>

#include "message_source.hpp"

namespace navmap::io::bag {
namespace {

/// zstd's window for streamed frames: 128 MiB (its default limit), so a frame cannot make the
/// decoder allocate more than that besides the output.
constexpr int kZstdWindowLogMax = 27;
/// The first piece of output allocated.
constexpr std::size_t kMinGrowBytes = std::size_t{64} << 10;

struct ZstdDctxFree {
  void operator()(ZSTD_DCtx* dctx) const { ZSTD_freeDCtx(dctx); }
};
struct Lz4DctxFree {
  void operator()(LZ4F_dctx* dctx) const { LZ4F_freeDecompressionContext(dctx); }
};

/// Grows `out` (its size the bytes written so far) for the next piece of output, to at most
/// `cap` bytes: doubling, so a chunk costs amortised linear time and its memory follows what
/// it decompresses to, not what it declares.
void Grow(std::vector<std::uint8_t>& out, std::size_t used, std::size_t cap) {
  const std::size_t want = std::max<std::size_t>(kMinGrowBytes, 2 * used);
  out.resize(std::min(want, cap));
}

std::string TooLarge(std::size_t cap) {
  return "decompresses to more than " + std::to_string(cap) + " bytes";
}

/// Decompresses zstd frames into at most `cap` bytes; `out` ends at their size.
std::string Zstd(const std::uint8_t* data, std::size_t size, std::size_t cap,
                 std::vector<std::uint8_t>& out) {
  std::unique_ptr<ZSTD_DCtx, ZstdDctxFree> dctx(ZSTD_createDCtx());
  if (!dctx) return "zstd: out of memory";
  ZSTD_DCtx_setParameter(dctx.get(), ZSTD_d_windowLogMax, kZstdWindowLogMax);
  ZSTD_inBuffer in{data, size, 0};
  std::size_t used = 0, pending = 1;
  while (in.pos < in.size || pending != 0) {
    if (used == out.size()) {
      if (used >= cap) {
        out.resize(used);
        return "zstd: " + TooLarge(cap);
      }
      Grow(out, used, cap);
    }
    ZSTD_outBuffer o{out.data(), out.size(), used};
    const std::size_t before_in = in.pos;
    pending = ZSTD_decompressStream(dctx.get(), &o, &in);
    const bool stuck = o.pos == used && in.pos == before_in;
    used = o.pos;
    if (ZSTD_isError(pending)) {
      out.resize(used);
      return std::string("zstd: ") + ZSTD_getErrorName(pending);
    }
    if (stuck || (pending != 0 && in.pos == in.size && used < out.size())) {
      out.resize(used);
      return "zstd: the frame is cut short after " + std::to_string(used) + " bytes";
    }
  }
  out.resize(used);
  return {};
}

/// Decompresses LZ4 frames into at most `cap` bytes; `out` ends at their size.
std::string Lz4(const std::uint8_t* data, std::size_t size, std::size_t cap,
                std::vector<std::uint8_t>& out) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    return "lz4: out of memory";
  }
  std::unique_ptr<LZ4F_dctx, Lz4DctxFree> dctx(raw);
  std::size_t in_pos = 0, used = 0, hint = 1;
  // Until the input is used up and the decoder had room for all it could give.
  while (in_pos < size || (hint != 0 && used == out.size())) {
    if (used == out.size()) {
      if (used >= cap) {
        out.resize(used);
        return "lz4: " + TooLarge(cap);
      }
      Grow(out, used, cap);
    }
    std::size_t in_n = size - in_pos, out_n = out.size() - used;
    hint = LZ4F_decompress(dctx.get(), out.data() + used, &out_n, data + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) {
      out.resize(used);
      return std::string("lz4: ") + LZ4F_getErrorName(hint);
    }
    in_pos += in_n;
    used += out_n;
    if (in_n == 0 && out_n == 0) break;
  }
  out.resize(used);
  if (hint != 0) return "lz4: the frame is cut short after " + std::to_string(used) + " bytes";
  return {};
}

/// Decompresses a bz2 stream into at most `cap` bytes; `out` ends at its size.
std::string Bz2(const std::uint8_t* data, std::size_t size, std::size_t cap,
                std::vector<std::uint8_t>& out) {
  bz_stream stream{};
  if (BZ2_bzDecompressInit(&stream, 0, 0) != BZ_OK) return "bz2: out of memory";
  const std::unique_ptr<bz_stream, int (*)(bz_stream*)> end(&stream, &BZ2_bzDecompressEnd);
  std::size_t in_pos = 0, used = 0;
  for (;;) {
    if (used == out.size()) {
      if (used >= cap) {
        out.resize(used);
        return "bz2: " + TooLarge(cap);
      }
      Grow(out, used, cap);
    }
    const std::size_t in_n = std::min<std::size_t>(size - in_pos, UINT_MAX);
    const std::size_t out_n = std::min<std::size_t>(out.size() - used, UINT_MAX);
    stream.next_in = const_cast<char*>(reinterpret_cast<const char*>(data + in_pos));
    stream.avail_in = static_cast<unsigned>(in_n);
    stream.next_out = reinterpret_cast<char*>(out.data() + used);
    stream.avail_out = static_cast<unsigned>(out_n);
    const int rc = BZ2_bzDecompress(&stream);
    in_pos += in_n - stream.avail_in;
    used += out_n - stream.avail_out;
    if (rc == BZ_STREAM_END) break;
    if (rc != BZ_OK) {
      out.resize(used);
      return "bz2: damaged data (libbz2 error " + std::to_string(rc) + ")";
    }
    if (in_pos == size && stream.avail_out > 0) {
      out.resize(used);
      return "bz2: the stream is cut short after " + std::to_string(used) + " bytes";
    }
  }
  out.resize(used);
  return {};
}

}  // namespace

std::string Decompress(const std::string& compression, const std::uint8_t* data, std::size_t size,
                       std::uint64_t declared_size, std::vector<std::uint8_t>& out) {
  if (compression.empty() || compression == "none") {
    if (size != declared_size) {
      return "stored data of " + std::to_string(size) + " bytes, not the declared " +
             std::to_string(declared_size);
    }
    if (declared_size > kMaxChunkBytes) {
      return "declared size of " + std::to_string(declared_size) + " bytes over the limit of " +
             std::to_string(kMaxChunkBytes);
    }
    out.assign(data, data + size);
    return {};
  }
  if (compression != "zstd" && compression != "lz4" && compression != "bz2") {
    return "unsupported compression \"" + compression + "\"";
  }
  if (declared_size > kMaxChunkBytes) {
    return "declared size of " + std::to_string(declared_size) + " bytes over the limit of " +
           std::to_string(kMaxChunkBytes);
  }
  const auto cap = static_cast<std::size_t>(declared_size);
  out.clear();
  const std::string why = compression == "zstd" ? Zstd(data, size, cap, out)
                          : compression == "lz4" ? Lz4(data, size, cap, out)
                                                 : Bz2(data, size, cap, out);
  if (!why.empty()) return why;
  if (out.size() != cap) {
    return compression + ": decompressed to " + std::to_string(out.size()) +
           " bytes, not the declared " + std::to_string(cap);
  }
  return {};
}

std::string DecompressZstd(const std::uint8_t* data, std::size_t size,
                           std::vector<std::uint8_t>& out) {
  out.clear();
  return Zstd(data, size, static_cast<std::size_t>(kMaxChunkBytes), out);
}

}  // namespace navmap::io::bag
