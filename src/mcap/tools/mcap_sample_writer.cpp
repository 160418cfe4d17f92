// Writes a small MCAP file for tests: N messages round-robin on 3 JSON topics, plus one metadata
// record and one attachment.
//
//   mcap_sample_writer OUT.mcap [--messages N] [--compression zstd|lz4|none] [--chunk-size BYTES]
//
// Prints the expected per-topic counts as JSON, in the shape tests/interop/read_mcap.mjs prints.

#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/mcap/writer.hpp"

namespace {

struct Arguments {
  std::string out;
  std::uint64_t messages = 1000;
  vtb::mcap::Compression compression = vtb::mcap::Compression::kZstd;
  std::uint64_t chunk_size = 64 * 1024;
};

[[noreturn]] void usage(std::string_view problem) {
  std::fprintf(stderr,
               "mcap_sample_writer: %.*s\nusage: mcap_sample_writer OUT.mcap [--messages N] "
               "[--compression zstd|lz4|none] [--chunk-size BYTES]\n",
               static_cast<int>(problem.size()), problem.data());
  std::exit(2);
}

Arguments parse(int argc, char** argv) {
  Arguments args;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(fmt::format("{} needs a value", arg));
      return argv[++i];
    };
    try {
      if (arg == "--messages") {
        args.messages = std::stoull(value());
      } else if (arg == "--chunk-size") {
        args.chunk_size = std::stoull(value());
      } else if (arg == "--compression") {
        const std::string name = value();
        if (name == "zstd") args.compression = vtb::mcap::Compression::kZstd;
        else if (name == "lz4") args.compression = vtb::mcap::Compression::kLz4;
        else if (name == "none") args.compression = vtb::mcap::Compression::kNone;
        else usage(fmt::format("unknown compression '{}'", name));
      } else if (!arg.empty() && arg[0] == '-') {
        usage(fmt::format("unknown option '{}'", arg));
      } else if (args.out.empty()) {
        args.out = arg;
      } else {
        usage("more than one output file given");
      }
    } catch (const std::logic_error&) {
      usage(fmt::format("{} needs a number", arg));
    }
  }
  if (args.out.empty()) usage("no output file given");
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  const Arguments args = parse(argc, argv);
  try {
    vtb::mcap::WriterOptions options;
    options.compression = args.compression;
    options.chunk_size_bytes = args.chunk_size;
    vtb::mcap::Writer writer(args.out, options);

    const auto pose_schema = writer.add_schema(
        "vtb.Pose", "jsonschema",
        std::string_view(R"({"type":"object","properties":{"x_m":{"type":"number"},"y_m":{"type":"number"}}})"));
    const auto scan_schema =
        writer.add_schema("vtb.LaserScan", "jsonschema", std::string_view(R"({"type":"object"})"));
    const std::vector<std::pair<std::string, vtb::mcap::ChannelId>> channels = {
        {"/rover/pose", writer.add_channel("/rover/pose", "json", pose_schema, {{"frame", "world"}})},
        {"/rover/laser", writer.add_channel("/rover/laser", "json", scan_schema, {})},
        {"/rover/gps", writer.add_channel("/rover/gps", "json", 0, {})},
    };
    writer.write_metadata("vtb.run", {{"scenario", "sample"}, {"seed", "42"}});
    writer.write_attachment("notes.txt", "text/plain", 0, 0,
                            std::as_bytes(std::span<const char>("sample attachment", 17)));

    std::vector<std::uint64_t> counts(channels.size(), 0);
    for (std::uint64_t i = 0; i < args.messages; ++i) {
      const std::size_t c = i % channels.size();
      const std::uint64_t log_time_ns = 1'000'000'000ULL + i * 10'000'000ULL;  // 100 Hz
      const std::string payload =
          fmt::format(R"({{"i":{},"x_m":{:.3f},"y_m":{:.3f}}})", i, 0.01 * static_cast<double>(i), -0.5);
      writer.write(channels[c].second, log_time_ns, log_time_ns, static_cast<std::uint32_t>(i), payload);
      counts[c] += 1;
    }
    const auto summary = writer.close();

    std::string json = "{\"channels\":[";
    for (std::size_t c = 0; c < channels.size(); ++c) {
      json += fmt::format("{}{{\"topic\":\"{}\",\"message_count\":{}}}", c == 0 ? "" : ",", channels[c].first, counts[c]);
    }
    json += fmt::format("],\"message_count\":{},\"chunk_count\":{},\"file_bytes\":{}}}", summary.message_count,
                        summary.chunk_count, summary.file_bytes);
    std::puts(json.c_str());
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mcap_sample_writer: %s\n", error.what());
    return 1;
  }
  return 0;
}
