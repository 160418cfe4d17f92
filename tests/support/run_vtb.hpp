#pragma once
// Running the `vtb` command (or any shell command) from an end-to-end test.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace vtb::test {

struct Result {
  int status = -1;     ///< exit status; -1 if the command did not exit normally
  std::string output;  ///< stdout and stderr together
};

/// Runs `command` through the shell with stderr merged into stdout.
inline Result run_shell(const std::string& command) {
  Result r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 65536> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) r.output.append(buffer.data(), n);
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

/// Runs the vtb binary under test with `args`.
inline Result vtb(const std::string& args) { return run_shell(std::string(VTB_EXECUTABLE) + " " + args); }

/// An empty scratch directory build/test-output/NAME (created when `create`).
inline std::filesystem::path scratch(const std::string& name, bool create = false) {
  const std::filesystem::path dir = std::filesystem::path(VTB_BINARY_DIR) / "test-output" / name;
  std::filesystem::remove_all(dir);
  if (create) std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace vtb::test
