#include "vtb/core/input_file.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>

#include "vtb/core/error.hpp"

namespace vtb {

namespace fs = std::filesystem;

namespace {

std::mutex& inputs_mutex() {
  static std::mutex m;
  return m;
}
std::vector<NotedInput>& inputs() {
  static std::vector<NotedInput> v;
  return v;
}

std::string size_text(std::uintmax_t bytes) {
  if (bytes >= (std::uintmax_t{1} << 20)) return fmt::format("{:.0f} MiB", static_cast<double>(bytes) / (1 << 20));
  return fmt::format("{} bytes", bytes);
}

}  // namespace

void note_input_file(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;
  const std::lock_guard lock(inputs_mutex());
  for (const auto& in : inputs()) {
    if (in.device == st.st_dev && in.inode == st.st_ino) return;
  }
  inputs().push_back({path, static_cast<std::uintmax_t>(st.st_dev), static_cast<std::uintmax_t>(st.st_ino)});
}

std::vector<NotedInput> noted_input_files() {
  const std::lock_guard lock(inputs_mutex());
  return inputs();
}

void clear_noted_input_files() {
  const std::lock_guard lock(inputs_mutex());
  inputs().clear();
}

std::optional<NotedInput> find_noted_input(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;  // a file that does not exist is no input
  const std::lock_guard lock(inputs_mutex());
  for (const auto& in : inputs()) {
    if (in.device == static_cast<std::uintmax_t>(st.st_dev) && in.inode == static_cast<std::uintmax_t>(st.st_ino)) {
      return in;
    }
  }
  return std::nullopt;
}

std::uintmax_t check_input_file(const fs::path& path, std::string_view what, std::uintmax_t max_bytes) {
  struct stat st {};
  if (path.empty()) throw InputError(fmt::format("the {} needs a file name", what));
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    throw InputError(fmt::format("cannot read the {}: {}", what, std::strerror(err)), SourceLocation{path.string()},
                     err == ENOENT ? "check the path" : "");
  }
  if (S_ISDIR(st.st_mode)) {
    throw InputError(fmt::format("cannot read the {}: it is a directory", what), SourceLocation{path.string()},
                     "give a file");
  }
  if (!S_ISREG(st.st_mode)) {
    throw InputError(fmt::format("cannot read the {}: it is not a regular file (a device, pipe or socket)", what),
                     SourceLocation{path.string()}, "give a file; to read a stream, save it to a file first");
  }
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes) {
    throw InputError(fmt::format("the {} is {}, more than the {} a {} may have", what, size_text(size),
                                 size_text(max_bytes), what),
                     SourceLocation{path.string()});
  }
  note_input_file(path);
  return size;
}

std::string read_input_file(const fs::path& path, std::string_view what, std::uintmax_t max_bytes) {
  const std::uintmax_t size = check_input_file(path, what, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot open the {}: {}", what, std::strerror(errno)), SourceLocation{path.string()});
  std::string text;
  text.resize(static_cast<std::size_t>(size));
  in.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw InputError(fmt::format("reading the {} failed", what), SourceLocation{path.string()});
  return text;
}

}  // namespace vtb
