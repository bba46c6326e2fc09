/// @file
/// zstd and LZ4 frame decompression into bounded buffers (decompress.hpp).

#include "decompress.hpp"

#include <lz4frame.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <algorithm>
#include <memory>

#include "message_source.hpp"

namespace navmap::io::bag {
namespace {

/// zstd's window for streamed frames: 128 MiB (its default limit), so a frame cannot make the
/// decoder allocate more than that besides the output.
constexpr int kZstdWindowLogMax = 27;
/// Output grown by this much at a time when a zstd frame does not state its size.
constexpr std::size_t kZstdGrowBytes = std::size_t{1} << 20;

struct ZstdDctxFree {
  void operator()(ZSTD_DCtx* dctx) const { ZSTD_freeDCtx(dctx); }
};
struct Lz4DctxFree {
  void operator()(LZ4F_dctx* dctx) const { LZ4F_freeDecompressionContext(dctx); }
};

std::string SizeMismatch(std::uint64_t got, std::uint64_t declared) {
  return "decompressed to " + std::to_string(got) + " bytes, not the declared " +
         std::to_string(declared);
}

std::string DecompressZstdExact(const std::uint8_t* data, std::size_t size,
                                std::vector<std::uint8_t>& out) {
  std::unique_ptr<ZSTD_DCtx, ZstdDctxFree> dctx(ZSTD_createDCtx());
  if (!dctx) return "zstd: out of memory";
  const std::size_t n = ZSTD_decompressDCtx(dctx.get(), out.data(), out.size(), data, size);
  if (ZSTD_isError(n)) {
    if (ZSTD_getErrorCode(n) == ZSTD_error_dstSize_tooSmall) {
      return "zstd: decompresses to more than the declared " + std::to_string(out.size()) +
             " bytes";
    }
    return std::string("zstd: ") + ZSTD_getErrorName(n);
  }
  if (n != out.size()) return "zstd: " + SizeMismatch(n, out.size());
  return {};
}

std::string DecompressLz4Exact(const std::uint8_t* data, std::size_t size,
                               std::vector<std::uint8_t>& out) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) return "lz4: out of memory";
  std::unique_ptr<LZ4F_dctx, Lz4DctxFree> dctx(raw);
  std::size_t in_pos = 0, out_pos = 0;
  std::size_t hint = 1;
  while (in_pos < size) {
    std::size_t in_n = size - in_pos, out_n = out.size() - out_pos;
    hint = LZ4F_decompress(dctx.get(), out.data() + out_pos, &out_n, data + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) return std::string("lz4: ") + LZ4F_getErrorName(hint);
    in_pos += in_n;
    out_pos += out_n;
    if (in_n == 0 && out_n == 0) {
      return "lz4: decompresses to more than the declared " + std::to_string(out.size()) + " bytes";
    }
  }
  if (hint != 0) return "lz4: the frame is cut short after " + std::to_string(out_pos) + " bytes";
  if (out_pos != out.size()) return "lz4: " + SizeMismatch(out_pos, out.size());
  return {};
}

}  // namespace

std::string Decompress(const std::string& compression, const std::uint8_t* data, std::size_t size,
                       std::uint64_t declared_size, std::vector<std::uint8_t>& out) {
  if (compression != "zstd" && compression != "lz4") {
    return "unsupported compression \"" + compression + "\"";
  }
  if (declared_size > kMaxChunkBytes) {
    return "declared size of " + std::to_string(declared_size) + " bytes over the limit of " +
           std::to_string(kMaxChunkBytes);
  }
  out.resize(static_cast<std::size_t>(declared_size));
  return compression == "zstd" ? DecompressZstdExact(data, size, out)
                               : DecompressLz4Exact(data, size, out);
}

std::string DecompressZstd(const std::uint8_t* data, std::size_t size,
                           std::vector<std::uint8_t>& out) {
  const unsigned long long stated = ZSTD_getFrameContentSize(data, size);
  if (stated == ZSTD_CONTENTSIZE_ERROR) return "zstd: not a zstd frame";
  if (stated != ZSTD_CONTENTSIZE_UNKNOWN && ZSTD_findFrameCompressedSize(data, size) == size) {
    return Decompress("zstd", data, size, stated, out);
  }
  std::unique_ptr<ZSTD_DCtx, ZstdDctxFree> dctx(ZSTD_createDCtx());
  if (!dctx) return "zstd: out of memory";
  ZSTD_DCtx_setParameter(dctx.get(), ZSTD_d_windowLogMax, kZstdWindowLogMax);
  out.clear();
  ZSTD_inBuffer in{data, size, 0};
  std::size_t pending = 1;
  while (in.pos < in.size || pending != 0) {
    if (out.size() >= kMaxChunkBytes) {
      return "zstd: decompresses to more than the limit of " + std::to_string(kMaxChunkBytes) +
             " bytes";
    }
    const std::size_t used = out.size();
    out.resize(std::min<std::size_t>(used + kZstdGrowBytes, kMaxChunkBytes));
    ZSTD_outBuffer o{out.data(), out.size(), used};
    pending = ZSTD_decompressStream(dctx.get(), &o, &in);
    out.resize(o.pos);
    if (ZSTD_isError(pending)) return std::string("zstd: ") + ZSTD_getErrorName(pending);
    if (pending != 0 && in.pos == in.size && o.pos < o.size) return "zstd: the frame is cut short";
  }
  return {};
}

}  // namespace navmap::io::bag
