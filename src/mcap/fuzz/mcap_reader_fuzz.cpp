// libFuzzer harness: arbitrary bytes through both MCAP readers, from memory.
// The only acceptable failure is vtb::InputError; anything else (a crash, a sanitizer report,
// another exception, an allocation beyond libFuzzer's -rss_limit_mb/-malloc_limit_mb) is a finding.
//
// Build (clang only):
//   cmake -S . -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DVTB_BUILD_FUZZ=ON \
//         -DVTB_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
//         -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
//   ninja -C build/fuzz mcap_reader_fuzz
// Run (new inputs go to the first directory, so keep the checked-in seeds second):
//   mkdir -p /tmp/mcap_fuzz_corpus && cd /tmp &&
//   /path/to/build/fuzz/src/mcap/mcap_reader_fuzz -max_total_time=60 -max_len=65536 \
//       /tmp/mcap_fuzz_corpus /path/to/vtb/src/mcap/fuzz/corpus
// Regenerate the seeds with src/mcap/fuzz/make_corpus.sh BUILD_DIR.

#include <cstddef>
#include <cstdint>
#include <span>

#include "vtb/core/error.hpp"
#include "vtb/mcap/reader.hpp"

namespace {

constexpr std::uint64_t kFuzzRecordLimit = 16 * 1024 * 1024;

void read_indexed(std::span<const std::byte> bytes) {
  vtb::mcap::ReaderOptions options;
  options.max_record_bytes = kFuzzRecordLimit;
  try {
    auto reader = vtb::mcap::IndexedReader::from_memory(bytes, "fuzz.mcap", options);
    const auto& summary = reader.summary();
    for (const auto& index : summary.metadata) {
      try {
        (void)reader.read_metadata(index);
      } catch (const vtb::InputError&) {
      }
    }
    for (const auto& index : summary.attachments) {
      try {
        (void)reader.read_attachment(index);
      } catch (const vtb::InputError&) {
      }
    }
    vtb::mcap::MessageFilter filter;
    if (!summary.channels.empty()) filter.topics = {summary.channels.begin()->second.channel.topic};
    (void)reader.read_messages(filter);
    auto cursor = reader.messages({});
    while (cursor.next()) {
    }
  } catch (const vtb::InputError&) {
  }
}

/// strict: throw at the first problem; tolerant: stop quietly, skip corrupt chunks; resync: also
/// resynchronise after damaged bytes (what recover() and `vtb log info/cat` use).
enum class Mode { kStrict, kTolerant, kResync };

void read_stream(std::span<const std::byte> bytes, Mode mode) {
  vtb::mcap::StreamReaderOptions options;
  options.max_record_bytes = kFuzzRecordLimit;
  options.allow_truncation = mode != Mode::kStrict;
  options.skip_corrupt_chunks = mode != Mode::kStrict;
  options.resync = mode == Mode::kResync;
  try {
    auto reader = vtb::mcap::StreamReader::from_memory(bytes, "fuzz.mcap", options);
    while (reader.next_record()) {
    }
  } catch (const vtb::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  read_indexed(bytes);
  read_stream(bytes, Mode::kStrict);
  read_stream(bytes, Mode::kTolerant);
  read_stream(bytes, Mode::kResync);
  return 0;
}
