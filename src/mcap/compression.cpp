#include "compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <memory>

#include <fmt/format.h>

#include "vtb/core/error.hpp"

namespace vtb::mcap::detail {
namespace {

struct ZstdDctxFree {
  void operator()(ZSTD_DCtx* context) const noexcept { ZSTD_freeDCtx(context); }
};
struct Lz4DctxFree {
  void operator()(LZ4F_dctx* context) const noexcept { LZ4F_freeDecompressionContext(context); }
};

constexpr std::size_t kInitialOutput = 64 * 1024;

/// Output buffer that grows with the data a decoder produces, up to `limit` bytes.
class GrowingOutput {
 public:
  explicit GrowingOutput(std::size_t limit, std::size_t input_size)
      : limit_(limit), buffer_(std::min(limit, std::max(kInitialOutput, input_size * 2))) {}

  /// Makes room for more output; false if the limit is reached.
  bool grow() {
    if (buffer_.size() >= limit_) return false;
    buffer_.resize(std::min(limit_, std::max<std::size_t>(buffer_.size() * 2, kInitialOutput)));
    return true;
  }
  std::byte* data() { return buffer_.data(); }
  [[nodiscard]] std::size_t capacity() const { return buffer_.size(); }
  ByteBuffer take(std::size_t produced) {
    buffer_.resize(produced);
    return std::move(buffer_);
  }

 private:
  std::size_t limit_;
  ByteBuffer buffer_;
};

ByteBuffer decompress_zstd(std::span<const std::byte> input, std::size_t limit, const ParseContext& context,
                           std::uint64_t chunk_offset) {
  std::unique_ptr<ZSTD_DCtx, ZstdDctxFree> dctx(ZSTD_createDCtx());
  if (!dctx) throw RuntimeError("out of memory creating a zstd decompression context");
  GrowingOutput out(limit, input.size());
  ZSTD_inBuffer in{input.data(), input.size(), 0};
  std::size_t produced = 0;
  for (;;) {
    if (produced == out.capacity() && !out.grow()) break;
    ZSTD_outBuffer ob{out.data(), out.capacity(), produced};
    const std::size_t in_before = in.pos;
    const std::size_t ret = ZSTD_decompressStream(dctx.get(), &ob, &in);
    if (ZSTD_isError(ret)) {
      fail(context, chunk_offset, fmt::format("Chunk: zstd decompression failed: {}", ZSTD_getErrorName(ret)));
    }
    const bool progressed = ob.pos != produced || in.pos != in_before;
    produced = ob.pos;
    if (in.pos == in.size && ret == 0) break;  // every frame decoded and flushed
    if (!progressed && produced < out.capacity()) {
      fail(context, chunk_offset, "Chunk: zstd data ends in the middle of a frame");
    }
  }
  return out.take(produced);
}

ByteBuffer decompress_lz4(std::span<const std::byte> input, std::size_t limit, const ParseContext& context,
                          std::uint64_t chunk_offset) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    throw RuntimeError("out of memory creating an lz4 decompression context");
  }
  std::unique_ptr<LZ4F_dctx, Lz4DctxFree> dctx(raw);
  GrowingOutput out(limit, input.size());
  std::size_t produced = 0;
  std::size_t consumed = 0;
  for (;;) {
    if (produced == out.capacity() && !out.grow()) break;
    std::size_t dst_size = out.capacity() - produced;
    std::size_t src_size = input.size() - consumed;
    const std::size_t ret =
        LZ4F_decompress(dctx.get(), out.data() + produced, &dst_size, input.data() + consumed, &src_size, nullptr);
    if (LZ4F_isError(ret)) {
      fail(context, chunk_offset, fmt::format("Chunk: lz4 decompression failed: {}", LZ4F_getErrorName(ret)));
    }
    produced += dst_size;
    consumed += src_size;
    if (ret == 0 && consumed == input.size()) break;  // frame complete, no more input
    if (dst_size == 0 && src_size == 0 && produced < out.capacity()) {
      fail(context, chunk_offset, "Chunk: lz4 data ends in the middle of a frame");
    }
  }
  return out.take(produced);
}

}  // namespace

