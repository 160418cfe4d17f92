// Recording throughput and replay speed of a laser-only log.
//  - BM_WriteLaser/<compression>: LaserScan samples (721 beams, as a 2D scanner at 0.25°) through
//    RecordingWriter (JSON encoding + MCAP chunks); bytes_per_second = JSON payload bytes/s.
//    Target (issue 5): >= 300 MB/s with lz4 on one core.
//  - BM_FloatArrayText/<path>: the float arrays of those scans as JSON text, by std::to_chars
//    (the baseline, same run), float_text's scalar path and its AVX2 path; items = floats.
//  - BM_ReplayLaser: a 60 s, 10 Hz laser log played by playback.mcap into a consumer through the
//    board and scheduler; the counter `x_real_time` = recorded seconds replayed per wall second.
//    Target: >= 200x real time.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/record/float_text.hpp"
#include "vtb/record/playback.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/sensors/types.hpp"

namespace {

using namespace vtb;
namespace float_text = vtb::record::float_text;

LaserScan make_scan(RandomStream& rng) {
  LaserScan scan;
  scan.range_min_m = 0.1F;
  scan.range_max_m = 30.0F;
  scan.resize(721);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    scan.azimuth_rad[i] = static_cast<float>(-std::numbers::pi / 2 + static_cast<double>(i) * std::numbers::pi / 720);
    const bool hit = rng.uniform() < 0.9;
    scan.range_m[i] = hit ? static_cast<float>(rng.uniform(0.5, 29.0)) : LaserScan::kNoReturn;
    scan.reflectivity[i] = hit ? static_cast<float>(rng.uniform(0.05, 0.6)) : 0.0F;
    scan.incidence_rad[i] = hit ? static_cast<float>(rng.uniform(0.0, 1.4)) : 0.0F;
    scan.hit_class[i] = hit ? HitClass::kGround : HitClass::kNone;
    scan.object_id[i] = hit ? static_cast<std::uint32_t>(rng.uniform_index(5000)) : 0;
  }
  return scan;
}

std::vector<Sample<LaserScan>> make_scans(std::size_t n) {
  RandomStream rng(5);
  std::vector<Sample<LaserScan>> scans;
  for (std::size_t k = 0; k < n; ++k) {
    scans.push_back(make_sample(static_cast<TimeNs>(k) * 100'000'000, Frame("laser"), make_scan(rng)));
  }
  return scans;
}

const std::filesystem::path kDir = std::filesystem::temp_directory_path() / "vtb_record_bench";

void BM_WriteLaser(benchmark::State& state) {
  const auto compression = static_cast<mcap::Compression>(state.range(0));
  const auto level = static_cast<int>(state.range(1));
  const auto scans = make_scans(200);
  std::filesystem::create_directories(kDir);
  std::int64_t bytes = 0;
  mcap::WriterSummary summary;
  const auto path = kDir / "write.mcap";
  for (auto _ : state) {
    // The previous iteration's file is removed untimed: a recording starts a new file, and
    // truncating one full of dirty pages (and ext4's flush on closing a truncated file) is not
    // part of writing it.
    state.PauseTiming();
    std::filesystem::remove(path);
    state.ResumeTiming();
    mcap::WriterOptions options;
    options.compression = compression;
    options.compression_level = level;
    record::RecordingWriter writer(path, options);
    const auto topic = writer.add_topic("laser.scan", payload_type<LaserScan>());
    for (const auto& s : scans) writer.write(topic, s);
    summary = writer.close();
    bytes += static_cast<std::int64_t>(writer.payload_bytes());
  }
  state.SetBytesProcessed(bytes);
  // Stored chunk bytes / uncompressed chunk bytes.
  state.counters["ratio"] = static_cast<double>(summary.compressed_chunk_bytes) /
                            static_cast<double>(std::max<std::uint64_t>(summary.uncompressed_chunk_bytes, 1));
  state.SetLabel(fmt::format("{}{}", compression == mcap::Compression::kLz4    ? "lz4"
                                     : compression == mcap::Compression::kZstd ? "zstd"
                                                                               : "none",
                             level == 0 ? "" : fmt::format(" level {}", level)));
}

