#include "byte_source.hpp"

#include <cstring>
#include <limits>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "unique_file.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"

namespace vtb::mcap::detail {

namespace {

class FileSource final : public ByteSource {
 public:
  FileSource(UniqueFile file, std::uint64_t size, std::string name)
      : file_(std::move(file)), size_(size), name_(std::move(name)) {}

  [[nodiscard]] std::uint64_t size() const override { return size_; }
  [[nodiscard]] const std::string& name() const override { return name_; }

  void read(std::uint64_t offset, std::span<std::byte> out) override {
    if (out.empty()) return;
    if (offset > static_cast<std::uint64_t>(std::numeric_limits<off_t>::max()) ||
        ::fseeko(file_.get(), static_cast<off_t>(offset), SEEK_SET) != 0 ||
        std::fread(out.data(), 1, out.size(), file_.get()) != out.size()) {
      throw InputError(fmt::format("could not read {} bytes at byte offset {} (was the file truncated while "
                                   "being read?)",
                                   out.size(), offset),
                       SourceLocation{name_, 0, 0});
    }
  }

 private:
  UniqueFile file_;
  std::uint64_t size_;
  std::string name_;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(std::span<const std::byte> bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}

  [[nodiscard]] std::uint64_t size() const override { return bytes_.size(); }
  [[nodiscard]] const std::string& name() const override { return name_; }
  void read(std::uint64_t offset, std::span<std::byte> out) override {
    if (out.empty()) return;
    std::memcpy(out.data(), bytes_.data() + offset, out.size());
  }

 private:
  std::span<const std::byte> bytes_;
  std::string name_;
};

}  // namespace

std::unique_ptr<ByteSource> open_file_source(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status)) {
    throw InputError("MCAP file does not exist", SourceLocation{name, 0, 0});
  }
  // Refuses directories, devices and pipes, and notes the file as an input of this process, so
  // that no output of the same command can replace it (vtb/core/output_path.hpp).
  (void)check_input_file(path, "MCAP recording", std::numeric_limits<std::uintmax_t>::max());
  UniqueFile file(std::fopen(name.c_str(), "rb"));
  if (!file) throw InputError("cannot open MCAP file for reading", SourceLocation{name, 0, 0});
  if (::fseeko(file.get(), 0, SEEK_END) != 0) {
    throw InputError("cannot determine the file size", SourceLocation{name, 0, 0});
  }
  const off_t size = ::ftello(file.get());
  if (size < 0) throw InputError("cannot determine the file size", SourceLocation{name, 0, 0});
  return std::make_unique<FileSource>(std::move(file), static_cast<std::uint64_t>(size), name);
}

std::unique_ptr<ByteSource> memory_source(std::span<const std::byte> bytes, std::string name) {
  return std::make_unique<MemorySource>(bytes, std::move(name));
}

ByteBuffer read_range(ByteSource& source, std::uint64_t offset, std::uint64_t length, std::uint64_t max_bytes,
                      const ParseContext& context, std::string_view what) {
  const std::uint64_t size = source.size();
  if (offset > size || length > size - offset) {
    fail(context, offset,
         fmt::format("{} of {} bytes extends past the end of the file ({} bytes)", what, length, size),
         kRecoverHint);
  }
  if (length > max_bytes) {
    fail(context, offset,
         fmt::format("{} of {} bytes exceeds the reader's limit of {} bytes (ReaderOptions::max_record_bytes)",
                     what, length, max_bytes));
  }
  ByteBuffer buffer(static_cast<std::size_t>(length));
  source.read(offset, buffer);
  return buffer;
}

}  // namespace vtb::mcap::detail
