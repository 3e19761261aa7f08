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

std::string printableReason(const char* reason) {
    std::string out = reason != nullptr ? reason : "unknown reason";
    for (char& c : out)
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    return out;
}

}  // namespace vct
