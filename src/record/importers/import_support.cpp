#include "import_support.hpp"

#include <bzlib.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

#include "vtb/core/excerpt.hpp"
#include "vtb/core/input_file.hpp"

namespace vtb::record {

using nlohmann::json;

// ---- ImportSummary / ImportOptions ----------------------------------------------------------------

std::uint64_t ImportSummary::message_total() const {
  std::uint64_t n = 0;
  for (const auto& [topic, count] : messages) n += count;
  return n;
}

std::uint64_t ImportSummary::skipped_total() const {
  std::uint64_t n = 0;
  for (const auto& [reason, count] : skipped) n += count;
  return n;
}

json ImportSummary::to_json() const {
  return json{{"format", format},
              {"output", output.string()},
              {"source_files", source_files},
              {"messages", messages},
              {"skipped", skipped},
              {"counters", counters},
              {"attachments", attachments},
              {"warnings", warnings},
              {"lines", lines},
              {"out_of_order", out_of_order},
              {"start_time_ns", start_time},
              {"end_time_ns", end_time},
              {"duration_s", ns_to_seconds(end_time - start_time)},
              {"wall_time_s", wall_time_s}};
}

std::string ImportSummary::report() const {
  std::string text = fmt::format("imported {} ({} data lines) into {} in {:.1f} s\n", format, lines, output.string(),
                                 wall_time_s);
  for (const auto& [topic, count] : messages) text += fmt::format("  {:<22} {:>9} messages\n", topic, count);
  for (const auto& name : attachments) text += fmt::format("  attachment {}\n", name);
  text += fmt::format("  time {:.3f} .. {:.3f} s ({:.1f} s)\n", ns_to_seconds(start_time), ns_to_seconds(end_time),
                      ns_to_seconds(end_time - start_time));
  if (out_of_order > 0) {
    text += fmt::format("  {} samples stamped before their topic's previous sample (kept; the reader sorts them)\n",
                        out_of_order);
  }
  for (const auto& [name, count] : counters) text += fmt::format("  {}: {}\n", name, count);
  for (const auto& w : warnings) {
    text += "  warning: ";
    text += w;
    text += '\n';
  }
  if (skipped.empty()) {
    text += "  skipped lines: none\n";
  } else {
    text += fmt::format("  skipped lines: {}\n", skipped_total());
    for (const auto& [reason, count] : skipped) text += fmt::format("    {:>7}  {}\n", count, reason);
  }
  return text;
}

void ImportOptions::validate() const {
  if (output.empty()) throw InputError("import: the output file (-o FILE.mcap) is required");
  if (!(time_tolerance_s >= 0.0) || !std::isfinite(time_tolerance_s)) {
    throw InputError(fmt::format("import: time tolerance must be >= 0 s (got {})", time_tolerance_s));
  }
  writer.validate();
}

namespace detail {

// ---- LineSource -----------------------------------------------------------------------------------

struct LineSource::Bz2 {
  bz_stream stream{};
  bool open = false;
  std::array<char, 1 << 16> in{};
  bool in_eof = false;

