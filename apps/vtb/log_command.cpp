// vtb log info | cat | recover, and vtb replay.

#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "modules.hpp"
#include "run_scenario.hpp"
#include "vtb/core/error.hpp"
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
  if (j["truncated"].get<bool>()) fmt::print("warning:     the file is truncated; `vtb log recover` repairs it\n");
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
    if (*info_as_json) std::cout << j.dump(2) << "\n";
    else print_info(j);
  });

  auto cat_file = std::make_shared<std::string>();
  auto cat_topics = std::make_shared<std::vector<std::string>>();
  CLI::App* cat = log->add_subcommand("cat", "one JSON line per message, in log-time order");
  cat->add_option("FILE", *cat_file, "the recording")->required();
  cat->add_option("--topic", *cat_topics, "only this topic (repeatable)");
  cat->callback([cat_file, cat_topics] {
    auto reader = mcap::IndexedReader::open(*cat_file);
    mcap::MessageFilter filter;
    filter.topics = *cat_topics;
    for (const auto& t : *cat_topics) {
      bool known = false;
      for (const auto& [id, c] : reader.summary().channels) known = known || c.channel.topic == t;
      if (!known) throw InputError(fmt::format("{}: no topic '{}' (see `vtb log info`)", *cat_file, t));
    }
    auto cursor = reader.messages(filter);
    std::string line;
    while (auto m = cursor.next()) {
      const auto& channel = reader.channel(m->channel_id);
      line = "{\"topic\":" + json(channel.topic).dump() + ",\"log_time_ns\":" + std::to_string(m->log_time) +
             ",\"sequence\":" + std::to_string(m->sequence) + ",\"message\":";
      if (channel.message_encoding == "json") {
        line += m->data_as_string();
      } else {
        line += json(fmt::format("<{} bytes of {}>", m->data.size(), channel.message_encoding)).dump();
      }
      line += "}\n";
      std::fwrite(line.data(), 1, line.size(), stdout);
    }
  });

  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* recover = log->add_subcommand("recover", "rewrite a truncated or damaged recording into a valid, indexed one");
  recover->add_option("IN", *in, "the damaged recording")->required();
  recover->add_option("OUT", *out, "the repaired recording to write")->required();
  recover->callback([in, out] {
    const auto r = mcap::recover(*in, *out);
    fmt::print("{}: {} messages in {} chunks kept, {} chunks dropped, {} of {} bytes not recovered{}{}\n", *out,
               r.messages_kept, r.chunks_kept, r.chunks_dropped, r.bytes_dropped, r.input_bytes,
               r.input_was_complete ? " (the input was complete)" : "",
               r.stop_reason.empty() ? "" : "; stopped: " + r.stop_reason);
  });
}

void add_replay_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("replay", "rerun a scenario's downstream chain on a recording, write DIR/summary.json");
  cmd->add_option("FILE", options->replay_path, "the recording (MCAP)")->required();
  cmd->add_option("--scenario", options->scenario_path, "the scenario whose chain runs on the recording")->required();
  cmd->add_option("--out", *out, "output directory (default: out/<scenario name>-replay)");
  cmd->add_option("--seed", options->seed, "override the scenario's seed");
  cmd->add_option("--duration", options->duration_s, "replay only this much (seconds of recording)");
  cmd->add_option("--set", options->sets, "override a parameter: component.param=value (repeatable)")->take_all();
  cmd->add_option("--record", options->record_path, "record every output of the replay to this file");
  cmd->add_option("--threads", options->threads,
                  "threads inside components (0 = every core; results are the same with any number)");
  cmd->add_flag("--quiet,-q", *quiet, "no progress output");
  cmd->callback([options, out, quiet] {
    options->out_dir = out->empty()
                           ? std::filesystem::path("out") / (std::filesystem::path(options->scenario_path).stem().string() + "-replay")
                           : std::filesystem::path(*out);
    options->progress = !*quiet;
    const json summary = run_scenario(*options, full_registry());
    fmt::print("replay of {}: {:.1f} s in {:.2f} s (real-time factor {:.1f}); summary in {}, report {}\n",
               options->replay_path, summary["sim_time_s"].get<double>(), summary["wall_time_s"].get<double>(),
               summary["real_time_factor"].get<double>(), (options->out_dir / "summary.json").string(),
               (options->out_dir / "report.html").string());
  });
}

}  // namespace vtb::app
