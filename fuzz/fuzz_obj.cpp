// libFuzzer target: the OBJ reader (prescan + tinyobjloader + conversion). An input is an OBJ,
// optionally followed by a NUL byte and the text of fuzz.mtl, which the OBJ can name (mtllib).
#include <cstring>

#include "fuzz.h"
#include "vct/core/log.h"
#include "vct/scene/load.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto* nul = static_cast<const uint8_t*>(std::memchr(data, 0, size));
    const size_t objSize = nul != nullptr ? size_t(nul - data) : size;
    const std::string path = vct::fuzz::writeInput("fuzz.obj", data, objSize);
    vct::fuzz::writeInput("fuzz.mtl", nul != nullptr ? nul + 1 : data,
                          nul != nullptr ? size - objSize - 1 : 0);
    vct::Scene scene;
    vct::TextureCache textures(scene);
    (void)vct::loadObj(path, scene, vct::MeshImport{}, textures);
    (void)vct::takeWarnings();  // else the set of warnings said once grows with every input
    return 0;
}
