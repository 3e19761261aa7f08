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

/// A library's failure reason (stb's can quote input bytes, such as an unknown PNG chunk's type)
/// with every byte outside printable ASCII shown as '?', so that no message carries raw input to
/// the terminal; "unknown reason" for a null pointer.
std::string printableReason(const char* reason);

}  // namespace vct
