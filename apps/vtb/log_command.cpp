// vtb log info | cat | recover.

#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "modules.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/mcap/reader.hpp"

namespace vtb::app {

using nlohmann::json;

namespace {

std::string compression_name(const std::string& c) { return c.empty() ? "none" : c; }

json info_json(const std::string& path) {
  const mcap::FileSummary s = mcap::read_summary(path);
  json channels = json::array();
  for (const auto& [id, c] : s.channels) {
    channels.push_back({{"id", id},
                        {"topic", c.channel.topic},
                        {"schema", c.schema_name},
                        {"message_encoding", c.channel.message_encoding},
                        {"message_count", c.message_count}});
  }
  json compressions = json::array();
  for (const auto& c : s.compressions) compressions.push_back(compression_name(c));
  json metadata = json::array();
  for (const auto& m : s.metadata) metadata.push_back(m.name);
  json attachments = json::array();
  for (const auto& a : s.attachments) attachments.push_back({{"name", a.name}, {"media_type", a.media_type}, {"bytes", a.data_size}});
  json damage = json::array();
  for (const auto& d : s.damage) {
    damage.push_back({{"offset", d.offset}, {"length", d.length}, {"kind", d.chunk ? "corrupt chunk" : "unreadable bytes"},
                      {"reason", d.reason}});
  }
  return json{{"file", path},
              {"profile", s.header.profile},
              {"library", s.header.library},
              {"message_count", s.message_count},
              {"start_time_ns", s.message_start_time},
              {"end_time_ns", s.message_end_time},
              {"duration_s", static_cast<double>(s.message_end_time - s.message_start_time) * 1e-9},
              {"chunk_count", s.chunk_count},
              {"compressions", compressions},
              {"indexed", s.from_index},
              {"truncated", s.truncated},
              {"corrupt", s.corrupt},
              {"damaged_ranges", s.damaged_ranges},
              {"damaged_bytes", s.damaged_bytes},
              {"damage", damage},
              {"index_problem", s.index_problem},
              {"channels", channels},
              {"metadata", metadata},
              {"attachments", attachments}};
}

void print_info(const json& j) {
  fmt::print("file:        {}\n", j["file"].get<std::string>());
  fmt::print("profile:     {}   library: {}\n", j["profile"].get<std::string>(), j["library"].get<std::string>());
  fmt::print("messages:    {}\n", j["message_count"].get<std::uint64_t>());
  fmt::print("time:        {:.9f} .. {:.9f} s ({:.3f} s)\n", j["start_time_ns"].get<double>() * 1e-9,
             j["end_time_ns"].get<double>() * 1e-9, j["duration_s"].get<double>());
  std::string comp;
  for (const auto& c : j["compressions"]) comp += (comp.empty() ? "" : ", ") + c.get<std::string>();
  fmt::print("chunks:      {} ({})\n", j["chunk_count"].get<std::uint64_t>(), comp.empty() ? "-" : comp);
  fmt::print("channels:\n");
  for (const auto& c : j["channels"]) {
    fmt::print("  {:>3}  {:<36} {:>9} msgs  {}\n", c["id"].get<int>(), c["topic"].get<std::string>(),
               c["message_count"].get<std::uint64_t>(), c["schema"].get<std::string>());
  }
  if (!j["metadata"].empty()) {
    std::string names;
    for (const auto& m : j["metadata"]) names += (names.empty() ? "" : ", ") + m.get<std::string>();
    fmt::print("metadata:    {}\n", names);
  }
  for (const auto& a : j["attachments"]) {
    fmt::print("attachment:  {} ({}, {} bytes)\n", a["name"].get<std::string>(), a["media_type"].get<std::string>(),
               a["bytes"].get<std::uint64_t>());
  }
}

std::string recover_hint(const std::string& file) {
  return fmt::format("`vtb log recover {} FIXED.mcap` writes the intact part to a valid file", file);
}

/// What is wrong with a recording, one warning line each, on stderr: a bad summary section,
/// damaged records (with the first offsets), a truncated end.
void warn_about_damage(const std::string& file, const json& j) {
  if (!j["index_problem"].get<std::string>().empty()) {
    fmt::print(stderr,
               "{}: warning: the summary section is damaged ({}); the figures above were rebuilt by reading the "
               "whole file; {}\n",
               file, j["index_problem"].get<std::string>(), recover_hint(file));
  }
  if (j["corrupt"].get<bool>()) {
    const auto ranges = j["damaged_ranges"].get<std::uint64_t>();
    fmt::print(stderr, "{}: warning: the file is corrupt: {} damaged range{} ({} bytes) skipped; the figures above count "
               "only the intact records; {}\n", file, ranges, ranges == 1 ? "" : "s", j["damaged_bytes"].get<std::uint64_t>(),
               recover_hint(file));
    int shown = 0;
    for (const auto& d : j["damage"]) {
      if (++shown > 5) break;
      fmt::print(stderr, "{}:   {} at byte offset {} ({} bytes): {}\n", file, d["kind"].get<std::string>(),
                 d["offset"].get<std::uint64_t>(), d["length"].get<std::uint64_t>(), d["reason"].get<std::string>());
    }
  }
  if (j["truncated"].get<bool>()) {
    fmt::print(stderr, "{}: warning: the file is truncated (it ends inside a record or before its footer: a recording "
               "cut short); {}\n", file, recover_hint(file));
  }
}

/// One JSON line per message.
void print_message(const mcap::Channel& channel, const mcap::Message& m, std::string& line) {
  line = "{\"topic\":" + json(channel.topic).dump() + ",\"log_time_ns\":" + std::to_string(m.log_time) +
         ",\"sequence\":" + std::to_string(m.sequence) + ",\"message\":";
  if (channel.message_encoding == "json") {
    line += m.data_as_string();
  } else {
    line += json(fmt::format("<{} bytes of {}>", m.data.size(), channel.message_encoding)).dump();
  }
  line += "}\n";
  std::fwrite(line.data(), 1, line.size(), stdout);
}

void check_topics(const std::string& file, const mcap::FileSummary& summary, const std::vector<std::string>& topics) {
  for (const auto& t : topics) {
    bool known = false;
    for (const auto& [id, c] : summary.channels) known = known || c.channel.topic == t;
    if (!known) throw InputError(fmt::format("{}: no topic '{}' (see `vtb log info`)", file, t));
  }
}

/// A file without a usable index (truncated: the recording process was killed): its messages in
/// file order, up to the last complete record, with a note on stderr.
void cat_streamed(const std::string& file, const std::vector<std::string>& topics) {
  const mcap::FileSummary summary = mcap::read_summary(file);
  check_topics(file, summary, topics);
  mcap::StreamReaderOptions options;
  options.allow_truncation = true;
  options.resync = true;
  auto reader = mcap::StreamReader::open(file, options);
  std::string line;
  std::uint64_t printed = 0;
  while (auto m = reader.next_message()) {
    const mcap::Channel& channel = reader.channels().at(m->channel_id);
    if (!topics.empty() && std::find(topics.begin(), topics.end(), channel.topic) == topics.end()) continue;
    print_message(channel, *m, line);
    ++printed;
  }
  std::fflush(stdout);
  const mcap::StreamStatus& status = reader.status();
  if (status.corrupt) {
    // Damage is bad input (exit status 2), even though the intact records were printed.
    const std::string first = status.damage.empty() ? status.stop_reason : status.damage.front().reason;
    throw InputError(fmt::format("the recording is corrupt: {} damaged range{} skipped (first: {}); {} intact messages "
                                 "printed in file order",
                                 status.damaged_ranges, status.damaged_ranges == 1 ? "" : "s", first, printed),
                     SourceLocation{file, 0, 0}, recover_hint(file));
  }
  std::string note = status.truncated ? status.stop_reason : std::string("no index");
  if (status.truncated) {
    note += "; ";
    note += recover_hint(file);
  }
  fmt::print(stderr, "{}: not a finished recording ({}); {} messages printed in file order\n", file, note, printed);
}

void cat_recording(const std::string& file, const std::vector<std::string>& topics) {
  std::optional<mcap::IndexedReader> reader;
  try {
    reader.emplace(mcap::IndexedReader::open(file));
  } catch (const InputError& indexed_error) {
    try {
      cat_streamed(file, topics);
      return;
    } catch (const InputError&) {
      // Not even the start of the file reads as MCAP: refuse with the first reader's diagnosis.
      throw InputError(indexed_error.message(), indexed_error.where(), recover_hint(file));
    }
  }
  check_topics(file, reader->summary(), topics);
  mcap::MessageFilter filter;
  filter.topics = topics;
  auto cursor = reader->messages(filter);
  std::string line;
  while (auto m = cursor.next()) print_message(reader->channel(m->channel_id), *m, line);
}

}  // namespace

void add_log_command(CLI::App& app) {
  CLI::App* log = app.add_subcommand("log", "inspect and repair recordings (MCAP)");
  log->require_subcommand(1);

  auto info_file = std::make_shared<std::string>();
  auto info_as_json = std::make_shared<bool>(false);
  CLI::App* info = log->add_subcommand("info", "channels, schemas, message counts, time range, compression");
  info->add_option("FILE", *info_file, "the recording")->required();
  info->add_flag("--json", *info_as_json, "print as JSON");
  info->callback([info_file, info_as_json] {
    const json j = info_json(*info_file);
    if (*info_as_json) {
      std::cout << j.dump(2) << "\n";  // says it all: truncated, corrupt, damage, index_problem
      return;
    }
    print_info(j);
    std::fflush(stdout);
    warn_about_damage(*info_file, j);
  });

  auto cat_file = std::make_shared<std::string>();
  auto cat_topics = std::make_shared<std::vector<std::string>>();
  CLI::App* cat = log->add_subcommand("cat", "one JSON line per message, in log-time order");
  cat->add_option("FILE", *cat_file, "the recording")->required();
  cat->add_option("--topic", *cat_topics, "only this topic (repeatable)");
  cat->callback([cat_file, cat_topics] { cat_recording(*cat_file, *cat_topics); });

  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* recover = log->add_subcommand("recover", "rewrite a truncated or damaged recording into a valid, indexed one");
  recover->add_option("IN", *in, "the damaged recording")->required();
  recover->add_option("OUT", *out, "the repaired recording to write")->required();
  recover->callback([in, out] {
    make_output_file_parents(*out, "repaired recording");
    const auto r = mcap::recover(*in, *out);
    std::string lost;
    if (r.messages_lost_exact) {
      lost = fmt::format("{} of the input's {} messages lost", r.messages_lost, *r.input_message_count);
    } else if (r.messages_lost > 0) {
      lost = fmt::format("at least {} messages lost (the input's summary is unreadable)", r.messages_lost);
    } else if (r.input_was_corrupt || r.input_was_truncated) {
      lost = "how many messages were lost is unknown (the input has no readable summary)";
    } else {
      lost = "no message lost";
    }
    std::string stopped;
    if (!r.stop_reason.empty()) {
      stopped = "; stopped: ";
      stopped += r.stop_reason;
    }
    fmt::print("{}: {} messages in {} chunks kept; {} damaged ranges skipped ({} corrupt chunks); {} of {} bytes not "
               "recovered; {}{}{}\n",
               *out, r.messages_kept, r.chunks_kept, r.damaged_ranges, r.chunks_dropped, r.bytes_dropped, r.input_bytes,
               lost, r.input_was_complete ? " (the input was complete)" : "", stopped);
    int shown = 0;
    for (const auto& d : r.damage) {
      if (++shown > 5) break;
      fmt::print(stderr, "{}: skipped {} at byte offset {} ({} bytes): {}\n", *in,
                 d.chunk ? "corrupt chunk" : "unreadable bytes", d.offset, d.length, d.reason);
    }
    if (r.damaged_ranges > 5) fmt::print(stderr, "{}: ... and {} more damaged ranges\n", *in, r.damaged_ranges - 5);
  });
}

}  // namespace vtb::app
