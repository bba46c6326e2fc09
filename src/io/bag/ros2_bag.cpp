/// @file
/// A ROS 2 bag: its directory, whose metadata.yaml names the storage (sqlite3 or MCAP) and its
/// files, read one after the other as one source; or one storage file alone.
///
/// The topics of the files are merged by name, type and serialization, in the order first
/// seen; their counts come from the metadata (else from the files, when every file states
/// them). rosbag2's message compression with zstd is undone message by message; its file
/// compression is refused. The messages of a bag of several files say which in `where`
/// ("bag_1.db3: row 17"). Without a usable metadata.yaml, a directory with exactly one storage
/// file is read (with a note). A listed file that is missing or not a storage file is corrupt
/// and skipped, unless it is the only one.

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "../open_input.hpp"
#include "decompress.hpp"
#include "mcap_fields.hpp"
#include "message_source.hpp"
#include "ros2_metadata.hpp"

namespace navmap::io::bag {
namespace {

namespace fs = std::filesystem;

enum class Storage { kUnknown, kSqlite, kMcap };

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// By the name, else by the first bytes.
Storage StorageOfFile(const std::string& path) {
  if (EndsWith(path, ".db3")) return Storage::kSqlite;
  if (EndsWith(path, ".mcap")) return Storage::kMcap;
  const std::string head = detail::ReadPrefix(path, 16).value_or("");
  if (head.size() == 16 && std::memcmp(head.data(), "SQLite format 3", 16) == 0) {
    return Storage::kSqlite;
  }
  if (head.size() >= 8 && std::memcmp(head.data(), mcap::kMagic, 8) == 0) return Storage::kMcap;
  return Storage::kUnknown;
}

std::unique_ptr<MessageSource> OpenStorage(const std::string& path, Storage storage,
                                           BagErrors& errors) {
  if (storage == Storage::kSqlite) return OpenSqliteStorage(path, errors);
  if (storage == Storage::kMcap) return OpenMcapStorage(path, errors);
  throw ParseError(path, 0, "neither a rosbag2 sqlite3 file nor an MCAP file");
}

/// The storage files of a bag, and what its metadata says of them.
struct BagPlan {
  std::vector<std::string> files;
  Storage storage = Storage::kUnknown;  ///< kUnknown: by each file's name or bytes
  std::map<std::string, long> counts;
  bool zstd_messages = false;
};

/// The listed file in `dir`: a relative path that stays inside it, else its last part (older
/// bags list it with the bag's folder in front).
std::string StorageFile(const fs::path& dir, const std::string& listed) {
  const fs::path path(listed);
  const bool inside =
      path.is_relative() &&
      std::none_of(path.begin(), path.end(), [](const fs::path& p) { return p == ".."; });
  std::error_code ec;
  if (inside && fs::exists(dir / path, ec)) return (dir / path).string();
  return (dir / path.filename()).string();
}

bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

/// The lone storage file of `dir`, for a bag without a usable metadata.yaml.
BagPlan LoneFile(const std::string& dir, const std::string& why, BagErrors& errors) {
  std::vector<std::string> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().string();
    if ((EndsWith(name, ".db3") || EndsWith(name, ".mcap")) && IsRegularFile(name)) {
      found.push_back(name);
    }
  }
  if (found.size() != 1) {
    throw ParseError(dir, 0, why + "; and " + std::to_string(found.size()) +
                                 " storage files (.db3, .mcap) in the folder, not one");
  }
  errors.Note(why + ": reading the folder's one storage file, " +
              fs::path(found[0]).filename().string());
  BagPlan plan;
  plan.files = found;
  return plan;
}

BagPlan PlanDirectory(const std::string& dir, BagErrors& errors) {
  const std::string yaml = (fs::path(dir) / "metadata.yaml").string();
  Ros2Metadata m;
  std::string why = IsRegularFile(yaml) ? ReadRos2Metadata(yaml, m) : yaml + ": missing";
  if (why.empty() && m.files.empty()) why = yaml + ": no relative_file_paths";
  if (!why.empty()) return LoneFile(dir, why, errors);
  if (m.version < 4 || m.version > 9) {
    errors.Note(yaml + ": version " + std::to_string(m.version) + ", read as versions 4-9");
  }
  BagPlan plan;
  if (m.storage == "sqlite3") {
    plan.storage = Storage::kSqlite;
  } else if (m.storage == "mcap") {
    plan.storage = Storage::kMcap;
  } else if (!m.storage.empty()) {
    throw ParseError(yaml, 0, "storage_identifier \"" + m.storage + "\" not read (sqlite3, mcap)");
  }
  if (m.compression_mode == "message" && m.compression_format == "zstd") {
    plan.zstd_messages = true;
  } else if (!m.compression_mode.empty()) {
    throw ParseError(yaml, 0, "compression_mode \"" + m.compression_mode + "\" (format \"" +
                                  m.compression_format + "\") not read: decompress the bag first "
                                  "(ros2 bag convert)");
  }
  for (const std::string& f : m.files) plan.files.push_back(StorageFile(dir, f));
  plan.counts = std::move(m.counts);
  return plan;
}

/// The storage files one after the other, their topics merged.
class BagSource final : public MessageSource {
 public:
  BagSource(const BagPlan& plan, BagErrors& errors) : errors_(errors), zstd_(plan.zstd_messages) {
    for (const std::string& file : plan.files) {
      try {
        if (!IsRegularFile(file)) throw ParseError(file, 0, "missing or not a regular file");
        const Storage storage =
            plan.storage != Storage::kUnknown ? plan.storage : StorageOfFile(file);
        Add(OpenStorage(file, storage, errors));
        names_.push_back(fs::path(file).filename().string());
      } catch (const ParseError& e) {
        if (plan.files.size() == 1 || errors.strict()) throw;
        errors.Corrupt("storage file " + fs::path(file).filename().string(),
                       std::string(e.what()) + ": skipped");
      }
    }
    if (parts_.empty()) throw ParseError(errors.path(), 0, "no storage file could be opened");
    SetCounts(plan.counts);
  }

