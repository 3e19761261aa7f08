#include "support/run.h"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "support/test_scenes.h"

namespace vct::test {

namespace {

RunResult run(const std::string& prefix, const std::string& args) {
    TempDir dir;
    const std::string out = dir.file("stdout"), err = dir.file("stderr");
    const std::string cmd =
            prefix + std::string(VCT_CLI_PATH) + " " + args + " >" + out + " 2>" + err + " </dev/null";
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    auto slurp = [](const std::string& p) {
        std::ifstream in(p);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    };
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

}  // namespace

RunResult runVct(const std::string& args) {
    return run("", args);
}

RunResult runVct(const std::string& args, int seconds) {
    return run("timeout -k 5 " + std::to_string(seconds) + " ", args);
}

std::string shellQuote(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

}  // namespace vct::test
