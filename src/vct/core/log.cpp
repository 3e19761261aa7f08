#include "vct/core/log.h"

#include <cstdio>
#include <mutex>
#include <set>

namespace vct {
namespace {
std::mutex gMutex;
std::set<std::string> gSaid;
std::vector<std::string> gPending;
}  // namespace

void warn(const std::string& message) {
    std::lock_guard lock(gMutex);
    if (!gSaid.insert(message).second) return;
    gPending.push_back(message);
    std::fprintf(stderr, "vct: warning: %s\n", message.c_str());
}

std::vector<std::string> takeWarnings() {
    std::lock_guard lock(gMutex);
    std::vector<std::string> out;
    out.swap(gPending);
    gSaid.clear();
    return out;
}

void info(const std::string& message) {
    std::fprintf(stderr, "%s\n", message.c_str());
}

}  // namespace vct
