#pragma once
// vtb recordings: MCAP files in which every channel carries one board output.
//
// Conventions (profile "vtb"):
//  - topic = "component.port" of the output (the name a connection uses);
//  - message encoding "json", schema encoding "jsonschema", schema name = the payload type's
//    stable name ("vtb.LaserScan"); channel metadata "vtb.payload" = that name, "vtb.role" =
//    "ground_truth" for the true pose (OutputRole; absent for ordinary data), and where the
//    recorder knows them "vtb.producer_kind" = the producing component's kind ("simulated_sensor",
//    "error_model", ...; ComponentKind) and "vtb.source" = the topic that feeds the producer's
//    trigger input (when it has exactly one connected), so that a reader can follow a chain
//    (sensor -> error models) from the recording alone;
//  - a message is {"frame": <frame name>, "data": <the payload as PayloadTraits::to_json>} with
//    log time = publish time = the sample's stamp (ns, must not be negative); the payload's text
//    is written and read by payload_text.hpp (fast codecs for laser scans and images);
//  - Foxglove view channels (topic + "/foxglove", a foxglove.* schema) are for viewers only and
//    are never read back;
//  - metadata "vtb.run" (seed, versions, resolved parameters, stream seeds, start wall time),
//    "vtb.scenario" (path and text) and "vtb.frames" (the fixed frame tree: key "links", the JSON
//    of FrameTree::to_json; playback declares these frames again); importers add "vtb.import"
//    (format, source files) and "vtb.frames" (the fixed frames of their data).
//
// Importers write through RecordingWriter too, so an imported data set and a simulated run read
// back the same way.

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vtb/board/frames.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/resources.hpp"
#include "vtb/board/sample.hpp"
#include "vtb/mcap/reader.hpp"
#include "vtb/mcap/writer.hpp"

namespace vtb::record {

inline constexpr std::string_view kProfile = "vtb";
inline constexpr std::string_view kFoxgloveSuffix = "/foxglove";

/// What a recorded topic is beyond its payload type (the channel metadata described above).
struct TopicInfo {
  OutputRole role = OutputRole::kData;        ///< "vtb.role"
  std::optional<ComponentKind> producer_kind; ///< "vtb.producer_kind"; nullopt = not known
  std::string source;                         ///< "vtb.source"; "" = none (or several trigger inputs)
};

class RecordingWriter {
 public:
  RecordingWriter(const std::filesystem::path& path, mcap::WriterOptions options = {});
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Adds a topic of the given payload type; returns its handle. Topics are unique. `info` goes to
  /// the channel metadata (see above); a role other than data is restored by playback.
  std::size_t add_topic(const std::string& topic, const PayloadType& type, const TopicInfo& info = {});
  /// Adds a view-only channel with a foreign (e.g. foxglove.*) JSON schema.
  std::size_t add_view_topic(const std::string& topic, const std::string& schema_name, const nlohmann::json& schema);

  /// Writes one sample on a topic (encoded as described above).
  void write(std::size_t topic, const AnySample& sample);
  /// Writes a ready JSON message on a view topic.
  void write_view(std::size_t topic, TimeNs stamp, const nlohmann::json& message);
  template <Payload T>
  void write(std::size_t topic, const Sample<T>& sample) {
    write(topic, AnySample::from(sample));
  }

  void write_metadata(const std::string& name, const std::map<std::string, std::string>& values);
  /// Writes the fixed frames as the metadata "vtb.frames".
  void write_frames(const FrameTree& frames);
  void write_attachment(const std::string& name, const std::string& media_type, std::string_view data);

  /// Bytes of JSON payload written so far (for throughput figures).
  [[nodiscard]] std::uint64_t payload_bytes() const { return payload_bytes_; }

  mcap::WriterSummary close();

 private:
  struct Topic {
    mcap::ChannelId channel;
    std::uint32_t sequence = 0;
  };
  mcap::Writer writer_;
  std::vector<Topic> topics_;
  std::map<std::string, mcap::SchemaId> schemas_;
  std::uint64_t payload_bytes_ = 0;
  std::string buffer_;
};

/// One recorded topic as the reader sees it.
struct RecordedTopic {
  std::string topic;
  const PayloadType* type = nullptr;  ///< null for view channels and unknown payload types
  std::string schema_name;
  std::uint64_t message_count = 0;
  TopicInfo info;  ///< from the channel metadata
};

/// A decoded recorded sample.
struct RecordedSample {
  std::size_t topic = 0;  ///< index into RecordingReader::topics()
  AnySample sample;
};

class RecordingReader {
 public:
  /// Opens a finished recording; payload types are looked up by schema name in `registry`.
  /// Throws InputError for files that are not readable MCAP (use `vtb log recover`).
  RecordingReader(const std::filesystem::path& path, const Registry& registry);

  [[nodiscard]] const std::vector<RecordedTopic>& topics() const { return topics_; }
  [[nodiscard]] std::optional<std::size_t> find_topic(std::string_view topic) const;
  [[nodiscard]] TimeNs start_time() const;
  [[nodiscard]] TimeNs end_time() const;
  /// A metadata record by name, or empty.
  [[nodiscard]] std::map<std::string, std::string> metadata(const std::string& name);
  /// The fixed frames of the metadata "vtb.frames", each declared by `declared_by`; an empty tree
  /// for a recording without it. Throws InputError when it does not parse.
  [[nodiscard]] FrameTree frames(const std::string& declared_by);
  [[nodiscard]] const mcap::FileSummary& summary() const { return reader_.summary(); }

  /// Decoded samples of the given topics (all decodable topics when empty) in log-time order,
  /// within [start, end]. Messages that do not decode throw InputError naming topic and time.
  class Cursor {
   public:
    std::optional<RecordedSample> next();

   private:
    friend class RecordingReader;
    Cursor(RecordingReader& reader, mcap::MessageCursor cursor) : reader_(&reader), cursor_(std::move(cursor)) {}
    RecordingReader* reader_;
    mcap::MessageCursor cursor_;
  };
  [[nodiscard]] Cursor samples(const std::vector<std::string>& topics = {}, TimeNs start = 0, TimeNs end = kTimeMax);

 private:
  std::filesystem::path path_;
  mcap::IndexedReader reader_;
  std::vector<RecordedTopic> topics_;
  std::map<mcap::ChannelId, std::size_t> channel_to_topic_;
};

/// The attachments of a recording, as the run's Attachments resource (`vtb replay` puts it, so
/// that `map: {attachment: map.csv}` reads the map that came with the recording).
class RecordingAttachments final : public Attachments {
 public:
  explicit RecordingAttachments(std::filesystem::path recording) : path_(std::move(recording)) {}
  [[nodiscard]] std::string source() const override { return path_.string(); }
  /// Throws InputError (listing the attachments there are) when the recording has none of that name.
  [[nodiscard]] std::string read(const std::string& name) const override;

 private:
  std::filesystem::path path_;
};

/// Decodes one vtb message ({"frame", "data"}) of the given type; throws InputError.
[[nodiscard]] AnySample decode_message(const PayloadType& type, std::string_view json_text, TimeNs stamp);

}  // namespace vtb::record
