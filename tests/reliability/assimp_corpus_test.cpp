// Every .obj, .gltf and .glb of Debian's assimp-testmodels package (assimp's own regression corpus:
// odd number formats, UTF-16 files, glTF 1.0 files, Draco, wrong JSON types, recursive nodes,
// infinities, out-of-range indices...) through `vct info`, each in its own process with a time
// bound: exit code 0 (loaded) or 2 (rejected with a message naming the file), never a signal,
// never a hang. Skips itself when the package is not installed (scripts/install-deps.sh installs it).
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run.h"

namespace vct {
namespace {

namespace fs = std::filesystem;

// Debian installs the models here; VCT_ASSIMP_MODELS points elsewhere.
fs::path modelsDir() {
    const char* env = std::getenv("VCT_ASSIMP_MODELS");
    return env != nullptr ? fs::path(env) : fs::path("/usr/share/assimp/models");
}

// The slowest file takes 0.1 s in a release build; 60 s is for an ASan build on a loaded machine,
// and a file that takes longer is a hang.
constexpr int kSecondsPerFile = 60;

TEST(AssimpCorpus, EveryObjAndGltfLoadsOrIsRejectedWithoutCrashOrHang) {
    const fs::path dir = modelsDir();
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        GTEST_SKIP() << dir << " is absent: install Debian's assimp-testmodels (scripts/install-deps.sh)";
    std::vector<fs::path> files;
    for (const auto& entry : fs::recursive_directory_iterator(dir, ec)) {
        if (!entry.is_regular_file()) continue;
        std::string ext = entry.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        if (ext == ".obj" || ext == ".gltf" || ext == ".glb") files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    ASSERT_FALSE(files.empty()) << "no .obj/.gltf/.glb under " << dir;

    std::map<int, int> byExit;
    for (const fs::path& file : files) {
        SCOPED_TRACE(file.string());
        const auto r = test::runVct("info " + test::shellQuote(file.string()), kSecondsPerFile);
        ++byExit[r.exitCode];
        EXPECT_TRUE(r.exitCode == 0 || r.exitCode == 2) << "exit " << r.exitCode << "\n" << r.err;
        if (r.exitCode == 2) {
            EXPECT_NE(r.err.find(file.filename().string()), std::string::npos) << r.err;
        }
    }
    RecordProperty("files", int(files.size()));
    for (const auto& [code, count] : byExit) RecordProperty("exit_" + std::to_string(code), count);
}

}  // namespace
}  // namespace vct
