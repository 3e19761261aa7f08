// libFuzzer target: the scene JSON parser. The document is taken to live in
// tests/data/malformed/json (it is never written there), so that the relative mesh and map paths
// of the seeds (../obj/degenerate.obj, ../image/good.exr) name real corpus files and the loaders
// behind the parser run too.
#include <string>

#include "vct/core/log.h"
#include "vct/scene/load.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const std::string path = VCT_SOURCE_DIR "/tests/data/malformed/json/fuzz.json";
    (void)vct::parseSceneJson(std::string(reinterpret_cast<const char*>(data), size), path);
    (void)vct::takeWarnings();
    return 0;
}
