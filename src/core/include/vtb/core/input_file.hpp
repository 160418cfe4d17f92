#pragma once
// Input files. Every command that reads a user's file goes through one rule: the file must be a
// regular file (not a device, FIFO or directory: `vtb validate /dev/zero` must not read forever)
// no larger than a stated size, and it is noted as an input of this process, so that no output
// of the same command can replace it (see output_file.hpp).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vtb {

/// Sizes above which an input is refused as surely not what the user meant.
inline constexpr std::uintmax_t kMaxTextInputBytes = std::uintmax_t{256} << 20;  // scenarios, maps, tables: 256 MiB

/// Throws InputError unless `path` is an existing regular file (symlinks followed) of at most
/// `max_bytes` bytes; notes it as an input. `what` names it in messages ("scenario file").
/// Returns its size.
std::uintmax_t check_input_file(const std::filesystem::path& path, std::string_view what,
                                std::uintmax_t max_bytes = kMaxTextInputBytes);

/// check_input_file, then the whole file. Reading stops at `max_bytes` even if the file grows.
[[nodiscard]] std::string read_input_file(const std::filesystem::path& path, std::string_view what,
                                          std::uintmax_t max_bytes = kMaxTextInputBytes);

/// Notes `path` as an input of this process (for readers that open files themselves: MCAP
/// recordings, GDAL rasters, importer logs, folders of data sets). Unknown paths are ignored.
void note_input_file(const std::filesystem::path& path);

/// One noted input: its path as given, and what identifies the file (device and inode).
struct NotedInput {
  std::filesystem::path path;
  std::uintmax_t device = 0;
  std::uintmax_t inode = 0;
};
/// The inputs noted so far (for messages and tests).
[[nodiscard]] std::vector<NotedInput> noted_input_files();
/// Forgets every noted input (for tests and for long-lived processes between jobs).
void clear_noted_input_files();

/// The inputs of one command (a run, an import, a recovery): the noted inputs are forgotten when
/// it starts and when it ends, so that in one process (tests, a server) the output of one command
/// may be the input of the next and then be written again by a third. Commands in one process run
/// one after another, not at the same time.
class CommandInputs {
 public:
  CommandInputs() { clear_noted_input_files(); }
  ~CommandInputs() { clear_noted_input_files(); }
  CommandInputs(const CommandInputs&) = delete;
  CommandInputs& operator=(const CommandInputs&) = delete;
};

/// The noted input that `path` is (the same file through symlinks, `..` or a hard link), if any.
[[nodiscard]] std::optional<NotedInput> find_noted_input(const std::filesystem::path& path);

}  // namespace vtb
