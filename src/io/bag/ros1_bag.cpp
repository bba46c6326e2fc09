/// @file
/// ROS 1 bags, format 2.0 (http://wiki.ros.org/Bags/Format/2.0): "#ROSBAG V2.0\n", then
/// records of (uint32 header length, header fields "name=value", uint32 data length, data).
/// The bag header (op 3) gives the position of the index: the connection records (op 7) and
/// one chunk info (op 6) per chunk. Chunks (op 5) hold connection and message (op 2) records,
/// stored, bz2 or lz4; index records (op 4) follow each chunk.
///
/// With a sound index the chunks are read at the positions it gives, so a damaged chunk is
/// skipped and the next one read. Without one (a recording cut short leaves index_pos 0), the
/// file is read in order, connections first in a pass of their own; after a damaged record the
/// reader looks for the next chunk record.

#include <algorithm>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "byte_input.hpp"
#include "decompress.hpp"
#include "message_source.hpp"
#include "navmap/error.hpp"

namespace navmap::io::bag {
namespace {

constexpr std::size_t kMagicSize = sizeof(kRos1Magic) - 1;
/// A record header: a few fields, but a connection's message definition can be tens of KiB.
constexpr std::uint32_t kMaxHeaderBytes = 1u << 20;

enum Op : std::uint8_t {
  kMessage = 2,
  kBagHeader = 3,
  kIndex = 4,
  kChunk = 5,
  kChunkInfo = 6,
  kConnection = 7,
};

std::uint32_t U32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
         std::uint32_t{p[3]} << 24;
}
std::uint64_t U64(const std::uint8_t* p) { return U32(p) | std::uint64_t{U32(p + 4)} << 32; }

/// The fields of a record header (or of a connection record's data, which has the same form).
/// Returns "" or why the bytes are not a field list.
std::string ParseFields(const std::uint8_t* p, std::size_t n,
                        std::map<std::string, std::string_view>& fields) {
  fields.clear();
  std::size_t pos = 0;
  while (pos < n) {
    if (n - pos < 4) return "header field length cut off";
    const std::uint32_t len = U32(p + pos);
    pos += 4;
    if (len > n - pos) return "header field of " + std::to_string(len) + " bytes overruns the header";
    const std::string_view field(reinterpret_cast<const char*>(p + pos), len);
    pos += len;
    const std::size_t eq = field.find('=');
    if (eq == std::string_view::npos || eq == 0) return "header field without a name";
    fields[std::string(field.substr(0, eq))] = field.substr(eq + 1);
  }
  return {};
}

std::optional<std::uint8_t> OpOf(const std::map<std::string, std::string_view>& fields) {
  const auto it = fields.find("op");
  if (it == fields.end() || it->second.size() != 1) return std::nullopt;
  return static_cast<std::uint8_t>(it->second[0]);
}

std::optional<std::uint32_t> U32Field(const std::map<std::string, std::string_view>& f,
                                      const char* name) {
  const auto it = f.find(name);
  if (it == f.end() || it->second.size() != 4) return std::nullopt;
  return U32(reinterpret_cast<const std::uint8_t*>(it->second.data()));
}
std::optional<std::uint64_t> U64Field(const std::map<std::string, std::string_view>& f,
                                      const char* name) {
  const auto it = f.find(name);
  if (it == f.end() || it->second.size() != 8) return std::nullopt;
  return U64(reinterpret_cast<const std::uint8_t*>(it->second.data()));
}

std::string Offset(std::uint64_t at) { return "offset " + std::to_string(at); }

/// A record read from the file or from a chunk: its header fields and data.
struct Record {
  std::map<std::string, std::string_view> fields;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

/// Parses the record at `pos` of `buf` (size n); on success advances pos past it.
std::string ParseRecordAt(const std::uint8_t* buf, std::size_t n, std::size_t& pos, Record& rec) {
  if (n - pos < 4) return "record header length cut off";
  const std::uint32_t header_len = U32(buf + pos);
  if (header_len > kMaxHeaderBytes || header_len > n - pos - 4) {
    return "record header of " + std::to_string(header_len) + " bytes overruns its chunk";
  }
  if (std::string why = ParseFields(buf + pos + 4, header_len, rec.fields); !why.empty()) return why;
  std::size_t at = pos + 4 + header_len;
  if (n - at < 4) return "record data length cut off";
  const std::uint32_t data_len = U32(buf + at);
  if (data_len > n - at - 4) {
    return "record data of " + std::to_string(data_len) + " bytes overruns its chunk";
  }
  rec.data = buf + at + 4;
  rec.size = data_len;
  pos = at + 4 + data_len;
  return {};
}

class Ros1Bag final : public MessageSource {
 public:
  Ros1Bag(std::unique_ptr<ByteInput> input, const std::string& path, BagErrors& errors)
      : path_(path), errors_(errors), input_(std::move(input)), file_size_(input_->size()) {
    char magic[kMagicSize];
    if (!ReadAt(0, magic, kMagicSize) || std::memcmp(magic, kRos1Magic, kMagicSize) != 0) {
      throw ParseError(path, 0, "not a ROS 1 bag (no \"#ROSBAG V2.0\" line)");
    }
    pos_ = kMagicSize;
    ReadBagHeader();
    if (!ReadIndex()) FindConnections();
  }
  [[nodiscard]] const std::vector<Topic>& topics() const override { return topics_; }
  void Select(const std::vector<bool>& wanted) override { wanted_ = wanted; }
  [[nodiscard]] double progress() const override {
    return file_size_ > 0 ? static_cast<double>(std::min(pos_, file_size_)) / static_cast<double>(file_size_) : 1.0;
  }
  [[nodiscard]] long records() const override { return records_; }

