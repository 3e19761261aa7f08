// libFuzzer target: the glTF reader (.gltf and .glb alike: the loader tells them by content).
#include "fuzz.h"
#include "vct/core/log.h"
#include "vct/scene/load.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = vct::fuzz::writeInput("fuzz.gltf", data, size);
    vct::Scene scene;
    vct::TextureCache textures(scene);
    (void)vct::loadGltf(path, scene, vct::MeshImport{}, textures);
    (void)vct::takeWarnings();
    return 0;
}