bool is_supported_compression(std::string_view name) { return name.empty() || name == "zstd" || name == "lz4"; }

std::size_t compress_into(Compression compression, int level, std::span<const std::byte> input, ByteBuffer& out) {
  switch (compression) {
    case Compression::kNone:
      break;
    case Compression::kZstd: {
      const std::size_t bound = ZSTD_compressBound(input.size());
      if (out.size() < bound) out.resize(bound);
      const std::size_t size = ZSTD_compress(out.data(), out.size(), input.data(), input.size(),
                                             level == 0 ? ZSTD_CLEVEL_DEFAULT : level);
      if (ZSTD_isError(size)) throw RuntimeError(fmt::format("zstd compression failed: {}", ZSTD_getErrorName(size)));
      return size;
    }
    case Compression::kLz4: {
      // One frame per chunk. 4 MB independent blocks: a chunk (1 MiB by default) is one block, so
      // the compressor runs once over the whole chunk rather than per 64 KiB linked block, which is
      // both faster and at least as compact. No block or content checksums: the Chunk record
      // carries a CRC of the uncompressed records.
      LZ4F_preferences_t preferences{};
      preferences.compressionLevel = level;
      preferences.frameInfo.blockSizeID = LZ4F_max4MB;
      preferences.frameInfo.blockMode = LZ4F_blockIndependent;
      preferences.frameInfo.contentSize = input.size();
      const std::size_t bound = LZ4F_compressFrameBound(input.size(), &preferences);
      if (out.size() < bound) out.resize(bound);
      const std::size_t size = LZ4F_compressFrame(out.data(), out.size(), input.data(), input.size(), &preferences);
      if (LZ4F_isError(size)) throw RuntimeError(fmt::format("lz4 compression failed: {}", LZ4F_getErrorName(size)));
      return size;
    }
  }
  throw RuntimeError("compress_into: no compression requested");
}

ByteBuffer compress(Compression compression, int level, std::span<const std::byte> input) {
  if (compression == Compression::kNone) return {input.begin(), input.end()};
  ByteBuffer out;
  out.resize(compress_into(compression, level, input, out));
  return out;
}

ByteBuffer decompress(std::string_view compression, std::span<const std::byte> input, std::uint64_t uncompressed_size,
                      std::uint64_t max_bytes, const ParseContext& context, std::uint64_t chunk_offset) {
  if (uncompressed_size > max_bytes) {
    fail(context, chunk_offset,
         fmt::format("Chunk: uncompressed size {} exceeds the reader's limit of {} bytes "
                     "(ReaderOptions::max_record_bytes)",
                     uncompressed_size, max_bytes));
  }
  if (compression.empty()) {
    if (input.size() != uncompressed_size) {
      fail(context, chunk_offset,
           fmt::format("Chunk: uncompressed chunk has {} record bytes but states uncompressed size {}", input.size(),
                       uncompressed_size));
    }
    return {input.begin(), input.end()};
  }
  if (input.empty()) {
    if (uncompressed_size != 0) {
      fail(context, chunk_offset,
           fmt::format("Chunk: no compressed data but uncompressed size {}", uncompressed_size));
    }
    return {};
  }
  // One byte beyond the stated size lets us detect data that decompresses to more than stated.
  const auto limit = static_cast<std::size_t>(uncompressed_size) + 1;
  ByteBuffer out;
  if (compression == "zstd") {
    out = decompress_zstd(input, limit, context, chunk_offset);
  } else if (compression == "lz4") {
    out = decompress_lz4(input, limit, context, chunk_offset);
  } else {
    fail(context, chunk_offset, fmt::format("Chunk: unsupported compression '{}'", compression),
         "vtb reads chunks compressed with \"zstd\", \"lz4\" or none");
  }
  if (out.size() != uncompressed_size) {
    fail(context, chunk_offset,
         fmt::format("Chunk: records decompress to {}{} bytes but the chunk states uncompressed size {}",
                     out.size() > uncompressed_size ? "more than " : "", std::min<std::uint64_t>(out.size(), uncompressed_size),
                     uncompressed_size));
  }
  return out;
}

}  // namespace vtb::mcap::detail