  [[nodiscard]] const std::vector<Topic>& topics() const override { return topics_; }
  void Select(const std::vector<bool>& wanted) override {
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      std::vector<bool> local(map_[p].size());
      for (std::size_t i = 0; i < local.size(); ++i) {
        local[i] = map_[p][i] < wanted.size() && wanted[map_[p][i]];
      }
      parts_[p]->Select(local);
    }
  }
  bool Next(RawMessage& message) override;
  [[nodiscard]] double progress() const override {
    if (current_ >= parts_.size()) return 1.0;
    const double part = std::max(0.0, parts_[current_]->progress());
    return (static_cast<double>(current_) + part) / static_cast<double>(parts_.size());
  }
  [[nodiscard]] long records() const override {
    long n = 0;
    for (const auto& p : parts_) n += p->records();
    return n;
  }

 private:
  void Add(std::unique_ptr<MessageSource> part);
  void SetCounts(const std::map<std::string, long>& stated);

  BagErrors& errors_;
  bool zstd_;
  std::vector<std::unique_ptr<MessageSource>> parts_;
  std::vector<std::vector<std::size_t>> map_;  ///< per part: its topic -> ours
  std::vector<std::string> names_;             ///< per part: its file name, for `where`
  std::vector<Topic> topics_;
  std::vector<bool> counted_;  ///< every part stated the topic's count
  std::size_t current_ = 0;
  std::vector<std::uint8_t> plain_;
};

void BagSource::Add(std::unique_ptr<MessageSource> part) {
  std::vector<std::size_t> map;
  for (const Topic& t : part->topics()) {
    const auto same = std::find_if(topics_.begin(), topics_.end(), [&](const Topic& k) {
      return std::tie(k.name, k.type, k.serialization) == std::tie(t.name, t.type, t.serialization);
    });
    const auto index = static_cast<std::size_t>(same - topics_.begin());
    if (same == topics_.end()) {
      topics_.push_back(t);
      topics_.back().message_count = 0;
      counted_.push_back(true);
    }
    if (t.message_count < 0) counted_[index] = false;
    topics_[index].message_count += std::max(0L, t.message_count);
    map.push_back(index);
  }
  parts_.push_back(std::move(part));
  map_.push_back(std::move(map));
}

void BagSource::SetCounts(const std::map<std::string, long>& stated) {
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    const auto count = stated.find(topics_[i].name);
    if (count != stated.end()) {
      topics_[i].message_count = count->second;
    } else if (!counted_[i]) {
      topics_[i].message_count = -1;
    }
  }
}

bool BagSource::Next(RawMessage& message) {
  while (current_ < parts_.size()) {
    if (!parts_[current_]->Next(message)) {
      ++current_;
      continue;
    }
    message.topic = map_[current_][message.topic];
    if (parts_.size() > 1) message.where = names_[current_] + ": " + message.where;
    if (!zstd_) return true;
    const std::string why = DecompressZstd(message.data, message.size, plain_);
    if (!why.empty()) {
      errors_.Corrupt(message.where, "message compression: " + why);
      continue;
    }
    message.data = plain_.data();
    message.size = plain_.size();
    return true;
  }
  return false;
}

}  // namespace

std::unique_ptr<MessageSource> OpenRos2Bag(const std::string& path, BagErrors& errors) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    return std::make_unique<BagSource>(PlanDirectory(path, errors), errors);
  }
  if (EndsWith(path, ".zstd")) {
    throw ParseError(path, 0, "a storage file compressed whole (rosbag2 compression_mode FILE) "
                              "is not read: decompress it first");
  }
  if (!IsRegularFile(path)) throw ParseError(path, 0, "cannot open: no such file or folder");
  return OpenStorage(path, StorageOfFile(path), errors);
}

}  // namespace navmap::io::bag