  bool Next(RawMessage& message) override {
    for (;;) {
      while (chunk_pos_ < chunk_.size()) {
        Record rec;
        const std::size_t at = chunk_pos_;
        if (std::string why = ParseRecordAt(chunk_.data(), chunk_.size(), chunk_pos_, rec); !why.empty()) {
          Report(ChunkWhere(at), why + "; the rest of the chunk is skipped");
          chunk_.clear();
          break;
        }
        ++records_;
        const std::optional<std::uint8_t> op = OpOf(rec.fields);
        if (op == kConnection) {
          AddConnection(rec, ChunkWhere(at));
        } else if (op == kMessage) {
          if (MessageFrom(rec, ChunkWhere(at), message)) return true;
        } else {
          Report(ChunkWhere(at), "a record of op " + (op ? std::to_string(*op) : "?") +
                                     " inside a chunk: skipped");
        }
      }
      chunk_.clear();
      chunk_pos_ = 0;
      if (!NextChunk()) return false;
    }
  }

 private:
  std::string ChunkWhere(std::size_t in_chunk) const {
    return "chunk at " + Offset(chunk_offset_) + ", record at byte " + std::to_string(in_chunk);
  }

  bool ReadAt(std::uint64_t at, void* out, std::size_t n) { return input_->Read(at, out, n); }