  ~Bz2() {
    if (open) BZ2_bzDecompressEnd(&stream);
  }
};

void require_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(fmt::format("{}: no such file", path.string()));
  (void)check_input_file(path, "data file", kMaxDataFileBytes);
}

std::string safe_text(std::string_view text) {
  const bool plain = is_valid_utf8(text) && std::none_of(text.begin(), text.end(), [](char c) {
    return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  });
  return plain ? std::string(text) : escape_excerpt(text, 1000);
}

LineSource::LineSource(const std::filesystem::path& path) : name_(path.string()) {
  require_file(path);
  file_ = std::fopen(name_.c_str(), "rb");
  if (file_ == nullptr) throw InputError(fmt::format("{}: cannot open the file for reading", name_));
  std::error_code ec;
  file_bytes_ = std::filesystem::file_size(path, ec);
  if (path.extension() == ".bz2") {
    bz2_ = std::make_unique<Bz2>();
    if (BZ2_bzDecompressInit(&bz2_->stream, 0, 0) != BZ_OK) {
      throw RuntimeError(fmt::format("{}: cannot initialise the bzip2 decoder", name_));
    }
    bz2_->open = true;
  }
}

LineSource::~LineSource() {
  if (file_ != nullptr) std::fclose(file_);
}

double LineSource::fraction() const {
  if (file_bytes_ == 0) return 1.0;
  return std::min(1.0, static_cast<double>(consumed_) / static_cast<double>(file_bytes_));
}

bool LineSource::fill() {
  if (eof_) return false;
  // Keep the unread tail, then append.
  buffer_.erase(0, pos_);
  pos_ = 0;
  constexpr std::size_t kChunk = 1 << 16;
  if (!bz2_) {
    const std::size_t old = buffer_.size();
    buffer_.resize(old + kChunk);
    const std::size_t n = std::fread(buffer_.data() + old, 1, kChunk, file_);
    buffer_.resize(old + n);
    consumed_ += n;
    if (n == 0) {
      if (std::ferror(file_) != 0) throw InputError(fmt::format("{}: read error", name_));
      eof_ = true;
      return false;
    }
    return true;
  }
  Bz2& z = *bz2_;
  for (;;) {
    if (z.stream.avail_in == 0 && !z.in_eof) {
      const std::size_t n = std::fread(z.in.data(), 1, z.in.size(), file_);
      consumed_ += n;
      if (n == 0) {
        if (std::ferror(file_) != 0) throw InputError(fmt::format("{}: read error", name_));
        z.in_eof = true;
      }
      z.stream.next_in = z.in.data();
      z.stream.avail_in = static_cast<unsigned>(n);
    }
    if (z.stream.avail_in == 0 && z.in_eof) {
      if (!z.open) {
        eof_ = true;
        return false;
      }
      throw InputError(fmt::format("{}: the bzip2 stream is truncated", name_));
    }
    if (!z.open) {
      // A further bzip2 stream (concatenated .bz2 files).
      if (BZ2_bzDecompressInit(&z.stream, 0, 0) != BZ_OK) {
        throw RuntimeError(fmt::format("{}: cannot initialise the bzip2 decoder", name_));
      }
      z.open = true;
    }
    const std::size_t old = buffer_.size();
    buffer_.resize(old + kChunk);
    z.stream.next_out = buffer_.data() + old;
    z.stream.avail_out = static_cast<unsigned>(kChunk);
    const int rc = BZ2_bzDecompress(&z.stream);
    buffer_.resize(old + (kChunk - z.stream.avail_out));
    if (rc == BZ_STREAM_END) {
      BZ2_bzDecompressEnd(&z.stream);
      z.open = false;
      // Remaining input (another stream) is kept in next_in/avail_in.
    } else if (rc != BZ_OK) {
      throw InputError(fmt::format("{}: not a valid bzip2 file (libbz2 error {})", name_, rc));
    }
    if (buffer_.size() > old) return true;
  }
}

bool LineSource::next(std::string& line) {
  std::size_t searched = pos_;
  for (;;) {
    const std::size_t end = buffer_.find('\n', searched);
    if (end != std::string::npos) {
      line.assign(buffer_, pos_, end - pos_);
      pos_ = end + 1;
      break;
    }
    if (buffer_.size() - pos_ > kMaxLineBytes) {
      throw InputError(fmt::format("a line longer than {} MiB (is this a text file of the data set?)", kMaxLineBytes >> 20),
                       SourceLocation{name_, line_ + 1, 0});
    }
    searched = buffer_.size() - pos_;  // fill() moves the unread tail to the front
    if (!fill()) {
      if (pos_ >= buffer_.size()) return false;
      line.assign(buffer_, pos_, std::string::npos);
      pos_ = buffer_.size();
      break;
    }
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  ++line_;
  return true;
}

bool LineSource::next_data(std::string& line) {
  while (next(line)) {
    if (is_blank_or_comment(line)) continue;
    return true;
  }
  return false;
}

// ---- ImportSink -----------------------------------------------------------------------------------

namespace {

const ImportOptions& validated(const ImportOptions& options) {
  options.validate();
  return options;
}

}  // namespace

ImportSink::ImportSink(const ImportOptions& options, std::string format)
    : options_(validated(options)), output_(options_.output, "recording"), started_(std::chrono::steady_clock::now()) {
  summary_.format = std::move(format);
  summary_.output = options_.output;
  writer_ = std::make_unique<RecordingWriter>(output_.temp_path(), options_.writer);
}

ImportSink::~ImportSink() {
  if (finished_) return;
  try {
    writer_.reset();
  } catch (...) {  // NOLINT(bugprone-empty-catch): output_ removes the temporary file anyway
  }
}

std::size_t ImportSink::add_topic_of(const std::string& topic, const PayloadType& type, std::string frame,
                                     OutputRole role) {
  Topic t;
  t.name = topic;
  t.frame = Frame(frame);
  TopicInfo info;
  info.role = role;
  t.handle = writer_->add_topic(topic, type, info);
  topics_.push_back(std::move(t));
  summary_.messages[topic] = 0;
  return topics_.size() - 1;
}

void ImportSink::check_time(std::size_t topic, TimeNs stamp, const SourceLocation& where) {
  Topic& t = topics_.at(topic);
  if (!t.any || stamp >= t.last) return;
  const double back_s = ns_to_seconds(t.last - stamp);
  if (back_s > options_.time_tolerance_s) {
    throw InputError(fmt::format("time goes backwards by {:.6f} s on {} (from {:.6f} to {:.6f} s; tolerance {} s)",
                                 back_s, t.name, ns_to_seconds(t.last), ns_to_seconds(stamp),
                                 options_.time_tolerance_s),
                     where, "raise --time-tolerance if the file is known to be out of order");
  }
  ++summary_.out_of_order;
}

void ImportSink::count(Topic& topic, TimeNs stamp) {
  if (!topic.any || stamp > topic.last) topic.last = stamp;
  topic.any = true;
  ++topic.count;
  ++summary_.messages[topic.name];
  if (!any_message_) {
    summary_.start_time = summary_.end_time = stamp;
    any_message_ = true;
  } else {
    summary_.start_time = std::min(summary_.start_time, stamp);
    summary_.end_time = std::max(summary_.end_time, stamp);
  }
}

void ImportSink::line_read(const LineSource& source) {
  ++summary_.lines;
  if (options_.progress && options_.progress_every_lines != 0 && summary_.lines % options_.progress_every_lines == 0) {
    options_.progress(summary_.lines, source.fraction());
  }
}

void ImportSink::attach(const std::string& name, const std::string& media_type, std::string_view data) {
  writer_->write_attachment(name, media_type, data);
  summary_.attachments.push_back(name);
}

void ImportSink::metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  writer_->write_metadata(name, values);
}

void ImportSink::frames(const std::vector<FrameLink>& links) {
  FrameTree tree;
  for (FrameLink l : links) {
    l.declared_by = "import";
    tree.add(std::move(l));
  }
  writer_->write_frames(tree);
}

ImportSummary ImportSink::finish(const json& details) {
  summary_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  std::map<std::string, std::string> meta;
  meta["format"] = summary_.format;
  meta["source_files"] = json(summary_.source_files).dump();
  meta["options"] = details.dump();
  meta["messages"] = json(summary_.messages).dump();
  meta["skipped"] = json(summary_.skipped).dump();
  meta["counters"] = json(summary_.counters).dump();
  if (!summary_.warnings.empty()) meta["warnings"] = json(summary_.warnings).dump();
  meta["lines"] = std::to_string(summary_.lines);
  meta["out_of_order"] = std::to_string(summary_.out_of_order);
  for (const auto& [key, value] : details.items()) {
    if (value.is_primitive()) meta[key] = value.is_string() ? value.get<std::string>() : value.dump();
  }
  writer_->write_metadata("vtb.import", meta);
  writer_->close();
  writer_.reset();
  output_.commit();
  finished_ = true;
  if (options_.progress && options_.progress_every_lines != 0) options_.progress(summary_.lines, 1.0);
  return summary_;
}

}  // namespace detail
}  // namespace vtb::record
