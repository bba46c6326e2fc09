/// @file
/// rosbag2's sqlite3 storage: tables `topics` (id, name, type, serialization_format, ...) and
/// `messages` (id, topic_id, timestamp, data), the messages in timestamp order (ties by id).
/// The order is taken without the data (rosbag2's timestamp index serves it; without one,
/// SQLite sorts ids and times only), each row's data then fetched by id.
///
/// The database is opened read-only and immutable (no journal, no lock files next to it), with
/// SQLite's own length limit set to kMaxChunkBytes, so no row can make it allocate more. A row
/// of an unknown topic or a negative time is corrupt and skipped. When SQLite finds the file
/// damaged in the middle of the messages, that is reported and the reading goes on after the
/// last good row once; a second failure there ends the messages.

#include <sqlite3.h>

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "message_source.hpp"

namespace navmap::io::bag {
namespace {

struct DbClose {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StmtFinalize {
  void operator()(sqlite3_stmt* stmt) const { sqlite3_finalize(stmt); }
};
using Db = std::unique_ptr<sqlite3, DbClose>;
using Stmt = std::unique_ptr<sqlite3_stmt, StmtFinalize>;

/// A file: URI for `path`, with the characters a URI path cannot hold escaped.
std::string FileUri(const std::string& path) {
  std::string uri = "file:";
  static const char* kHex = "0123456789ABCDEF";
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '%' || c == '?' || c == '#' || u < 0x21 || u >= 0x7f) {
      uri += '%';
      uri += kHex[u >> 4];
      uri += kHex[u & 0xf];
    } else {
      uri += c;
    }
  }
  return uri + "?mode=ro&immutable=1";
}

std::string Text(sqlite3_stmt* stmt, int column) {
  const unsigned char* text = sqlite3_column_text(stmt, column);
  return text == nullptr ? std::string() : reinterpret_cast<const char*>(text);
}

class SqliteSource final : public MessageSource {
 public:
  SqliteSource(const std::string& path, BagErrors& errors) : errors_(errors) {
    sqlite3* raw = nullptr;
    const int rc = sqlite3_open_v2(FileUri(path).c_str(), &raw,
                                   SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
    db_.reset(raw);
    if (rc != SQLITE_OK) Fail("cannot open as sqlite3: " + Message());
    sqlite3_limit(db_.get(), SQLITE_LIMIT_LENGTH, static_cast<int>(kMaxChunkBytes));
    ReadTopics();
    Stmt last = Prepare("SELECT max(id) FROM messages");
    if (sqlite3_step(last.get()) == SQLITE_ROW) last_id_ = sqlite3_column_int64(last.get(), 0);
  }

  [[nodiscard]] const std::vector<Topic>& topics() const override { return topics_; }
  void Select(const std::vector<bool>& wanted) override { wanted_ = wanted; }
  bool Next(RawMessage& message) override;
  [[nodiscard]] double progress() const override {
    if (done_) return 1.0;
    if (last_id_ <= 0) return -1.0;
    return std::clamp(static_cast<double>(rows_) / static_cast<double>(last_id_), 0.0, 1.0);
  }
  [[nodiscard]] long records() const override { return rows_; }

 private:
  [[noreturn]] void Fail(const std::string& what) { throw ParseError(errors_.path(), 0, what); }
  std::string Message() { return db_ ? sqlite3_errmsg(db_.get()) : "out of memory"; }
  Stmt Prepare(const std::string& sql) {
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(db_.get(), sql.c_str(), -1, &raw, nullptr) != SQLITE_OK) {
      sqlite3_finalize(raw);
      Fail("not a rosbag2 sqlite3 database: " + Message());
    }
    return Stmt(raw);
  }
  void ReadTopics();
  /// The messages query, from after (after_time, after_id) when resuming.
  void Query(bool resume);
  /// The data of row `id` into `message` (data, size, where); false, counted, when it is missing.
  bool ReadData(std::int64_t id, const std::string& where, RawMessage& message);

