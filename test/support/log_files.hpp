#pragma once
// What the log reader tests share: the paths of the logs, reading a whole log with its
// diagnostics, counting beams, FLASER lines, and a fixture writing files of its own.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "support/file_test.hpp"

namespace navmap_test {

inline std::string RawlogPath() {
  return std::string(NAVMAP_DATA_DIR) + "/sena_telecom_one_loop.rawlog";
}

/// The path of a log in ../shared/data, or "" when it is absent.
inline std::string SharedLog(const std::string& relative) {
  const std::string path = std::string(NAVMAP_SHARED_DATA_DIR) + "/" + relative;
  return std::filesystem::is_regular_file(path) ? path : std::string();
}

/// Everything a reader reports, for failure messages.
inline std::string Describe(const navmap::io::ReadDiagnostics& d) {
  std::ostringstream out;
  out << "records=" << d.records << " scans=" << d.scans << " odometry=" << d.odometry
      << " corrupt=" << d.corrupt << " truncated=" << d.truncated << " ignored={";
  for (const auto& [name, count] : d.ignored) out << name << ":" << count << " ";
  out << "} messages:";
  for (const auto& m : d.messages) out << "\n  " << m;
  return out.str();
}

struct Contents {
  std::vector<navmap::Scan> scans;
  navmap::io::ReadDiagnostics diagnostics;
};

inline Contents ReadAll(navmap::io::LogReader& reader) {
  Contents contents;
  navmap::Scan scan;
  while (reader.Next(scan)) contents.scans.push_back(scan);
  contents.diagnostics = reader.diagnostics();
  return contents;
}

inline Contents ReadAll(const std::string& path, const navmap::io::ReaderOptions& options = {}) {
  const auto reader = navmap::io::OpenLog(path, options);
  return ReadAll(*reader);
}

inline long CountStatus(const navmap::Scan& scan, navmap::BeamStatus status) {
  long count = 0;
  for (const navmap::BeamStatus s : scan.status) count += s == status ? 1 : 0;
  return count;
}

inline bool AnglesIncrease(const navmap::Scan& scan) {
  for (std::size_t i = 1; i < scan.size(); ++i) {
    if (!(scan.angles_rad[i] > scan.angles_rad[i - 1])) return false;
  }
  return true;
}

/// A FLASER line with the given readings; odometry "1 2 0.5" unless given.
inline std::string Flaser(const std::vector<std::string>& readings, const std::string& stamp,
                          const std::string& odom = "1 2 0.5") {
  std::string line = "FLASER " + std::to_string(readings.size());
  for (const auto& r : readings) line += " " + r;
  return line + " 1 2 0.5 " + odom + " " + stamp + " host " + stamp + "\n";
}

/// Tests that write files get a fresh directory of their own.
class IoFileTest : public FileTest {
 protected:
  IoFileTest() : FileTest("navmap_io_test_") {}
  /// Writes the first `fraction` of the bytes of `source`.
  std::string WritePrefix(const std::string& name, const std::string& source, double fraction) {
    std::ifstream in(source, std::ios::binary);
    const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto size = static_cast<std::size_t>(fraction * static_cast<double>(all.size()));
    return Write(name, all.substr(0, size));
  }
};

}  // namespace navmap_test
