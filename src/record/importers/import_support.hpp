#pragma once
// Internal helpers of the data-set importers: a line reader for plain and .bz2 text files, field
// parsing that names file and line, and the sink that writes samples, checks time order and keeps
// the summary.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/board/sample.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/record/importers.hpp"
#include "line_parsers.hpp"
#include "vtb/record/recording.hpp"

namespace vtb::record::detail {

/// Reads a text file line by line; `.bz2` files are decompressed on the fly. CR before LF is
/// stripped. Throws InputError naming the path if the file cannot be opened or decompressed.
class LineSource {
 public:
  explicit LineSource(const std::filesystem::path& path);
  ~LineSource();
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  /// The next line (any line: blank and comment lines too), or false at the end.
  bool next(std::string& line);
  /// The next line that is not blank and does not start with '#'.
  bool next_data(std::string& line);

  [[nodiscard]] int line_number() const { return line_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] SourceLocation where() const { return SourceLocation{name_, line_, 0}; }
  /// Fraction of the file consumed (by bytes read from disk).
  [[nodiscard]] double fraction() const;

 private:
  bool fill();

  std::string name_;
  std::FILE* file_ = nullptr;
  struct Bz2;
  std::unique_ptr<Bz2> bz2_;
  std::uint64_t file_bytes_ = 0;
  std::uint64_t consumed_ = 0;
  std::string buffer_;
  std::size_t pos_ = 0;
  bool eof_ = false;
  int line_ = 0;
};

/// Throws InputError naming `path` unless it is a regular file (of at most kMaxDataFileBytes);
/// notes it as an input of this process, so that no output can replace it.
void require_file(const std::filesystem::path& path);

/// Data files above this are refused (the largest logs these importers read are ~0.5 GB).
inline constexpr std::uintmax_t kMaxDataFileBytes = std::uintmax_t{16} << 30;

/// A name (a skip reason, a counter) that may hold bytes from the input, made safe for JSON and
/// terminals: itself if it is valid UTF-8 without control characters, else an escaped excerpt.
[[nodiscard]] std::string safe_text(std::string_view text);

/// Writes the recording of one import and keeps its summary. The recording is written to a
/// temporary file beside the output (vtb::OutputFile) and renamed into place by finish(); if the
/// sink is destroyed before (an exception), only that temporary file is removed: the output
/// path keeps what it held. Every input must have been noted (require_file) before the sink is
/// made: an output that is an input is refused (InputError).
class ImportSink {
 public:
  ImportSink(const ImportOptions& options, std::string format);
  ~ImportSink();
  ImportSink(const ImportSink&) = delete;
  ImportSink& operator=(const ImportSink&) = delete;

  template <Payload T>
  std::size_t add_topic(const std::string& topic, std::string frame, OutputRole role = OutputRole::kData) {
    return add_topic_of(topic, payload_type<T>(), std::move(frame), role);
  }

  /// Writes a sample; checks that it is not stamped more than the tolerance before the previous
  /// sample of its topic (InputError at `where` otherwise).
  template <Payload T>
  void write(std::size_t topic, TimeNs stamp, T value, const SourceLocation& where) {
    check_time(topic, stamp, where);
    Topic& t = topics_[topic];
    writer_->write(t.handle, make_sample(stamp, t.frame, std::move(value)));
    count(t, stamp);
  }

  void add_source(const std::filesystem::path& path) { summary_.source_files.push_back(safe_text(path.string())); }
  void skip(std::string_view reason) { ++summary_.skipped[safe_text(reason)]; }
  void count(std::string_view counter, std::uint64_t n = 1) { summary_.counters[safe_text(counter)] += n; }
  /// A warning for stderr: the input is legal but surely not what the user meant.
  void warn(std::string_view text) { summary_.warnings.push_back(safe_text(text)); }
  /// Counts a data line; reports progress now and then.
  void line_read(const LineSource& source);
  /// True once `max_lines` data lines of the main input were read.
  [[nodiscard]] bool line_limit_reached(std::uint64_t lines_of_file) const {
    return options_.max_lines != 0 && lines_of_file >= options_.max_lines;
  }

  void attach(const std::string& name, const std::string& media_type, std::string_view data);
  void metadata(const std::string& name, const std::map<std::string, std::string>& values);
  /// The fixed frames of the data (metadata "vtb.frames"); each link declared by "import".
  void frames(const std::vector<FrameLink>& links);

  /// Writes "vtb.import" (format, sources, `details`, counts) and closes the file.
  ImportSummary finish(const nlohmann::json& details);

  [[nodiscard]] const ImportSummary& summary() const { return summary_; }

 private:
  struct Topic {
    std::string name;
    Frame frame;
    std::size_t handle = 0;
    bool any = false;
    TimeNs last = 0;
    std::uint64_t count = 0;
  };
  std::size_t add_topic_of(const std::string& topic, const PayloadType& type, std::string frame, OutputRole role);
  void check_time(std::size_t topic, TimeNs stamp, const SourceLocation& where);
  void count(Topic& topic, TimeNs stamp);

  ImportOptions options_;
  ImportSummary summary_;
  OutputFile output_;
  std::unique_ptr<RecordingWriter> writer_;
  std::vector<Topic> topics_;
  bool any_message_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace vtb::record::detail
