#pragma once
// Internal: the field list of every MCAP record type, written once. Serialization
// (serialize.cpp) and parsing (parse.cpp) both go through these functions, so a field cannot be
// written and forgotten by the parser (or the other way round), and both agree on its width,
// its order and its length prefix.
//
// fields(visitor, record) visits the fields of one record's content in file order (the order of
// https://mcap.dev/spec). The record is const when serializing and mutable when parsing; the
// visitor's methods take the field name (for parse errors) and a reference to the value:
//
//   field(name, x)            x: uint8/16/32/64 (little endian); std::string (uint32 length +
//                             bytes); KeyValueMap (uint32 byte length + (string, string) pairs);
//                             std::map<uint16, uint64> (uint32 byte length + (u16, u64) pairs)
//   bytes(name, length, data) `length` bytes (the length is a field visited just before)
//   entries(name, length, e)  `length` bytes of MessageIndex entries (log_time, offset: u64, u64)
//   rest(name, data)          the bytes up to the end of the record
//   crc(name, value, label)   CRC32 of the content before it (0 = none); `label` names the record
//                             in a mismatch error
//
// Lengths that the record structs do not hold are locals, set from the data when serializing
// and overwritten by the parsed value when parsing.

#include <concepts>
#include <cstdint>
#include <span>
#include <type_traits>

#include "vtb/mcap/records.hpp"

namespace vtb::mcap::detail {

/// R is T or const T.
template <class R, class T>
concept RecordOf = std::same_as<std::remove_const_t<R>, T>;

/// A Message record whose data the caller owns: what the writer appends without copying the
/// payload into a Message first.
struct MessageView {
  ChannelId channel_id = 0;
  std::uint32_t sequence = 0;
  Timestamp log_time = 0;
  Timestamp publish_time = 0;
  std::span<const std::byte> data;
};

template <class V, RecordOf<Header> R>
void fields(V& v, R& r) {
  v.field("profile", r.profile);
  v.field("library", r.library);
}

template <class V, RecordOf<Footer> R>
void fields(V& v, R& r) {
  v.field("summary_start", r.summary_start);
  v.field("summary_offset_start", r.summary_offset_start);
  v.field("summary_crc", r.summary_crc);
}

template <class V, RecordOf<Schema> R>
void fields(V& v, R& r) {
  v.field("id", r.id);
  v.field("name", r.name);
  v.field("encoding", r.encoding);
  auto data_length = static_cast<std::uint32_t>(r.data.size());
  v.field("data", data_length);
  v.bytes("data", data_length, r.data);
}

template <class V, RecordOf<Channel> R>
void fields(V& v, R& r) {
  v.field("id", r.id);
  v.field("schema_id", r.schema_id);
  v.field("topic", r.topic);
  v.field("message_encoding", r.message_encoding);
  v.field("metadata", r.metadata);
}

template <class V, class R>
  requires RecordOf<R, Message> || RecordOf<R, MessageView>
void fields(V& v, R& r) {
  v.field("channel_id", r.channel_id);
  v.field("sequence", r.sequence);
  v.field("log_time", r.log_time);
  v.field("publish_time", r.publish_time);
  v.rest("data", r.data);
}

/// The records are `compressed_size` bytes; a serializer that writes them separately (the
/// writer, straight from the compressor's buffer) leaves `records` empty.
template <class V, RecordOf<Chunk> R>
void fields(V& v, R& r) {
  v.field("message_start_time", r.message_start_time);
  v.field("message_end_time", r.message_end_time);
  v.field("uncompressed_size", r.uncompressed_size);
  v.field("uncompressed_crc", r.uncompressed_crc);
  v.field("compression", r.compression);
  v.field("records length", r.compressed_size);
  v.bytes("records", r.compressed_size, r.records);
}

template <class V, RecordOf<MessageIndex> R>
void fields(V& v, R& r) {
  v.field("channel_id", r.channel_id);
  auto records_length = static_cast<std::uint32_t>(r.records.size() * 16);
  v.field("records length", records_length);
  v.entries("records", records_length, r.records);
}

template <class V, RecordOf<ChunkIndex> R>
void fields(V& v, R& r) {
  v.field("message_start_time", r.message_start_time);
  v.field("message_end_time", r.message_end_time);
  v.field("chunk_start_offset", r.chunk_start_offset);
  v.field("chunk_length", r.chunk_length);
  v.field("message_index_offsets", r.message_index_offsets);
  v.field("message_index_length", r.message_index_length);
  v.field("compression", r.compression);
  v.field("compressed_size", r.compressed_size);
  v.field("uncompressed_size", r.uncompressed_size);
}

template <class V, RecordOf<Attachment> R>
void fields(V& v, R& r) {
  v.field("log_time", r.log_time);
  v.field("create_time", r.create_time);
  v.field("name", r.name);
  v.field("media_type", r.media_type);
  std::uint64_t data_length = r.data.size();
  v.field("data length", data_length);
  v.bytes("data", data_length, r.data);
  v.crc("crc", r.crc, r.name);
}

template <class V, RecordOf<AttachmentIndex> R>
void fields(V& v, R& r) {
  v.field("offset", r.offset);
  v.field("length", r.length);
  v.field("log_time", r.log_time);
  v.field("create_time", r.create_time);
  v.field("data_size", r.data_size);
  v.field("name", r.name);
  v.field("media_type", r.media_type);
}

template <class V, RecordOf<Statistics> R>
void fields(V& v, R& r) {
  v.field("message_count", r.message_count);
  v.field("schema_count", r.schema_count);
  v.field("channel_count", r.channel_count);
  v.field("attachment_count", r.attachment_count);
  v.field("metadata_count", r.metadata_count);
  v.field("chunk_count", r.chunk_count);
  v.field("message_start_time", r.message_start_time);
  v.field("message_end_time", r.message_end_time);
  v.field("channel_message_counts", r.channel_message_counts);
}

template <class V, RecordOf<Metadata> R>
void fields(V& v, R& r) {
  v.field("name", r.name);
  v.field("metadata", r.metadata);
}

template <class V, RecordOf<MetadataIndex> R>
void fields(V& v, R& r) {
  v.field("offset", r.offset);
  v.field("length", r.length);
  v.field("name", r.name);
}

template <class V, RecordOf<SummaryOffset> R>
void fields(V& v, R& r) {
  v.field("group_opcode", r.group_opcode);
  v.field("group_start", r.group_start);
  v.field("group_length", r.group_length);
}

template <class V, RecordOf<DataEnd> R>
void fields(V& v, R& r) {
  v.field("data_section_crc", r.data_section_crc);
}

}  // namespace vtb::mcap::detail
