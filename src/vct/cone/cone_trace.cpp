#include "vct/cone/cone_trace.h"

#include <algorithm>

#include "vct/octree/sample.h"

namespace vct {
namespace {
// How far a sample's centre is kept above the tangent plane of the surface the cone leaves, in
// sample diameters. A level's samples reach about one spacing (≈ the diameter) around them, so 1
// would keep the footprint off the plane entirely but bends wide cones towards the normal;
// measured on the Cornell box against the path tracer (indirect mae_rel 0.62 at 0.5, 0.55 at
// 0.75, 0.46 at 1 with the energy falling to 0.87) and on a plane under a sky (self-lighting
// +43 %, +34 %, +22 %), 0.75 is the compromise.
constexpr float kLift = 0.75f;
}  // namespace

float litSideVisibility(vec3 normal, vec3 lightDir, float opacity, vec3 dir) {
    if (opacity <= 0.0f) return 1.0f;
    const vec3 n = normal / opacity;
    const float len = glm::length(n);
    if (len < 1e-4f || glm::dot(lightDir, lightDir) <= 0.0f) return 1.0f;
    const vec3 lit = glm::dot(n, lightDir) >= 0.0f ? n / len : -n / len;
    // The cone looks along dir, so it sees the face whose normal points back along −dir.
    const float facing = glm::dot(lit, -dir);
    const float t = std::clamp(facing * 2.5f + 0.5f, 0.0f, 1.0f);
    const float v = t * t * (3.0f - 2.0f * t);
    return 1.0f + (v - 1.0f) * std::min(len, 1.0f);
}

ConeResult traceCone(const Octree& o, vec3 origin, vec3 dir, float tanHalfAngle, const ConeOptions& options,
                     const ConeSurface* surface) {
    ConeResult res;
    const float r = float(o.grid.resolution);
    const float maxDistance = options.maxDistance > 0.0f ? options.maxDistance : r * std::sqrt(3.0f);
    const float leaf = float(o.leafLevel);
    float transmittance = 1.0f;
    bool last = false;
    for (float t = 0.0f; t < maxDistance && transmittance > 0.01f && !last;) {
        const float diameter = std::max(1.0f, 2.0f * t * tanHalfAngle);
        vec3 p = origin + t * dir;
        if (surface) {
            const float height = glm::dot(p - surface->point, surface->normal);
            const float need = kLift * (diameter + 1.0f) + 0.5f;
            if (height < need) p += (need - height) * surface->normal;
        }
        if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) {
            // A wide cone's step can jump over the region's border and the surfaces just inside it
            // (a room's walls fill the fitted region): one last sample on the border, then stop.
            if (t == 0.0f || !std::isfinite(p.x + p.y + p.z)) break;
            p = glm::clamp(p, vec3(0.0f), vec3(r));
            last = true;
        }
        const float level = std::max(0.0f, leaf - std::log2(diameter));
        const float step = options.stepFactor * diameter;
        const VoxelSample s =
                options.anisotropic ? sampleOctree(o, p, level, dir) : sampleOctree(o, p, level);
        ++res.samples;
        if (s.opacity > 1e-6f) {
            // Opacity is per sample spacing of its level (≈ the diameter, the level being chosen so).
            const float a = std::min(s.opacity, 1.0f);
            const float corrected = 1.0f - std::pow(1.0f - a, step / diameter);
            const float weight = transmittance * corrected / s.opacity;  // un-premultiplies
            const float visible = litSideVisibility(s.normal, s.lightDir, s.isoOpacity, dir);
            res.radiance += weight * visible * s.radiance;
            res.emission += weight * s.emission;
            res.occlusion += transmittance * corrected / (1.0f + options.aoFalloff * t);
            transmittance *= 1.0f - corrected;
        }
        t += step;
    }
    res.opacity = 1.0f - transmittance;
    return res;
}

}  // namespace vct
