/// @file
/// OpenMrptRawlog when MRPT is a loadable module: MRPT and the libraries it pulls in (OpenCV,
/// GDCM, ...) take about 70 ms to load and relocate, which every process linked to them pays at
/// start-up. So libnavmap does not link them; the rawlog reader lives in libnavmap_mrpt, next
/// to libnavmap, and is loaded the first time a rawlog is opened.

#include <dlfcn.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"

namespace navmap::io {
namespace {

using OpenFn = void (*)(const std::string*, const ReaderOptions*, std::unique_ptr<LogReader>*);

// The module's entry point; throws Error (naming the places tried) if it cannot be loaded.
OpenFn LoadModule() {
  static std::once_flag once;
  static OpenFn open = nullptr;
  static std::string error;
  std::call_once(once, [] {
    const char* const name = "libnavmap_mrpt.so";
    std::string tried;
    void* handle = nullptr;
    // Next to libnavmap itself (build tree and installed prefix), then the usual search path.
    Dl_info self{};
    if (dladdr(reinterpret_cast<void*>(&LoadModule), &self) != 0 && self.dli_fname != nullptr) {
      const std::string beside =
          (std::filesystem::path(self.dli_fname).parent_path() / name).string();
      handle = dlopen(beside.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) tried = dlerror();
    }
    if (handle == nullptr) {
      handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) tried += std::string(tried.empty() ? "" : "; ") + dlerror();
    }
    if (handle != nullptr) {
      open = reinterpret_cast<OpenFn>(dlsym(handle, "navmap_mrpt_open_rawlog"));
      if (open == nullptr) tried = dlerror();
    }
    if (open == nullptr) error = "cannot load the MRPT rawlog reader: " + tried;
  });
  if (open == nullptr) throw Error(error);
  return open;
}

}  // namespace

std::unique_ptr<LogReader> OpenRawMrptRawlog(const std::string& path, const ReaderOptions& options) {
  if (options.max_kept_messages < 0) {
    ThrowIfInvalid({{"ReaderOptions.max_kept_messages", std::to_string(options.max_kept_messages),
                     "must be >= 0"}});
  }
  std::unique_ptr<LogReader> reader;
  LoadModule()(&path, &options, &reader);
  return reader;
}

}  // namespace navmap::io
