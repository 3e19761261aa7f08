// The scene description every pass reads: meshes (object space + worldFromObject), materials,
// textures, lights, camera, environment and render settings. Units: metres; radiometric
// quantities in SI units, linear RGB. World is +Y up, right-handed. The format of the JSON file
// that produces it is docs/scene-format.md.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vct/core/math.h"
#include "vct/scene/animation.h"
#include "vct/scene/texture.h"

namespace vct {

/// The material model everywhere: Lambertian albedo + normalized Phong lobe around the mirror
/// direction, f = albedo/π + specular·(n+2)/(2π)·cos^n(α), + emission + alpha mask. Textures
/// multiply the constant factors. Every surface is two-sided.
struct Material {
    std::string name;
    vec3 albedo{0.8f};
    int albedoTexture = -1;  // index into Scene::textures; rgb multiplies albedo
    vec3 specular{0.0f};
    float exponent = 1.0f;  // Phong exponent n ≥ 0
    vec3 emission{0.0f};    // W/(m²·sr), emitted on both sides
    int emissionTexture = -1;

    // Alpha mask: a texel with alpha < alphaCutoff is a hole (rays pass, no voxel).
    bool alphaMask = false;
    float alphaCutoff = 0.5f;
    float alphaFactor = 1.0f;  // multiplies the texture's alpha (glTF baseColorFactor.a)
    int alphaTexture = -1;
    int alphaChannel = 3;  // 0..3; 3 = alpha, 0 = grey for images without alpha

    int normalTexture = -1;  // tangent-space normal map (linear)
    float normalScale = 1.0f;

    // glTF metallic-roughness, converted per texel when metallicRoughnessTexture is set:
    // albedo = base·(1−metallic), specular = mix(0.04, base, metallic), exponent from roughness.
    bool metallicWorkflow = false;
    float metallic = 0.0f;
    float roughness = 1.0f;
    int metallicRoughnessTexture = -1;  // glTF: roughness in G, metallic in B
};

/// Phong exponent equivalent to a GGX/Beckmann roughness r (glTF: α = r²). Blinn–Phong n =
/// 2/α² − 2 (Walter et al. 2007); a lobe around the mirror direction is about 4× wider than
/// one around the half vector, so n_phong = n_blinn / 4. Clamped to [1, 10000].
float exponentFromRoughness(float roughness);

/// A triangle mesh in object space. Triangles index the vertex arrays; per-vertex arrays are
/// either empty or as long as positions. Empty normals = flat shading from the geometric normal.
struct Mesh {
    std::string name;  // "file.obj:object" for messages
    std::vector<vec3> positions;
    std::vector<vec3> normals;
    std::vector<vec2> uvs;
    std::vector<vec3> colors;           // linear vertex colours, multiply albedo
    std::vector<uint32_t> indices;      // 3 per triangle
    std::vector<uint32_t> materialIds;  // 1 per triangle, into Scene::materials
    // An animated mesh's worldFromObject is placementMatrix of its placement at each instant
    // (animation.h), placement.fileFromObject holding its model file's own transforms; a static
    // mesh's placement holds only the scene file's translate, rotate_deg and scale.
    mat4 worldFromObject{1.0f};
    Placement placement;
    bool dynamic = false;                        // moves: voxelized every frame
    std::shared_ptr<const Animation> animation;  // null: static (shared by the meshes of one file)

    size_t triangleCount() const { return indices.size() / 3; }
};

enum class LightType { Directional, Point, Spot };

struct Light {
    LightType type = LightType::Point;
    vec3 position{0.0f};                // point, spot: world position (m)
    vec3 direction{0.0f, -1.0f, 0.0f};  // directional, spot: unit, from the light into the scene
    vec3 intensity{0.0f};               // point, spot: W/sr
    vec3 irradiance{0.0f};              // directional: W/m² on a surface facing the light
    float cosInner = 1.0f;              // spot: cosines of the half-angles
    float cosOuter = 0.0f;
    std::shared_ptr<const Animation> animation;  // position, direction, intensity, irradiance
};

/// Spot falloff: smoothstep((cosθ − cos outer)/(cos inner − cos outer)); 1 inside inner.
float spotFalloff(const Light& light, float cosTheta);

struct Camera {
    vec3 position{0.0f, 1.0f, 3.0f};
    vec3 target{0.0f, 1.0f, 0.0f};
    vec3 up{0.0f, 1.0f, 0.0f};
    float fovYDeg = 40.0f;                       // full vertical field of view
    std::shared_ptr<const Animation> animation;  // position, target
};

struct Environment {
    vec3 radiance{0.0f};                      // uniform sky, W/(m²·sr); used when map is empty
    std::shared_ptr<const struct Image> map;  // equirectangular, +Y up, linear; may be null
    std::string mapPath;
    float scale = 1.0f;  // multiplies the map
};

struct Bounds {
    vec3 min{std::numeric_limits<float>::max()};
    vec3 max{-std::numeric_limits<float>::max()};
    void extend(vec3 p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    bool empty() const { return min.x > max.x; }
    vec3 center() const { return 0.5f * (min + max); }
    vec3 extent() const { return max - min; }
};

/// Bounds of ConeSettings::photonSpacing, cells.
inline constexpr float kMinPhotonSpacing = 0.25f, kMaxPhotonSpacing = 2.0f;

/// Cone-tracing settings (docs/vct.md), from the scene's render block; command-line flags
/// override them.
struct ConeSettings {
    int diffuseCones = 6;       // one along the normal + a ring at 60°
    float apertureDeg = 60.0f;  // full angle of the diffuse cones
    float stepFactor = 0.5f;    // cone step / cone diameter
    float maxDistance = 0.0f;   // metres; 0 = the voxel region's diagonal
    bool anisotropic = true;    // 6 directional values on the inner octree levels
    float aoStrength = 0.0f;    // 0..1: darken the indirect diffuse light by the cones' AO
    int gatherScale = 1;        // 1, 2, 4: the diffuse cones at 1/scale of the resolution, upsampled
    // Light injection: cells between neighbouring photons of a light view (inject.h). ½ puts
    // about four photons on a cell facing the light; 1, a quarter of the photons, costs no
    // accuracy against the path tracer but makes a moving light's indirect light flicker more
    // (docs/vct.md).
    float photonSpacing = 0.5f;
    // The sky's light on surfaces from the cones' unoccluded part (1 − opacity) × sky, as the
    // diffuse and glossy cones already see it, instead of sampled with shadow rays by the direct
    // pass (16 rays per pixel: most of a sky-lit frame's time).
    bool skyFromCones = false;
};

struct RenderSettings {
    int width = 640;
    int height = 360;
    int voxelResolution = 256;  // R, a power of two in 16..1024
    int bounces = 1;
    std::optional<Bounds> voxelRegion;  // render.voxel_region; absent = fitted to the scene
    ConeSettings cones;
};

struct Scene {
    std::string sourcePath;  // the file it came from, "" for built-in scenes
    Camera camera;
    bool hasCamera = false;  // false: the loader of a bare model makes one
    Environment environment;
    std::vector<Light> lights;
    bool hasLights = false;  // lights came from the file (JSON or glTF)
    std::vector<Mesh> meshes;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    RenderSettings render;

    size_t triangleCount() const;
    size_t vertexCount() const;
    bool hasDynamicMeshes() const;  // some mesh is Mesh::dynamic
    /// World-space bounds of all meshes.
    Bounds worldBounds() const;
};

/// A triangle whose world-space area is 0 (or not finite): kept in the counts, never hit.
size_t countDegenerateTriangles(const Scene& scene);

}  // namespace vct
