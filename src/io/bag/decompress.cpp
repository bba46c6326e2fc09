/// @file
/// bz2, LZ4 frame and zstd decompression of bag chunks into a buffer of the declared size.

#include "decompress.hpp"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <cstring>
#include <limits>
#include <memory>

#include "message_source.hpp"

namespace navmap::io::bag {
namespace {

std::string Bz2(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
  if (size > std::numeric_limits<unsigned>::max() || out.size() > std::numeric_limits<unsigned>::max()) {
    return "bz2 chunk too large";
  }
  unsigned produced = static_cast<unsigned>(out.size());
  const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &produced,
                                            const_cast<char*>(reinterpret_cast<const char*>(data)),
                                            static_cast<unsigned>(size), 0, 0);
  if (rc == BZ_OUTBUFF_FULL) return "bz2 data decompress to more than the declared size";
  if (rc != BZ_OK) return "bz2 data damaged (libbz2 error " + std::to_string(rc) + ")";
  if (produced != out.size()) {
    return "bz2 data decompress to " + std::to_string(produced) + " bytes, not the declared " +
           std::to_string(out.size());
  }
  return {};
}

std::string Lz4(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) return "lz4: out of memory";
  const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(
      raw, &LZ4F_freeDecompressionContext);
  std::size_t in_pos = 0, out_pos = 0;
  while (in_pos < size) {
    std::size_t in_n = size - in_pos, out_n = out.size() - out_pos;
    std::uint8_t spare;  // a frame that wants to write past the declared size
    std::uint8_t* dst = out_n > 0 ? out.data() + out_pos : &spare;
    if (out_n == 0) out_n = 1;
    const std::size_t hint = LZ4F_decompress(ctx.get(), dst, &out_n, data + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) return std::string("lz4 data damaged: ") + LZ4F_getErrorName(hint);
    if (dst == &spare && out_n > 0) return "lz4 data decompress to more than the declared size";
    in_pos += in_n;
    out_pos += dst == &spare ? 0 : out_n;
    if (hint == 0) {  // the end of a frame: another may follow (concatenated frames)
      if (in_pos == size) break;
      continue;
    }
    if (in_n == 0 && out_n == 0) return "lz4 data end inside a frame";
  }
  if (out_pos != out.size()) {
    return "lz4 data decompress to " + std::to_string(out_pos) + " bytes, not the declared " +
           std::to_string(out.size());
  }
  return {};
}

std::string Zstd(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), data, size);
  if (ZSTD_isError(n)) return std::string("zstd data damaged: ") + ZSTD_getErrorName(n);
  if (n != out.size()) {
    return "zstd data decompress to " + std::to_string(n) + " bytes, not the declared " +
           std::to_string(out.size());
  }
  return {};
}

}  // namespace

std::string Decompress(const std::string& method, const std::uint8_t* data, std::size_t size,
                       std::uint64_t declared_size, std::vector<std::uint8_t>& out) {
  if (declared_size > kMaxChunkBytes) {
    return "declared size " + std::to_string(declared_size) + " bytes exceeds the limit of " +
           std::to_string(kMaxChunkBytes);
  }
  if (method.empty() || method == "none") {
    if (size != declared_size) {
      return "stored data of " + std::to_string(size) + " bytes, not the declared " +
             std::to_string(declared_size);
    }
    out.assign(data, data + size);
    return {};
  }
  out.resize(static_cast<std::size_t>(declared_size));
  if (method == "bz2") return Bz2(data, size, out);
  if (method == "lz4") return Lz4(data, size, out);
  if (method == "zstd") return Zstd(data, size, out);
  return "unknown compression \"" + method + "\"";
}

}  // namespace navmap::io::bag
