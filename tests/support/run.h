// Runs the vct binary for end-to-end tests.
#pragma once

#include <string>

namespace vct::test {

struct RunResult {
    int exitCode = -1;
    std::string out;  // stdout
    std::string err;  // stderr
};

/// Runs `vct <args>` (args already shell-quoted where needed) and captures both streams. The
/// exit code of a process killed by signal N is 128 + N.
RunResult runVct(const std::string& args);

/// The same under coreutils `timeout`: a run past `seconds` is killed; its exit code is then 124
/// (or 137 if it ignored the TERM signal and was killed 5 s later).
RunResult runVct(const std::string& args, int seconds);

/// A string in single quotes for the shell (file names with spaces or non-UTF-8 bytes).
std::string shellQuote(const std::string& s);

}  // namespace vct::test
