#pragma once
// Output paths. Every command that writes follows one rule: the parent folders of an output are
// created, and an output path that cannot be used (a file where a folder has to be, a folder where
// the file has to be, a folder that cannot be written) is bad input — InputError, exit status 2 —
// reported before anything is written.

#include <filesystem>
#include <string_view>

namespace vtb {

/// Throws InputError when `dir` cannot be (or become) a writable directory. Creates nothing.
/// `what` names it in the message ("output directory").
void check_output_directory(const std::filesystem::path& dir, std::string_view what = "output directory");
/// check_output_directory, then creates `dir` and its missing parents.
void make_output_directory(const std::filesystem::path& dir, std::string_view what = "output directory");

/// Throws InputError when `file` cannot be written: it is a directory, an existing file is not
/// writable, or its folder cannot be (or become) a writable directory. Creates nothing.
void check_output_file(const std::filesystem::path& file, std::string_view what = "output file");
/// check_output_file, then creates the missing parent folders of `file`.
void make_output_file_parents(const std::filesystem::path& file, std::string_view what = "output file");

}  // namespace vtb