  /// Reads the top-level record at `at` into header_ / data_ (data only if `with_data`).
  /// Returns "" or why it failed; `truncated` tells a file that ends inside it.
  std::string ReadTopRecord(std::uint64_t at, Record& rec, std::uint64_t& next, bool& truncated,
                            bool with_data = true) {
    truncated = false;
    std::uint8_t len[4];
    if (!ReadAt(at, len, 4)) {
      truncated = true;
      return "the file ends inside a record header length";
    }
    const std::uint32_t header_len = U32(len);
    if (header_len > kMaxHeaderBytes) return "record header of " + std::to_string(header_len) + " bytes";
    header_.resize(header_len + 4);
    if (!ReadAt(at + 4, header_.data(), header_len + 4)) {
      truncated = true;
      return "the file ends inside a record header";
    }
    if (std::string why = ParseFields(header_.data(), header_len, rec.fields); !why.empty()) return why;
    const std::uint32_t data_len = U32(header_.data() + header_len);
    const std::uint64_t data_at = at + 8 + header_len;
    if (data_len > kMaxChunkBytes) return "record data of " + std::to_string(data_len) + " bytes exceeds the limit";
    if (data_at + data_len > file_size_) {
      truncated = true;
      return "the file ends inside a record's data (" + std::to_string(data_len) + " bytes)";
    }
    next = data_at + data_len;
    if (with_data) {
      data_.resize(data_len);
      if (!ReadAt(data_at, data_.data(), data_len)) {
        truncated = true;
        return "cannot read a record's data";
      }
      rec.data = data_.data();
      rec.size = data_len;
    }
    return {};
  }

  void ReadBagHeader() {
    Record rec;
    bool truncated = false;
    std::uint64_t next = 0;
    const std::string why = ReadTopRecord(pos_, rec, next, truncated, false);
    if (!why.empty() || OpOf(rec.fields) != kBagHeader) {
      errors_.Corrupt(Offset(pos_), why.empty() ? "the first record is not the bag header" : why);
      return;  // read in order from here
    }
    pos_ = next;
    index_pos_ = U64Field(rec.fields, "index_pos").value_or(0);
    chunk_count_ = U32Field(rec.fields, "chunk_count").value_or(0);
  }

  /// Reads the connections and chunk infos at index_pos; false when there is no sound index.
  bool ReadIndex() {
    if (index_pos_ < pos_ || index_pos_ >= file_size_ || chunk_count_ == 0) {
      if (index_pos_ == 0) errors_.Note("no index (the recording was not closed): the bag is read in order");
      return false;
    }
    std::vector<Topic> topics;
    std::map<std::uint32_t, std::size_t> by_conn;
    std::vector<std::uint64_t> chunks;
    std::uint64_t at = index_pos_;
    while (at < file_size_) {
      Record rec;
      bool truncated = false;
      std::uint64_t next = 0;
      if (std::string why = ReadTopRecord(at, rec, next, truncated); !why.empty()) {
        errors_.Corrupt(Offset(at), "index: " + why + "; the bag is read in order");
        return false;
      }
      const std::optional<std::uint8_t> op = OpOf(rec.fields);
      if (op == kConnection) {
        ++records_;
        if (!AddConnection(rec, Offset(at))) return false;
      } else if (op == kChunkInfo) {
        ++records_;
        const std::optional<std::uint64_t> chunk_pos = U64Field(rec.fields, "chunk_pos");
        if (!chunk_pos || *chunk_pos < pos_ || *chunk_pos >= index_pos_) {
          errors_.Corrupt(Offset(at), "index: a chunk info without a sound chunk_pos; the bag is read in order");
          return false;
        }
        chunks.push_back(*chunk_pos);
        for (std::size_t k = 0; k + 8 <= rec.size; k += 8) {
          const auto it = conn_topic_.find(U32(rec.data + k));
          if (it != conn_topic_.end()) {
            long& count = topics_[it->second].message_count;
            count = std::max(0L, count) + static_cast<long>(U32(rec.data + k + 4));
          }
        }
      } else {
        errors_.Corrupt(Offset(at), "index: a record of op " + (op ? std::to_string(*op) : "?") +
                                        "; the bag is read in order");
        return false;
      }
      at = next;
    }
    chunks_ = std::move(chunks);
    indexed_ = true;
    return true;
  }