// Args: 0 = std::to_chars, 1 = float_text scalar, 2 = float_text AVX2.
void BM_FloatArrayText(benchmark::State& state) {
  const int path = static_cast<int>(state.range(0));
  if (path == 2 && !float_text::available(float_text::Isa::kAvx2)) {
    state.SkipWithError("no AVX2 on this CPU");
    return;
  }
  std::vector<std::vector<float>> arrays;
  for (const auto& s : make_scans(200)) {
    arrays.push_back(s->range_m);
    arrays.push_back(s->reflectivity);
    arrays.push_back(s->incidence_rad);
  }
  std::string out(float_text::array_room(721) * arrays.size(), '\0');
  std::int64_t floats = 0;
  for (auto _ : state) {
    char* p = out.data();
    for (const auto& a : arrays) {
      if (path == 0) {
        *p++ = '[';
        for (std::size_t i = 0; i < a.size(); ++i) {
          if (i > 0) *p++ = ',';
          if (std::isfinite(a[i])) {
            p = std::to_chars(p, p + 32, a[i]).ptr;
          } else {
            p = std::copy_n("null", 4, p);
          }
        }
        *p++ = ']';
      } else {
        p = float_text::write_array(p, a, path == 1 ? float_text::Isa::kScalar : float_text::Isa::kAvx2);
      }
      floats += static_cast<std::int64_t>(a.size());
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(floats);
  state.SetLabel(path == 0 ? "std::to_chars" : path == 1 ? "float_text scalar" : "float_text avx2");
}
BENCHMARK(BM_FloatArrayText)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

class ScanSink final : public Component {
 public:
  explicit ScanSink(const ComponentContext& ctx) : Component(ctx) {}
  void react(TimeNs) override {
    in_.consume([&](const Sample<LaserScan>& s) { beams_ += s->size(); });
  }
  std::uint64_t beams_ = 0;

 private:
  Input<LaserScan>& in_ = input<LaserScan>("in", InputKind::kTrigger, "scans");
};

void BM_ReplayLaser(benchmark::State& state) {
  std::filesystem::create_directories(kDir);
  const auto log = kDir / "replay.mcap";
  {
    mcap::WriterOptions options;
    options.compression = mcap::Compression::kLz4;
    record::RecordingWriter writer(log, options);
    const auto topic = writer.add_topic("laser.scan", payload_type<LaserScan>());
    for (const auto& s : make_scans(601)) writer.write(topic, s);  // 60 s at 10 Hz
    writer.close();
  }
  Registry registry;
  register_board_types(registry);
  register_sensor_types(registry);
  record::register_record_types(registry);
  registry.add_component<ScanSink>("bench.scan_sink", ComponentKind::kUtility, "counts beams");
  Resources resources;
  resources.put(std::shared_ptr<const Registry>(&registry, [](const Registry*) {}));
  const Scenario scenario = parse_scenario("seed: 1\nduration: 60\ncomponents:\n  - name: play\n    type: playback.mcap\n"
                                           "    params: {file: '" + log.string() + "'}\n  - name: sink\n"
                                           "    type: bench.scan_sink\nconnections:\n  - play.laser.scan -> sink.in\n",
                                           "bench.yaml");
  double recorded_s = 0.0;
  for (auto _ : state) {
    Board board(scenario, registry, &resources);
    SchedulerOptions options;
    options.duration = seconds_to_ns(60.0);
    Scheduler(board, options).run();
    recorded_s += 60.0;
    benchmark::DoNotOptimize(static_cast<ScanSink&>(board.get("sink")).beams_);
  }
  state.counters["x_real_time"] = benchmark::Counter(recorded_s, benchmark::Counter::kIsRate);
}

// Args: compression, compression level (0 = default; lz4 -N = acceleration N).
BENCHMARK(BM_WriteLaser)
    ->Args({static_cast<int>(mcap::Compression::kLz4), 0})
    ->Args({static_cast<int>(mcap::Compression::kLz4), -1})
    ->Args({static_cast<int>(mcap::Compression::kLz4), -2})
    ->Args({static_cast<int>(mcap::Compression::kLz4), -4})
    ->Args({static_cast<int>(mcap::Compression::kLz4), -6})
    ->Args({static_cast<int>(mcap::Compression::kLz4), -8})
    ->Args({static_cast<int>(mcap::Compression::kZstd), 0})
    ->Args({static_cast<int>(mcap::Compression::kNone), 0})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReplayLaser)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
