#include "vct/core/log.h"
#include "vct/scene/load.h"

namespace vct {

int TextureCache::get(const std::string& path, bool srgb) {
    const auto key = std::make_pair(path, srgb);
    if (auto it = byPath_.find(key); it != byPath_.end()) return it->second;
    Result<Texture> tex = loadTexture(path, srgb);
    int index = -1;
    if (tex.ok()) {
        index = add(std::move(tex).value());
    } else {
        warn(tex.error().message + "; using the constant colour");
    }
    byPath_[key] = index;
    return index;
}

int TextureCache::add(Texture texture) {
    scene_.textures.push_back(std::move(texture));
    return int(scene_.textures.size()) - 1;
}

}  // namespace vct