  /// No index: the connections from a first pass over every chunk, which reports nothing (the
  /// pass that reads the messages reports what is damaged).
  void FindConnections() {
    indexed_ = false;
    chunks_.clear();
    const std::uint64_t start = pos_;
    first_pass_ = true;
    while (NextChunk()) {
      for (std::size_t p = 0; p < chunk_.size();) {
        Record rec;
        const std::size_t at = p;
        if (!ParseRecordAt(chunk_.data(), chunk_.size(), p, rec).empty()) break;
        if (OpOf(rec.fields) == kConnection) AddConnection(rec, ChunkWhere(at));
      }
    }
    first_pass_ = false;
    for (Topic& t : topics_) t.message_count = -1;
    pos_ = start;
    chunk_.clear();
    chunk_pos_ = 0;
    records_ = 0;
  }

  /// Registers a connection record (its data is a field list with topic and type).
  bool AddConnection(const Record& rec, const std::string& where) {
    const std::optional<std::uint32_t> conn = U32Field(rec.fields, "conn");
    std::map<std::string, std::string_view> info;
    const std::string why = ParseFields(rec.data, rec.size, info);
    if (!conn || !why.empty() || info.count("type") == 0) {
      Report(where, "connection record without conn, topic or type");
      return false;
    }
    if (conn_topic_.count(*conn) != 0) return true;  // in the index and again in a chunk
    const auto topic = info.count("topic") != 0 ? info.at("topic") : rec.fields.count("topic") != 0 ? rec.fields.at("topic") : std::string_view();
    Topic t;
    t.name = std::string(topic);
    t.type = std::string(info.at("type"));
    t.serialization = Serialization::kRos1;
    conn_topic_[*conn] = topics_.size();
    topics_.push_back(std::move(t));
    return true;
  }

  bool MessageFrom(const Record& rec, const std::string& where, RawMessage& message) {
    const std::optional<std::uint32_t> conn = U32Field(rec.fields, "conn");
    const std::optional<std::uint64_t> time = U64Field(rec.fields, "time");
    if (!conn || !time) {
      Report(where, "message record without conn or time");
      return false;
    }
    const auto it = conn_topic_.find(*conn);
    if (it == conn_topic_.end()) {
      Report(where, "message of connection " + std::to_string(*conn) + ", which no connection record declares");
      return false;
    }
    if (it->second < wanted_.size() && !wanted_[it->second]) return false;
    const std::uint64_t sec = *time & 0xffffffffu, nsec = *time >> 32;
    if (nsec >= 1000000000u) {
      Report(where, "message time with " + std::to_string(nsec) + " ns");
      return false;
    }
    message.topic = it->second;
    message.log_time_ns = static_cast<std::int64_t>(sec * 1000000000u + nsec);
    message.data = rec.data;
    message.size = rec.size;
    message.where = where;
    return true;
  }

  void Report(const std::string& where, const std::string& what, bool truncated = false) {
    if (first_pass_) return;
    if (truncated) {
      errors_.Truncated(where, what);
    } else {
      errors_.Corrupt(where, what);
    }
  }

  /// Loads the next chunk into chunk_; false at the end.
  bool NextChunk() {
    if (indexed_) {
      while (next_chunk_ < chunks_.size()) {
        const std::uint64_t at = chunks_[next_chunk_++];
        if (LoadChunk(at)) return true;
      }
      pos_ = file_size_;
      return false;
    }
    while (pos_ < file_size_) {
      Record rec;
      bool truncated = false;
      std::uint64_t next = 0;
      const std::uint64_t at = pos_;
      const std::string why = ReadTopRecord(at, rec, next, truncated, false);
      if (!why.empty()) {
        Report(Offset(at), why, truncated);
        if (truncated || !Resync(at + 1)) {
          pos_ = file_size_;
          return false;
        }
        continue;
      }
      pos_ = next;
      const std::optional<std::uint8_t> op = OpOf(rec.fields);
      if (op == kChunk) {
        if (LoadChunk(at)) return true;
      } else if (op == kIndex || op == kConnection || op == kChunkInfo) {
        ++records_;  // an index after a chunk; or the index at the end, read before
      } else {
        Report(Offset(at), "a record of op " + (op ? std::to_string(*op) : "?") + " between chunks: skipped");
      }
    }
    return false;
  }

