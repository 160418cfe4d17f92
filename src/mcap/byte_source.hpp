#pragma once
// Internal: the random-access bytes the readers read from (a file or a memory buffer).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "parse.hpp"
#include "vtb/mcap/records.hpp"

namespace vtb::mcap::detail {

/// Random-access bytes the readers read from: a file or a memory buffer.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  /// Fills `out` from `offset`; the caller has checked offset + out.size() <= size().
  virtual void read(std::uint64_t offset, std::span<std::byte> out) = 0;
  [[nodiscard]] virtual const std::string& name() const = 0;
};

/// Opens a file for reading; throws vtb::InputError if it does not exist or cannot be read.
[[nodiscard]] std::unique_ptr<ByteSource> open_file_source(const std::filesystem::path& path);
/// Reads from caller-owned memory, which must outlive the source.
[[nodiscard]] std::unique_ptr<ByteSource> memory_source(std::span<const std::byte> bytes, std::string name);

/// Reads `length` bytes at `offset` into a new buffer after checking the range against the source
/// size and `max_bytes` (so a hostile length never causes a large allocation).
[[nodiscard]] ByteBuffer read_range(ByteSource& source, std::uint64_t offset, std::uint64_t length,
                                    std::uint64_t max_bytes, const ParseContext& context,
                                    std::string_view what);

}  // namespace vtb::mcap::detail
