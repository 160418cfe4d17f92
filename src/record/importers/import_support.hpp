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
#include "vtb/record/importers.hpp"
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

/// Whitespace-separated fields of a line.
[[nodiscard]] std::vector<std::string_view> split_fields(std::string_view line);

/// Throws InputError at `where` unless `fields` has exactly `expected` entries.
void expect_fields(const std::vector<std::string_view>& fields, std::size_t expected, const SourceLocation& where,
                   std::string_view what);
[[nodiscard]] double parse_number(std::string_view text, const SourceLocation& where, std::string_view column);
[[nodiscard]] long long parse_integer(std::string_view text, const SourceLocation& where, std::string_view column);
/// Decimal seconds ("1248444187.156") to ns, exactly (rounded half up at the ns digit). Times
/// must not be negative.
[[nodiscard]] TimeNs parse_time_ns(std::string_view text, const SourceLocation& where, std::string_view column);

/// Throws InputError naming `path` if it is not a readable regular file.
void require_file(const std::filesystem::path& path);

/// Writes the recording of one import and keeps its summary. If destroyed before finish() (an
/// exception), the partial output file is removed.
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

  void add_source(const std::filesystem::path& path) { summary_.source_files.push_back(path.string()); }
  void skip(const std::string& reason) { ++summary_.skipped[reason]; }
  void count(const std::string& counter, std::uint64_t n = 1) { summary_.counters[counter] += n; }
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
  std::unique_ptr<RecordingWriter> writer_;
  std::vector<Topic> topics_;
  bool any_message_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace vtb::record::detail