  /// After a damaged record: the next chunk record at or after `from`.
  bool Resync(std::uint64_t from) {
    static constexpr char kOpChunk[] = {4, 0, 0, 0, 'o', 'p', '=', 5};
    std::vector<std::uint8_t> window(1 << 16);
    for (std::uint64_t at = from; at < file_size_;) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(window.size(), file_size_ - at));
      if (!ReadAt(at, window.data(), n)) return false;
      for (std::size_t k = 0; k + sizeof(kOpChunk) <= n; ++k) {
        if (std::memcmp(window.data() + k, kOpChunk, sizeof(kOpChunk)) != 0) continue;
        // The record starts before its header's fields: try the starts that put this field
        // inside a sound header of a chunk record.
        for (std::uint64_t back = 4; back <= 256 && back <= at + k; back += 1) {
          const std::uint64_t start = at + k - back;
          if (start < from) break;
          Record rec;
          bool truncated = false;
          std::uint64_t next = 0;
          if (ReadTopRecord(start, rec, next, truncated, false).empty() && OpOf(rec.fields) == kChunk) {
            pos_ = start;
            return true;
          }
        }
      }
      if (n < window.size()) break;
      at += n - sizeof(kOpChunk);
    }
    return false;
  }

  /// Reads and decompresses the chunk record at `at`; false (reported) when it is damaged.
  bool LoadChunk(std::uint64_t at) {
    chunk_offset_ = at;
    Record rec;
    bool truncated = false;
    std::uint64_t next = 0;
    if (std::string why = ReadTopRecord(at, rec, next, truncated); !why.empty()) {
      Report(Offset(at), why, truncated);
      return false;
    }
    ++records_;
    if (OpOf(rec.fields) != kChunk) {
      Report(Offset(at), "the index points at a record that is not a chunk");
      return false;
    }
    const auto compression = rec.fields.find("compression");
    const std::optional<std::uint32_t> size = U32Field(rec.fields, "size");
    if (compression == rec.fields.end() || !size) {
      Report(Offset(at), "chunk without compression or size");
      return false;
    }
    if (std::string why = Decompress(std::string(compression->second), rec.data, rec.size, *size, chunk_);
        !why.empty()) {
      Report(Offset(at), "chunk: " + why);
      chunk_.clear();
      return false;
    }
    chunk_pos_ = 0;
    pos_ = std::max(pos_, next);
    return true;
  }

  std::string path_;
  BagErrors& errors_;
  std::unique_ptr<ByteInput> input_;
  std::uint64_t file_size_ = 0;
  std::uint64_t pos_ = 0;  ///< the next top-level record (reading in order)
  std::uint64_t index_pos_ = 0;
  std::uint32_t chunk_count_ = 0;
  bool indexed_ = false;
  std::vector<std::uint64_t> chunks_;  ///< chunk positions from the index
  std::size_t next_chunk_ = 0;
  std::vector<Topic> topics_;
  std::map<std::uint32_t, std::size_t> conn_topic_;
  std::vector<bool> wanted_;
  std::vector<std::uint8_t> header_, data_, chunk_;
  std::size_t chunk_pos_ = 0;
  std::uint64_t chunk_offset_ = 0;
  long records_ = 0;
  bool first_pass_ = false;  ///< FindConnections: nothing is reported
};

}  // namespace

std::unique_ptr<MessageSource> OpenRos1Bag(const std::string& path, BagErrors& errors) {
  return std::make_unique<Ros1Bag>(std::make_unique<FileInput>(path), path, errors);
}

std::unique_ptr<MessageSource> OpenRos1BagBuffer(std::string_view data, const std::string& name,
                                                 BagErrors& errors) {
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(data.data());
  return std::make_unique<Ros1Bag>(std::make_unique<MemoryInput>(bytes, data.size()), name, errors);
}

}  // namespace navmap::io::bag
