#pragma once
// The end of every tool's main(): an exception becomes `tool: error: <what>` on stderr and the
// exit code of its kind (common/exit_codes.hpp).

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "common/exit_codes.hpp"
#include "navmap/error.hpp"

namespace navmap_apps {

/// A usage, parameter or configuration error found after the flags were read (exit 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The end of a run under --strict at the first corrupt record (exit 4).
class StrictStop : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs `body`; under `strict`, the bad input it stops at (navmap::ParseError) is a StrictStop
/// with the same message.
template <typename Body>
int StopAtFirstCorruptRecord(bool strict, Body&& body) {
  try {
    return body();
  } catch (const navmap::ParseError& e) {
    if (strict) throw StrictStop(e.what());
    throw;
  }
}

/// A tool's main(): returns `run(argc, argv)`, or ends an exception it throws as
/// `tool: error: <what>` with the exit code of its kind: 2 usage, 4 strict stop, 3 bad input
/// (navmap::ParseError), 1 anything else.
template <typename Run>
int Main(const char* tool, int argc, char** argv, Run&& run) {
  const auto fail = [tool](const std::exception& e, int code) {
    std::fprintf(stderr, "%s: error: %s\n", tool, e.what());
    return code;
  };
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    return fail(e, kExitUsage);
  } catch (const StrictStop& e) {
    return fail(e, kExitStrict);
  } catch (const navmap::ParseError& e) {
    return fail(e, kExitInput);
  } catch (const std::exception& e) {
    return fail(e, kExitRuntime);
  }
}

}  // namespace navmap_apps
