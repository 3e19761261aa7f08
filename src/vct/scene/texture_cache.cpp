#include <algorithm>
#include <optional>

#include <tbb/parallel_for.h>

#include "vct/core/log.h"
#include "vct/scene/load.h"

namespace vct {

void TextureCache::prefetch(const std::vector<Key>& files) {
    std::vector<Key> todo;
    for (const Key& key : files)
        if (!byPath_.contains(key) && !prefetched_.contains(key) &&
            std::find(todo.begin(), todo.end(), key) == todo.end())
            todo.push_back(key);
    std::vector<std::optional<Result<Texture>>> loaded(todo.size());
    tbb::parallel_for(size_t(0), todo.size(),
                      [&](size_t i) { loaded[i].emplace(loadTexture(todo[i].first, todo[i].second)); });
    for (size_t i = 0; i < todo.size(); ++i) prefetched_.emplace(todo[i], std::move(*loaded[i]));
}

int TextureCache::get(const std::string& path, bool srgb) {
    const auto key = std::make_pair(path, srgb);
    if (auto it = byPath_.find(key); it != byPath_.end()) return it->second;
    const auto pre = prefetched_.find(key);
    Result<Texture> tex = pre != prefetched_.end() ? std::move(pre->second) : loadTexture(path, srgb);
    if (pre != prefetched_.end()) prefetched_.erase(pre);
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
