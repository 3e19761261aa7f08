// Scene loaders. Each appends meshes, materials and textures to a Scene; errors name the file
// and the place (line, accessor, JSON pointer). A missing mesh file, a mesh file that cannot be
// parsed or holds no triangles is an Error; a missing .mtl or texture is a warning (said once,
// see core/log.h) and a fallback: the default material, or the constant colour.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vct/core/result.h"
#include "vct/scene/scene.h"

namespace vct {

/// How one mesh file enters the scene.
struct MeshImport {
    mat4 worldFromFile{1.0f};  // applied on top of the file's own node transforms
    bool dynamic = false;
};

/// Loads each texture file once per scene; a file that cannot be read is warned about once and
/// gives -1 (the caller falls back to the constant factor).
class TextureCache {
  public:
    using Key = std::pair<std::string, bool>;  // path, sRGB
    explicit TextureCache(Scene& scene) : scene_(scene) {}
    /// Decodes the listed files that are not loaded yet, in parallel, for the get() calls that
    /// follow; those then give the same indices and warnings, in the same order, as without.
    /// (Decoded one after another, a heavily textured scene's images dominate its load time.)
    void prefetch(const std::vector<Key>& files);
    int get(const std::string& path, bool srgb);
    /// For embedded images (glTF buffers / data URIs): 8-bit pixels already decoded.
    int add(Texture texture);

  private:
    Scene& scene_;
    std::map<Key, int> byPath_;
    std::map<Key, Result<Texture>> prefetched_;  // decoded, not yet taken by get()
};

/// OBJ + MTL (tinyobjloader): Kd, Ks, Ns, Ke, map_Kd, map_d (mask, cutoff 0.5), map_bump/bump
/// (when the image is a normal map). v of the texture coordinates is flipped to the top-left
/// convention of texture.h.
Status loadObj(const std::string& path, Scene& scene, const MeshImport& import, TextureCache& textures);

/// glTF 2.0 (.gltf / .glb, tinygltf): meshes under the default scene's node hierarchy,
/// pbrMetallicRoughness, emissive, alphaMode MASK, normalTexture, vertex colours; the first
/// camera and the KHR_lights_punctual lights (photometric units ÷ 683 lm/W) when the scene has
/// none yet (scene.hasCamera / scene.hasLights).
Status loadGltf(const std::string& path, Scene& scene, const MeshImport& import, TextureCache& textures);

/// Loads a scene: a scene JSON (docs/scene-format.md) or a bare .obj/.gltf/.glb, for which a
/// default camera, sun and sky are made (see applyBareModelDefaults).
Result<Scene> loadScene(const std::string& path);

/// Parses a scene JSON document; `path` names it in messages and resolves relative mesh files.
Result<Scene> parseSceneJson(const std::string& text, const std::string& path);

/// For a bare model: camera on the +Z side looking at the centre of the bounds, fov 40°,
/// framing the bounding sphere; a sun along (−0.3, −1, −0.5) of 3 W/m²; a sky of 0.3 W/(m²·sr).
/// Keeps a camera or lights the file brought.
void applyBareModelDefaults(Scene& scene);

/// The built-in demo: the Cornell box from Cornell's published measurements (mm → m), white
/// 0.73, red (0.63, 0.065, 0.05), green (0.14, 0.45, 0.09), a point light under the ceiling.
Scene makeCornellBox();

}  // namespace vct
