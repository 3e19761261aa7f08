// Runs the vct binary for end-to-end tests.
#pragma once

#include <string>

namespace vct::test {

struct RunResult {
    int exitCode = -1;
    std::string out;  // stdout
    std::string err;  // stderr
};

/// Runs `vct <args>` (args already shell-quoted where needed) and captures both streams.
RunResult runVct(const std::string& args);

}  // namespace vct::test
