/// @file
/// metadata.yaml with yaml-cpp, after checks on the text that keep yaml-cpp from what breaks
/// it: the size (kMaxMetadataBytes) and the nesting (kMaxMetadataDepth, as yaml-cpp parses
/// recursively). yaml-cpp's exceptions become the reason returned.

#include "ros2_metadata.hpp"

#include "../open_input.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <optional>
#include <sstream>

namespace navmap::io::bag {
namespace {

/// The deepest nesting of `text`, over-estimated: per line, its leading run of indentation and
/// block indicators ("- ", "? ", ": ") plus the flow brackets open outside quotes.
int NestingDepth(const std::string& text) {
  int deepest = 0, flow = 0;
  bool line_start = true, prefix = true;
  int prefix_len = 0;
  char quote = 0;
  for (const char c : text) {
    if (c == '\n') {
      line_start = prefix = true;
      prefix_len = 0;
      continue;
    }
    if (line_start && prefix) {
      if (c == ' ' || c == '\t' || c == '-' || c == '?' || c == ':') {
        ++prefix_len;
      } else {
        prefix = false;
      }
    }
    if (quote != 0) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++flow;
    } else if ((c == ']' || c == '}') && flow > 0) {
      --flow;
    }
    deepest = std::max(deepest, prefix_len + flow);
  }
  return deepest;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string Parse(const std::string& text, Ros2Metadata& m) {
  const YAML::Node root = YAML::Load(text);
  if (!root.IsMap()) return "not a YAML map";
  const YAML::Node info = root["rosbag2_bagfile_information"];
  if (!info || !info.IsMap()) return "no rosbag2_bagfile_information";
  m.version = info["version"] ? info["version"].as<int>() : 0;
  if (info["storage_identifier"]) m.storage = info["storage_identifier"].as<std::string>();
  const YAML::Node files = info["relative_file_paths"];
  if (files && !files.IsSequence()) return "relative_file_paths is not a list";
  if (files) {
    for (const YAML::Node& f : files) m.files.push_back(f.as<std::string>());
  }
  const YAML::Node topics = info["topics_with_message_count"];
  if (topics && topics.IsSequence()) {
    for (const YAML::Node& t : topics) {
      const YAML::Node meta = t["topic_metadata"];
      if (!meta || !meta["name"] || !t["message_count"]) continue;
      const auto count = t["message_count"].as<unsigned long long>();
      m.counts[meta["name"].as<std::string>()] = static_cast<long>(
          std::min<unsigned long long>(count, std::numeric_limits<long>::max()));
    }
  }
  if (info["compression_mode"]) {
    m.compression_mode = Lower(info["compression_mode"].as<std::string>());
  }
  if (m.compression_mode == "none") m.compression_mode.clear();
  if (info["compression_format"]) {
    m.compression_format = Lower(info["compression_format"].as<std::string>());
  }
  return {};
}

}  // namespace

std::string ReadRos2Metadata(const std::string& path, Ros2Metadata& metadata) {
  const std::optional<std::string> text = detail::ReadPrefix(path, kMaxMetadataBytes + 1);
  if (!text) return path + ": cannot open";
  return ParseRos2Metadata(path, *text, metadata);
}

std::string ParseRos2Metadata(const std::string& path, const std::string& text,
                              Ros2Metadata& metadata) {
  if (text.size() > kMaxMetadataBytes) {
    return path + ": over the limit of " + std::to_string(kMaxMetadataBytes) + " bytes";
  }
  if (text.find('\0') != std::string::npos) return path + ": binary, not YAML";
  const int depth = NestingDepth(text);
  if (depth > kMaxMetadataDepth) {
    return path + ": nested " + std::to_string(depth) + " deep, over the limit of " +
           std::to_string(kMaxMetadataDepth);
  }
  try {
    Ros2Metadata parsed;
    const std::string why = Parse(text, parsed);
    if (!why.empty()) return path + ": " + why;
    metadata = std::move(parsed);
    return {};
  } catch (const YAML::Exception& e) {
    if (e.mark.is_null()) return path + ": " + e.msg;
    return path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
  } catch (const std::exception& e) {
    return path + ": " + e.what();
  }
}

}  // namespace navmap::io::bag
