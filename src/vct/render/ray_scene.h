// Ray queries against the scene's triangles (Embree 3), in world space (metres). Alpha-masked
// texels are holes: Embree's filter callbacks reject hits on them, so rays pass through without
// a bounce. The world-space copies of the geometry kept here are what the shading code reads.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "vct/core/math.h"
#include "vct/scene/scene.h"

namespace vct {

struct Ray {
    vec3 origin;
    vec3 dir;  // need not be unit; t is in units of |dir|
    float tMin = 0.0f;
    float tMax = std::numeric_limits<float>::infinity();
};

struct Hit {
    float t = std::numeric_limits<float>::infinity();
    uint32_t mesh = UINT32_MAX;  // index into Scene::meshes
    uint32_t triangle = 0;
    float u = 0.0f, v = 0.0f;  // barycentrics of vertices 1 and 2
    bool valid() const { return mesh != UINT32_MAX; }
};

/// World-space geometry of one mesh (positions and normals after worldFromObject).
struct WorldMesh {
    std::vector<vec3> positions;
    std::vector<vec3> normals;  // empty = flat
};

class RayScene {
  public:
    explicit RayScene(const Scene& scene);
    ~RayScene();
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;

    Hit intersect(const Ray& ray) const;
    /// The same for up to 8 rays at once (count ≤ 8), as one Embree packet: rays that start near
    /// each other and run nearly parallel (a light's view) share most of their traversal.
    void intersect8(const Ray* rays, int count, Hit* hits) const;
    /// The same for up to 16 rays (count ≤ 16): a light view's photons, parallel rays side by
    /// side, are traced faster in 16s (Embree's AVX-512 packets where the machine has them).
    void intersect16(const Ray* rays, int count, Hit* hits) const;
    /// The same as intersect16, but only each ray's distance to its first hit (t), +∞ where it
    /// hits nothing: a photon's landing needs no more, and finding a hit's triangle (the masked
    /// and opaque triangles of a mesh are apart) is a random read per ray.
    void distance16(const Ray* rays, int count, float* distances) const;
    /// True if anything blocks the ray within (tMin, tMax).
    bool occluded(const Ray& ray) const;
    /// The same for up to 8 rays at once (count ≤ 8), as one Embree packet: shadow rays of
    /// neighbouring pixels towards one light share most of their traversal.
    void occluded8(const Ray* rays, int count, bool* occluded) const;
    /// The same for up to 16 (count ≤ 16): one packet where the CPU traces 16-ray packets natively
    /// (AVX-512), else two of 8.
    void occluded16(const Ray* rays, int count, bool* occluded) const;

    const Scene& scene() const { return scene_; }
    const WorldMesh& worldMesh(uint32_t mesh) const { return world_[mesh]; }
    /// World-space bounds of every vertex the rays can hit (empty, min > max, without geometry).
    const Bounds& bounds() const { return bounds_; }
    /// The alpha-mask test used by the filter callbacks: true if the hit texel is a hole.
    bool isHole(uint32_t mesh, uint32_t triangle, float u, float v) const;

    struct Impl;  // Embree handles; public so that the filter callback can name its data

  private:
    const Scene& scene_;
    std::vector<WorldMesh> world_;
    Bounds bounds_;
    std::unique_ptr<Impl> impl_;
};

/// Offsets a ray origin along the geometric normal, scaled with the magnitude of the position,
/// so that the next ray does not hit the surface it leaves (float rounding of far positions).
inline vec3 offsetRayOrigin(vec3 p, vec3 ng, vec3 dir) {
    const float scale = 1e-4f * (1.0f + maxComponent(glm::abs(p)));
    return p + (glm::dot(dir, ng) >= 0.0f ? ng : -ng) * scale;
}

}  // namespace vct
