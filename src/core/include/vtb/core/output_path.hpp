#pragma once
// Output paths. Every command that writes follows one rule:
// - an output path that cannot be used (a file where a folder has to be, a folder where the file
//   has to be, a folder that cannot be written) is bad input — InputError, exit status 2 —
//   reported before anything is written;
// - an output that is one of the command's inputs (the same file through symlinks, `..` or a hard
//   link: see input_file.hpp) is refused the same way;
// - a file is written to a temporary file beside it (OutputFile) and renamed into place only when
//   it is complete, so a failed or killed command never leaves a half-written file under the
//   output's name and never destroys what was there; the parent folders are created.

#include <filesystem>
#include <string>
#include <string_view>

namespace vtb {

/// Throws InputError when `dir` cannot be (or become) a writable directory. Creates nothing.
/// `what` names it in the message ("output directory").
void check_output_directory(const std::filesystem::path& dir, std::string_view what = "output directory");
/// check_output_directory, then creates `dir` and its missing parents.
void make_output_directory(const std::filesystem::path& dir, std::string_view what = "output directory");

/// Throws InputError when `file` cannot be written: it is a directory, an existing file is not
/// writable, it is an input of this process, or its folder cannot be (or become) a writable
/// directory. Creates nothing.
void check_output_file(const std::filesystem::path& file, std::string_view what = "output file");
/// check_output_file, then creates the missing parent folders of `file`.
void make_output_file_parents(const std::filesystem::path& file, std::string_view what = "output file");

/// A file written under a temporary name in its destination folder ("NAME.partial-PID") and
/// renamed to its destination by commit(). Until then the destination is untouched; the
/// destructor removes the temporary file unless it was committed or kept (keep_partial), so a
/// failure leaves what was there before.
class OutputFile {
 public:
  /// make_output_file_parents(destination, what) and the temporary name; creates no file.
  explicit OutputFile(std::filesystem::path destination, std::string_view what = "output file");
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&&) = delete;
  ~OutputFile();

  /// The destination.
  [[nodiscard]] const std::filesystem::path& path() const { return destination_; }
  /// Where to write until commit().
  [[nodiscard]] const std::filesystem::path& temp_path() const { return temp_; }

  /// Renames the temporary file to the destination (checking once more that the destination is no
  /// input: an input read after the constructor counts too). Throws RuntimeError if that fails.
  void commit();
  /// Leaves the temporary file where it is (a partial recording worth keeping) and returns its path.
  std::filesystem::path keep_partial();

 private:
  std::filesystem::path destination_;
  std::filesystem::path temp_;
  std::string what_;
  bool done_ = false;
};

/// Writes `content` to `file` through an OutputFile.
void write_output_file(const std::filesystem::path& file, std::string_view content,
                       std::string_view what = "output file");

}  // namespace vtb
