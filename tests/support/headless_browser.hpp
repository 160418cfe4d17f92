#pragma once
// Opening a page in headless Chromium from a test: the DOM after rendering, the browser's log
// (console messages and load errors) and a screenshot. Tests skip when Chromium is absent.

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "run_vtb.hpp"

namespace vtb::test {

/// The Chromium binary (env CHROMIUM, else chromium / chromium-browser on PATH), or nullopt.
inline std::optional<std::string> chromium_binary() {
  if (const char* env = std::getenv("CHROMIUM"); env && *env) return std::string(env);
  for (const char* name : {"chromium", "chromium-browser"}) {
    if (run_shell(std::string("command -v ") + name + " >/dev/null").status == 0) return std::string(name);
  }
  return std::nullopt;
}

struct RenderedPage {
  int status = -1;
  std::string dom;  ///< document.documentElement.outerHTML after rendering
  std::string log;  ///< Chromium's stderr with --enable-logging (console messages are "CONSOLE(...)")
};

/// Renders `page` (a local file) headless: DOM and log; with `screenshot`, also a PNG of the page.
inline RenderedPage render_page(const std::string& chromium, const std::filesystem::path& page,
                                const std::filesystem::path& scratch_dir,
                                const std::optional<std::filesystem::path>& screenshot = std::nullopt,
                                const std::string& window = "1240,2200") {
  const std::string common = chromium + " --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run"
                             " --user-data-dir=" + (scratch_dir / "chromium-profile").string() +
                             " --enable-logging=stderr --v=0 --virtual-time-budget=5000 --window-size=" + window;
  const std::string url = "file://" + std::filesystem::absolute(page).string();
  RenderedPage r;
  const auto dom_file = scratch_dir / "dom.html";
  const auto log_file = scratch_dir / "chromium.log";
  r.status = run_shell(common + " --dump-dom '" + url + "' > '" + dom_file.string() + "' 2> '" + log_file.string() + "'").status;
  r.dom = run_shell("cat '" + dom_file.string() + "'").output;
  r.log = run_shell("cat '" + log_file.string() + "'").output;
  if (screenshot) run_shell(common + " --screenshot='" + screenshot->string() + "' '" + url + "' >/dev/null 2>&1");
  return r;
}

/// Counts occurrences of `what` in `text`.
inline std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace vtb::test
