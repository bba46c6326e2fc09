#pragma once
// The exit codes of every tool, one meaning each (the table in README.md, "Exit codes").

namespace navmap_apps {

constexpr int kExitOk = 0;       ///< done; what was skipped is in the summary
constexpr int kExitRuntime = 1;  ///< runtime error, e.g. an output cannot be written
constexpr int kExitUsage = 2;    ///< usage, parameter or configuration error
constexpr int kExitInput = 3;    ///< bad input: an unreadable or invalid file
constexpr int kExitStrict = 4;   ///< --strict stopped at the first corrupt record
constexpr int kExitNoMatch = 5;  ///< navmap_eval: no relation matched a trajectory pose

}  // namespace navmap_apps
