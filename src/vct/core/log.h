// Warnings for recoverable input problems (missing texture or .mtl): each distinct message is
// printed once to stderr, prefixed "vct: warning: ". Tests read them back with takeWarnings().
#pragma once

#include <string>
#include <vector>

namespace vct {

void warn(const std::string& message);
/// Messages warned since the last call (each distinct message once), for tests.
std::vector<std::string> takeWarnings();
/// Progress and information on stderr (not deduplicated).
void info(const std::string& message);

}  // namespace vct