  BagErrors& errors_;
  Db db_;
  Stmt messages_;  ///< id, topic and time of the rows in order (a sort, if any, without the data)
  Stmt data_;      ///< the data of one row, by id
  std::vector<Topic> topics_;
  std::map<std::int64_t, int> topic_of_id_;  ///< topics.id -> index in topics_, or -1: not read
  std::vector<bool> wanted_;
  std::int64_t last_id_ = 0;
  std::int64_t after_time_ = 0, after_id_ = 0;
  bool resumed_ = false, done_ = false;
  long rows_ = 0;
};

void SqliteSource::ReadTopics() {
  Stmt stmt = Prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id");
  int rc = SQLITE_ROW;
  while ((rc = sqlite3_step(stmt.get())) == SQLITE_ROW) {
    const std::int64_t id = sqlite3_column_int64(stmt.get(), 0);
    Topic topic;
    topic.name = Text(stmt.get(), 1);
    topic.type = Text(stmt.get(), 2);
    topic.serialization = Serialization::kCdr;
    const std::string format = Text(stmt.get(), 3);
    if (format != "cdr") {
      errors_.Note("topic " + topic.name + ": serialization format \"" + format + "\" not read");
      topic_of_id_[id] = -1;
      continue;
    }
    if (topics_.size() >= 65536) Fail("more than 65536 topics");
    topic_of_id_[id] = static_cast<int>(topics_.size());
    topics_.push_back(std::move(topic));
  }
  if (rc != SQLITE_DONE) Fail("table topics: " + Message());
}

void SqliteSource::Query(bool resume) {
  std::string sql = "SELECT id, topic_id, timestamp FROM messages";
  if (resume) sql += " WHERE timestamp > ?1 OR (timestamp = ?1 AND id > ?2)";
  messages_ = Prepare(sql + " ORDER BY timestamp, id");
  if (resume) {
    sqlite3_bind_int64(messages_.get(), 1, after_time_);
    sqlite3_bind_int64(messages_.get(), 2, after_id_);
  }
}

bool SqliteSource::Next(RawMessage& message) {
  if (!messages_ && !done_) {
    Query(false);
    data_ = Prepare("SELECT data FROM messages WHERE id = ?1");
  }
  while (!done_) {
    const int rc = sqlite3_step(messages_.get());
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) {
      errors_.Corrupt("after row " + std::to_string(after_id_), "table messages: " + Message());
      if (resumed_) break;
      resumed_ = true;
      Query(true);
      continue;
    }
    ++rows_;
    sqlite3_stmt* s = messages_.get();
    const std::int64_t id = sqlite3_column_int64(s, 0);
    const std::int64_t topic_id = sqlite3_column_int64(s, 1);
    const std::int64_t time = sqlite3_column_int64(s, 2);
    const std::string where = "row " + std::to_string(id);
    after_time_ = time;
    after_id_ = id;
    const auto topic = topic_of_id_.find(topic_id);
    if (topic == topic_of_id_.end()) {
      errors_.Corrupt(where, "message of unknown topic id " + std::to_string(topic_id));
      continue;
    }
    if (topic->second < 0) continue;
    const auto index = static_cast<std::size_t>(topic->second);
    if (!wanted_.empty() && (index >= wanted_.size() || !wanted_[index])) continue;
    if (time < 0) {
      errors_.Corrupt(where, "negative timestamp " + std::to_string(time));
      continue;
    }
    if (ReadData(id, where, message)) {
      message.topic = index;
      message.log_time_ns = time;
      return true;
    }
  }
  done_ = true;
  messages_.reset();
  data_.reset();
  return false;
}

bool SqliteSource::ReadData(std::int64_t id, const std::string& where, RawMessage& message) {
  sqlite3_reset(data_.get());
  sqlite3_bind_int64(data_.get(), 1, id);
  const int data_rc = sqlite3_step(data_.get());
  if (data_rc != SQLITE_ROW) {
    errors_.Corrupt(where, data_rc == SQLITE_DONE ? std::string("message data not found")
                                                  : "message data: " + Message());
    return false;
  }
  const auto* blob = static_cast<const std::uint8_t*>(sqlite3_column_blob(data_.get(), 0));
  const int size = sqlite3_column_bytes(data_.get(), 0);
  if (blob == nullptr && size > 0) {
    errors_.Corrupt(where, "message data: " + Message());
    return false;
  }
  message.data = blob;  // valid until the next step, in the next call
  message.size = static_cast<std::size_t>(size);
  message.where = where;
  return true;
}

}  // namespace

std::unique_ptr<MessageSource> OpenSqliteStorage(const std::string& path, BagErrors& errors) {
  return std::make_unique<SqliteSource>(path, errors);
}

}  // namespace navmap::io::bag
