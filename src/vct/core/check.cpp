#include "vct/core/check.h"

#include <cstdio>
#include <cstdlib>

namespace vct::detail {
void checkFailed(const char* file, int line, const char* expr, const std::string& values) {
    std::fprintf(stderr, "vct: internal error: CHECK(%s) failed at %s:%d%s%s\n", expr, file, line,
                 values.empty() ? "" : ": ", values.c_str());
    std::fflush(stderr);
    std::abort();
}
}  // namespace vct::detail
