#include "vtb/core/output_path.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <system_error>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"

namespace vtb {

namespace fs = std::filesystem;

namespace {

bool writable(const fs::path& p) { return ::access(p.c_str(), W_OK | X_OK) == 0; }

/// The nearest existing ancestor of `p` ("." for a relative path with none).
fs::path existing_ancestor(const fs::path& p) {
  fs::path at = p;
  std::error_code ec;
  while (!at.empty() && !fs::exists(at, ec)) at = at.parent_path();
  return at.empty() ? fs::path(".") : at;
}

}  // namespace

void check_output_directory(const fs::path& dir, std::string_view what) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw InputError(fmt::format("cannot use {} as the {}: it is a file, not a directory", dir.string(), what));
    }
    if (!writable(dir)) throw InputError(fmt::format("cannot write into the {} {}: permission denied", what, dir.string()));
    return;
  }
  const fs::path ancestor = existing_ancestor(dir.parent_path());
  if (!fs::is_directory(ancestor, ec)) {
    throw InputError(fmt::format("cannot create the {} {}: {} is a file, not a directory", what, dir.string(),
                                 ancestor.string()));
  }
  if (!writable(ancestor)) {
    throw InputError(fmt::format("cannot create the {} {}: {} is not writable", what, dir.string(), ancestor.string()));
  }
}

void make_output_directory(const fs::path& dir, std::string_view what) {
  check_output_directory(dir, what);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("cannot create the {} {}: {}", what, dir.string(), ec.message()));
}

void check_output_file(const fs::path& file, std::string_view what) {
  std::error_code ec;
  if (file.empty()) throw InputError(fmt::format("the {} needs a file name", what));
  if (fs::is_directory(file, ec)) {
    throw InputError(fmt::format("cannot write the {} {}: it is a directory", what, file.string()), std::nullopt,
                     "give a file name");
  }
  if (const auto input = find_noted_input(file)) {
    const std::string same = input->path == file ? std::string() : fmt::format(" (the same file as {})", input->path.string());
    throw InputError(fmt::format("refusing to write the {} {}: it is an input of this command{}", what, file.string(), same),
                     std::nullopt, "choose another output path; the input is left as it is");
  }
  if (fs::exists(file, ec) && ::access(file.c_str(), W_OK) != 0) {
    throw InputError(fmt::format("cannot write the {} {}: permission denied", what, file.string()));
  }
  const fs::path parent = file.parent_path();
  if (!parent.empty()) check_output_directory(parent, fmt::format("folder of the {}", what));
}

void make_output_file_parents(const fs::path& file, std::string_view what) {
  check_output_file(file, what);
  const fs::path parent = file.parent_path();
  if (!parent.empty()) make_output_directory(parent, fmt::format("folder of the {}", what));
}

OutputFile::OutputFile(fs::path destination, std::string_view what)
    : destination_(std::move(destination)), what_(what) {
  make_output_file_parents(destination_, what_);
  fs::path name = destination_.filename();
  name += fmt::format(".partial-{}", ::getpid());
  temp_ = destination_.parent_path() / name;
  if (find_noted_input(temp_)) {  // an input that happens to carry our temporary name
    name += ".2";
    temp_ = destination_.parent_path() / name;
  }
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : destination_(std::move(other.destination_)), temp_(std::move(other.temp_)), what_(std::move(other.what_)),
      done_(other.done_) {
  other.done_ = true;
}

OutputFile::~OutputFile() {
  if (done_) return;
  std::error_code ec;
  fs::remove(temp_, ec);  // ours: the destination is untouched
}

void OutputFile::commit() {
  if (done_) throw RuntimeError(fmt::format("the {} {} was already committed", what_, destination_.string()));
  if (const auto input = find_noted_input(destination_)) {
    throw InputError(fmt::format("refusing to replace the {} {}: it is an input of this command", what_,
                                 destination_.string()),
                     std::nullopt, fmt::format("the output is kept as {}", keep_partial().string()));
  }
  std::error_code ec;
  fs::rename(temp_, destination_, ec);
  if (ec) {
    throw RuntimeError(fmt::format("cannot move the finished {} {} to {}: {}", what_, temp_.string(),
                                   destination_.string(), ec.message()));
  }
  done_ = true;
}

fs::path OutputFile::keep_partial() {
  done_ = true;
  return temp_;
}

void write_output_file(const fs::path& file, std::string_view content, std::string_view what) {
  OutputFile out(file, what);
  {
    std::ofstream stream(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!stream) throw RuntimeError(fmt::format("cannot write the {} {}", what, out.temp_path().string()));
    stream.write(content.data(), static_cast<std::streamsize>(content.size()));
    stream.flush();
    if (!stream) throw RuntimeError(fmt::format("writing the {} {} failed (disk full?)", what, out.temp_path().string()));
  }
  out.commit();
}

}  // namespace vtb
