#include "vtb/core/output_path.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <system_error>

#include "vtb/core/error.hpp"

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

}  // namespace vtb
