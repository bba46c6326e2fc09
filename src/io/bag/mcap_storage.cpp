/// @file
/// MCAP storage (https://mcap.dev/spec): the records of the data section in file order, chunks
/// (uncompressed, zstd, lz4) unpacked one at a time, their messages in record order.
///
/// The channels come from the summary when the footer and summary are sound (its CRC checked
/// when non-zero, every record framed); otherwise from a first pass over the data section,
/// chunks included, with errors reported only by the second. A record whose length runs past
/// the data section ends the file (truncated), unless the summary's chunk index knows a later
/// chunk to go on from. Inside a chunk, a bad record length ends the chunk. A chunk whose CRC
/// (when non-zero) or sizes do not match is skipped whole. Limits before allocation: chunks,
/// compressed or not, and top-level messages of at most kMaxChunkBytes.

#include "mcap_storage.hpp"

#include <zlib.h>

#include <algorithm>
#include <limits>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "decompress.hpp"
#include "mcap_catalogue.hpp"
#include "mcap_fields.hpp"

namespace navmap::io::bag {
namespace {

using mcap::Catalogue;
using mcap::Channel;
using mcap::Fields;
using mcap::kRecordHeaderBytes;
using mcap::Op;

/// Channel ids of a message that is no error but not read (an encoding other than cdr/ros1).
constexpr int kNotRead = -1;

std::string At(std::uint64_t offset) { return "offset " + std::to_string(offset); }
std::string InChunk(std::uint64_t chunk, std::uint64_t pos) {
  return "chunk at offset " + std::to_string(chunk) + ", record at " + std::to_string(pos);
}
std::string Limit() { return std::to_string(kMaxChunkBytes); }

std::uint32_t Crc32(const std::uint8_t* data, std::uint64_t size, std::uint32_t crc = 0) {
  uLong c = crc;
  while (size > 0) {
    const auto n = static_cast<uInt>(std::min<std::uint64_t>(size, 1u << 30));
    c = crc32(c, data, n);
    data += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(c);
}

class McapSource final : public MessageSource {
 public:
  McapSource(std::unique_ptr<ByteInput> input, BagErrors& errors)
      : input_(std::move(input)), errors_(errors), data_end_(input_->size()) {
    std::uint8_t magic[sizeof mcap::kMagic] = {};
    if (!input_->Read(0, magic, sizeof magic) ||
        std::memcmp(magic, mcap::kMagic, sizeof magic) != 0) {
      throw ParseError(errors_.path(), 0, "not an MCAP file (no MCAP magic at its start)");
    }
    summary_sound_ = ReadSummary();
    if (!summary_sound_) FirstPass();
    MakeTopics();
  }

  [[nodiscard]] const std::vector<Topic>& topics() const override { return topics_; }
  void Select(const std::vector<bool>& wanted) override { wanted_ = wanted; }
  bool Next(RawMessage& message) override;
  [[nodiscard]] double progress() const override {
    if (data_end_ == 0 || (done_ && !in_chunk_)) return 1.0;
    return static_cast<double>(std::min(offset_, data_end_)) / static_cast<double>(data_end_);
  }
  [[nodiscard]] long records() const override { return records_; }

 private:
  bool ReadSummary();
  bool ParseSummary(const std::vector<std::uint8_t>& bytes, std::uint64_t start);
  void FirstPass();
  void MakeTopics();
  /// Reads the record at offset_; true when it gave a message.
  bool TopRecord(RawMessage& message);
  /// The opcode and length of the record at offset_; false when there is none to read (the file
  /// ends, or the header cannot be framed and the reading resynchronised).
  bool RecordHeader(const std::string& where, Op& op, std::uint64_t& length);
  bool NextInChunk(RawMessage& message);
  void ReadChunk(std::uint64_t body, std::uint64_t length);
  bool ChunkWanted(std::uint64_t offset) const;
  bool Message(const std::uint8_t* body, std::uint64_t length, std::string where,
               RawMessage& message);
  /// After a record that cannot be framed: the next chunk the summary knows, or the end.
  void Resync();
  void Corrupt(const std::string& where, const std::string& what) {
    if (!first_pass_) errors_.Corrupt(where, what);
  }
  void Truncated(const std::string& where, const std::string& what) {
    if (!first_pass_) errors_.Truncated(where, what);
  }

  std::unique_ptr<ByteInput> input_;
  BagErrors& errors_;
  Catalogue catalogue_;
  std::vector<Topic> topics_;
  std::unordered_map<std::uint16_t, int> topic_of_channel_;  ///< or kNotRead
  std::vector<bool> wanted_;
  bool summary_sound_ = false;
  bool footer_found_ = false;  ///< the closing magic, after a record (maybe not a Footer)
  bool first_pass_ = false;
  std::uint64_t data_end_;        ///< the summary's start, or the file's end
  std::uint64_t offset_ = sizeof mcap::kMagic;  ///< of the next top-level record
  bool done_ = false;
  std::vector<std::uint8_t> chunk_;  ///< the records of the current chunk
  std::vector<std::uint8_t> packed_; ///< a compressed chunk, a top-level message
  std::uint64_t chunk_offset_ = 0;
  std::uint64_t chunk_pos_ = 0;
  bool in_chunk_ = false;
  long records_ = 0;
};

bool McapSource::ReadSummary() {
  const std::uint64_t size = input_->size();
  const std::uint64_t tail = kRecordHeaderBytes + mcap::kFooterBodyBytes + sizeof mcap::kMagic;
  std::uint8_t footer[kRecordHeaderBytes + mcap::kFooterBodyBytes + sizeof mcap::kMagic] = {};
  if (size < sizeof mcap::kMagic + tail || !input_->Read(size - tail, footer, sizeof footer) ||
      std::memcmp(footer + tail - sizeof mcap::kMagic, mcap::kMagic, sizeof mcap::kMagic) != 0) {
    return false;  // no footer: truncated, the reading says so
  }
  const std::uint64_t footer_at = size - tail;
  footer_found_ = true;
  Fields f(footer, sizeof footer);
  const auto op = static_cast<Op>(f.Uint(1));
  const std::uint64_t length = f.U64();
  const std::uint64_t start = f.U64();
  f.U64();
  const std::uint32_t crc = f.U32();
  if (op != Op::kFooter || length != mcap::kFooterBodyBytes) {
    Corrupt(At(footer_at), "no Footer record before the closing magic");
    return false;
  }
  if (start == 0) {
    errors_.Note("no summary: the channels come from a first pass over the file");
    return false;
  }
  if (start < sizeof mcap::kMagic || start > footer_at || footer_at - start > kMaxChunkBytes) {
    Corrupt(At(footer_at), "footer: summary start " + std::to_string(start) +
                               " outside the file or summary over " + Limit() + " bytes");
    return false;
  }
  // The data section ends with a DataEnd record (opcode, length 4, CRC): a summary start that
  // does not follow one would cut the data section short.
  std::uint8_t data_end[kRecordHeaderBytes + 4] = {};
  if (start < sizeof mcap::kMagic + sizeof data_end ||
      !input_->Read(start - sizeof data_end, data_end, sizeof data_end) ||
      data_end[0] != static_cast<std::uint8_t>(Op::kDataEnd) ||
      Fields(data_end + 1, 8).U64() != 4) {
    errors_.Note("the summary does not follow a DataEnd record: the channels come from a "
                 "first pass");
    return false;
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(footer_at - start));
  if (!input_->Read(start, bytes.data(), bytes.size())) return false;
  if (crc != 0) {
    const std::uint32_t got = Crc32(footer, 1 + 8 + 8 + 8, Crc32(bytes.data(), bytes.size()));
    if (got != crc) {
      Corrupt(At(start), "summary CRC mismatch: the channels come from a first pass");
      return false;
    }
  }
  return ParseSummary(bytes, start);
}

bool McapSource::ParseSummary(const std::vector<std::uint8_t>& bytes, std::uint64_t start) {
  Catalogue summary;
  Fields f(bytes.data(), bytes.size());
  while (f.left() > 0) {
    const std::uint64_t at = start + bytes.size() - f.left();
    const auto op = static_cast<Op>(f.Uint(1));
    const std::uint64_t length = f.U64();
    const std::uint8_t* body = f.here();
    bool ok = f.Take(length);
    if (ok && op == Op::kSchema) ok = summary.AddSchema(Fields(body, length));
    if (ok && op == Op::kChannel) ok = summary.AddChannel(Fields(body, length));
    if (ok && op == Op::kStatistics) ok = summary.AddStatistics(Fields(body, length));
    if (ok && op == Op::kChunkIndex) ok = summary.AddChunkIndex(Fields(body, length));
    if (!ok) {
      Corrupt(At(at), "bad summary record: the channels come from a first pass");
      return false;
    }
  }
  if (summary.channels.empty() ||
      summary.stated_channels > static_cast<std::int64_t>(summary.channels.size())) {
    errors_.Note("the summary does not list every channel: they come from a first pass");
    return false;
  }
  catalogue_ = std::move(summary);
  data_end_ = start;
  return true;
}

void McapSource::FirstPass() {
  first_pass_ = true;
  RawMessage ignored;
  while (Next(ignored)) {
  }
  first_pass_ = false;
  catalogue_.chunks.clear();
  offset_ = sizeof mcap::kMagic;
  done_ = in_chunk_ = false;
  records_ = 0;
}

void McapSource::MakeTopics() {
  for (const Channel& c : catalogue_.channels) {
    Topic topic;
    topic.name = c.topic;
    const auto schema = catalogue_.schemas.find(c.schema);
    if (schema != catalogue_.schemas.end()) topic.type = schema->second;
    if (c.encoding == "cdr") {
      topic.serialization = Serialization::kCdr;
    } else if (c.encoding == "ros1") {
      topic.serialization = Serialization::kRos1;
    } else {
      errors_.Note("channel " + std::to_string(c.id) + " (" + c.topic + "): message encoding \"" +
                   c.encoding + "\" not read");
      topic_of_channel_[c.id] = kNotRead;
      continue;
    }
    const auto count = catalogue_.counts.find(c.id);
    if (count != catalogue_.counts.end()) {
      topic.message_count = static_cast<long>(
          std::min<std::uint64_t>(count->second, std::numeric_limits<long>::max()));
    }
    topic_of_channel_[c.id] = static_cast<int>(topics_.size());
    topics_.push_back(std::move(topic));
  }
}

bool McapSource::Next(RawMessage& message) {
  for (;;) {
    if (in_chunk_) {
      if (NextInChunk(message)) return true;
      in_chunk_ = false;
    }
    if (done_) return false;
    if (TopRecord(message)) return true;
  }
}

bool McapSource::RecordHeader(const std::string& where, Op& op, std::uint64_t& length) {
  if (offset_ >= data_end_ || data_end_ - offset_ < kRecordHeaderBytes) {
    if (offset_ < data_end_ || !summary_sound_) {
      Truncated(where, offset_ < data_end_ ? "the file ends inside a record header"
                                           : "the file ends without a footer");
    }
    done_ = true;
    return false;
  }
  std::uint8_t header[kRecordHeaderBytes];
  if (!input_->Read(offset_, header, sizeof header)) {
    Truncated(where, "read error");
    done_ = true;
    return false;
  }
  Fields f(header, sizeof header);
  op = static_cast<Op>(f.Uint(1));
  length = f.U64();
  const std::uint64_t body = offset_ + kRecordHeaderBytes;
  if (static_cast<std::uint8_t>(op) == 0 || length > data_end_ - body) {
    const std::string what = static_cast<std::uint8_t>(op) == 0
                                 ? "record opcode 0"
                                 : "record of " + std::to_string(length) + " bytes, " +
                                       std::to_string(data_end_ - body) + " left";
    if (summary_sound_ || static_cast<std::uint8_t>(op) == 0) {
      Corrupt(where, what);
    } else {
      Truncated(where, what);
    }
    Resync();
    return false;
  }
  return true;
}

bool McapSource::TopRecord(RawMessage& message) {
  const std::string where = At(offset_);
  Op op{};
  std::uint64_t length = 0;
  if (!RecordHeader(where, op, length)) return false;
  const std::uint64_t body = offset_ + kRecordHeaderBytes;
  ++records_;
  offset_ = body + length;
  switch (op) {
    case Op::kMessage:
      if (first_pass_) return false;
      if (length > kMaxChunkBytes) {
        Corrupt(where,
                "message of " + std::to_string(length) + " bytes over the limit of " + Limit());
        return false;
      }
      packed_.resize(static_cast<std::size_t>(length));
      if (!input_->Read(body, packed_.data(), packed_.size())) return false;
      return Message(packed_.data(), length, where, message);
    case Op::kChunk:
      ReadChunk(body, length);
      return false;
    case Op::kSchema:
    case Op::kChannel:
      if (first_pass_ && length <= kMaxChunkBytes) {
        packed_.resize(static_cast<std::size_t>(length));
        if (input_->Read(body, packed_.data(), packed_.size())) {
          Fields fields(packed_.data(), length);
          if (op == Op::kSchema) catalogue_.AddSchema(fields);
          if (op == Op::kChannel) catalogue_.AddChannel(fields);
        }
      }
      return false;
    case Op::kDataEnd:
      if (!footer_found_) {
        Truncated(where, "the file ends after its data section, without a footer");
      }
      done_ = true;
      return false;
    case Op::kFooter:
      done_ = true;
      return false;
    default:
      return false;
  }
}

void McapSource::Resync() {
  const auto next = catalogue_.chunks.upper_bound(offset_);
  if (next != catalogue_.chunks.end() && next->first < data_end_) {
    offset_ = next->first;
  } else {
    offset_ = data_end_;
    done_ = true;
  }
}

bool McapSource::ChunkWanted(std::uint64_t offset) const {
  if (wanted_.empty() || first_pass_) return true;
  const auto chunk = catalogue_.chunks.find(offset);
  if (chunk == catalogue_.chunks.end()) return true;
  return std::any_of(chunk->second.begin(), chunk->second.end(), [&](std::uint16_t id) {
    const auto topic = topic_of_channel_.find(id);
    return topic == topic_of_channel_.end() ||
           (topic->second >= 0 && static_cast<std::size_t>(topic->second) < wanted_.size() &&
            wanted_[static_cast<std::size_t>(topic->second)]);
  });
}

void McapSource::ReadChunk(std::uint64_t body, std::uint64_t length) {
  const std::uint64_t at = body - kRecordHeaderBytes;
  const std::string where = "chunk at " + At(at);
  if (!ChunkWanted(at)) return;
  constexpr std::uint64_t kFixed = 8 + 8 + 8 + 4 + 4;
  std::uint8_t head[kFixed + mcap::kMaxStringBytes + 8];
  const std::uint64_t head_n = std::min<std::uint64_t>(length, sizeof head);
  if (!input_->Read(body, head, static_cast<std::size_t>(head_n))) return;
  Fields f(head, head_n);
  f.Take(16);
  const std::uint64_t size = f.U64();
  const std::uint32_t crc = f.U32();
  const std::string compression = f.String();
  const std::uint64_t packed = f.U64();
  const std::uint64_t records_at = head_n - f.left();
  if (!f.ok() || packed > length - records_at) {
    Corrupt(where, f.ok() ? "compressed size " + std::to_string(packed) +
                                " runs past the chunk's " + std::to_string(length) + " bytes"
                          : "chunk header cut short");
    return;
  }
  if (size > kMaxChunkBytes || packed > kMaxChunkBytes) {
    Corrupt(where, "chunk of " + std::to_string(std::max(size, packed)) +
                       " bytes over the limit of " + Limit());
    return;
  }
  std::string why;
  if (compression.empty()) {
    if (packed != size) {
      why = "uncompressed chunk of " + std::to_string(packed) + " bytes declares " +
            std::to_string(size);
    } else {
      chunk_.resize(static_cast<std::size_t>(size));
      if (!input_->Read(body + records_at, chunk_.data(), chunk_.size())) why = "read error";
    }
  } else {
    packed_.resize(static_cast<std::size_t>(packed));
    if (!input_->Read(body + records_at, packed_.data(), packed_.size())) return;
    why = Decompress(compression, packed_.data(), packed_.size(), size, chunk_);
  }
  if (why.empty() && crc != 0 && Crc32(chunk_.data(), chunk_.size()) != crc) {
    why = "CRC mismatch";
  }
  if (!why.empty()) {
    Corrupt(where, why + ": chunk skipped");
    return;
  }
  chunk_offset_ = at;
  chunk_pos_ = 0;
  in_chunk_ = true;
}

bool McapSource::NextInChunk(RawMessage& message) {
  while (chunk_pos_ < chunk_.size()) {
    const std::uint64_t at = chunk_pos_;
    Fields f(chunk_.data() + at, chunk_.size() - at);
    const auto op = static_cast<Op>(f.Uint(1));
    const std::uint64_t length = f.U64();
    if (!f.ok() || static_cast<std::uint8_t>(op) == 0 || length > f.left()) {
      Corrupt(InChunk(chunk_offset_, at),
              !f.ok() ? "the chunk ends inside a record header"
                      : static_cast<std::uint8_t>(op) == 0
                            ? "record opcode 0: rest of the chunk skipped"
                            : "record of " + std::to_string(length) + " bytes, " +
                                  std::to_string(f.left()) + " left in the chunk");
      return false;
    }
    ++records_;
    chunk_pos_ = at + kRecordHeaderBytes + length;
    const std::uint8_t* body = f.here();
    if (first_pass_) {
      if (op == Op::kSchema) catalogue_.AddSchema(Fields(body, length));
      if (op == Op::kChannel) catalogue_.AddChannel(Fields(body, length));
    } else if (op == Op::kMessage && Message(body, length, InChunk(chunk_offset_, at), message)) {
      return true;
    }
  }
  return false;
}

bool McapSource::Message(const std::uint8_t* body, std::uint64_t length, std::string where,
                         RawMessage& message) {
  if (length < mcap::kMessageHeaderBytes) {
    Corrupt(where, "message record of " + std::to_string(length) + " bytes, shorter than its " +
                       std::to_string(mcap::kMessageHeaderBytes) + "-byte header");
    return false;
  }
  Fields f(body, length);
  const std::uint16_t channel = f.U16();
  f.U32();
  const std::uint64_t log_time = f.U64();
  f.U64();
  const auto topic = topic_of_channel_.find(channel);
  if (topic == topic_of_channel_.end()) {
    Corrupt(where, "message of unknown channel " + std::to_string(channel));
    return false;
  }
  if (topic->second == kNotRead) return false;
  const auto index = static_cast<std::size_t>(topic->second);
  if (!wanted_.empty() && (index >= wanted_.size() || !wanted_[index])) return false;
  if (log_time > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    Corrupt(where, "log time " + std::to_string(log_time) + " ns out of range");
    return false;
  }
  message.topic = index;
  message.log_time_ns = static_cast<std::int64_t>(log_time);
  message.data = f.here();
  message.size = static_cast<std::size_t>(f.left());
  message.where = std::move(where);
  return true;
}

}  // namespace

std::unique_ptr<MessageSource> OpenMcapStorage(std::unique_ptr<ByteInput> input,
                                               BagErrors& errors) {
  return std::make_unique<McapSource>(std::move(input), errors);
}

std::unique_ptr<MessageSource> OpenMcapStorage(const std::string& path, BagErrors& errors) {
  return OpenMcapStorage(std::make_unique<FileInput>(path), errors);
}

}  // namespace navmap::io::bag
