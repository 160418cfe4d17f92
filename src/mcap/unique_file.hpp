#pragma once
// Internal: a std::FILE* owned by a unique_ptr (the writer's output, the reader's file source).

#include <cstdio>
#include <memory>

namespace vtb::mcap::detail {

struct FileCloser {
  void operator()(std::FILE* file) const noexcept { std::fclose(file); }
};
using UniqueFile = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace vtb::mcap::detail
