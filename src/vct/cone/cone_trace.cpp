#include "vct/cone/cone_trace.h"

#include <algorithm>
#include <cstdint>

#include "vct/cone/march.h"
#include "vct/octree/sample.h"

namespace vct {
namespace {

ConeSample average3(const ConeSample& a, const ConeSample& b, const ConeSample& c) {
    constexpr float k = 1.0f / 3.0f;
    ConeSample m;
    m.opacity = (a.opacity + b.opacity + c.opacity) * k;
    m.isoOpacity = (a.isoOpacity + b.isoOpacity + c.isoOpacity) * k;
    m.normal = (a.normal + b.normal + c.normal) * k;
    m.emission = (a.emission + b.emission + c.emission) * k;
    m.radiance = (a.radiance + b.radiance + c.radiance) * k;
    m.lightDir = (a.lightDir + b.lightDir + c.lightDir) * k;
    return m;
}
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
    const float maxDistance = coneMaxDistance(o, options);
    const float leaf = float(o.leafLevel);
    float transmittance = 1.0f;
    bool last = false;
    const float t0 = surface ? surface->start : 0.0f;
    ConeSampler sampler(o);
    const vec3* lookDir = options.anisotropic ? &dir : nullptr;
    for (float t = t0; t < maxDistance && transmittance > 0.01f && !last;) {
        const float diameter = std::max(1.0f, 2.0f * t * tanHalfAngle);
        vec3 p = origin + t * dir;
        float spacing = diameter;
        if (surface) {
            const float height = glm::dot(p - surface->point, surface->normal);
            spacing = std::clamp((height - kConeSurfaceReach) / kConeClearance, 1.0f, diameter);
        }
        if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) {
            // A wide cone's step can jump over the region's border and the surfaces just inside it
            // (a room's walls fill the fitted region): one last sample on the border, then stop.
            if (t == t0 || !std::isfinite(p.x + p.y + p.z)) break;
            p = glm::clamp(p, vec3(0.0f), vec3(r));
            last = true;
        }
        const float level = std::max(0.0f, leaf - std::log2(spacing));
        const float step = options.stepFactor * diameter;
        auto lookup = [&](vec3 q) { return sampler.sample(q, level, lookDir); };
        ConeSample s = lookup(p);
        ++res.samples;
        if (options.lateralTaps && surface && diameter >= 2.0f * spacing) {
            // Two more taps beside the first, across the cone, parallel to the surface: the
            // clamped cross-section regains the cone's width along the surface.
            vec3 side = glm::cross(dir, surface->normal);
            if (glm::dot(side, side) < 1e-4f) {
                vec3 unused;
                makeBasis(dir, side, unused);
            }
            side = glm::normalize(side) * (0.5f * (diameter - spacing));
            s = average3(s, lookup(p - side), lookup(p + side));
            res.samples += 2;
        }
        if (s.opacity > 1e-6f) {
            // Opacity is per sample spacing of its level.
            const float a = std::min(s.opacity, 1.0f);
            // Away from the surface the spacing is the diameter and the exponent the step factor,
            // ½ by default: a square root, not a powf (which shows in the gather's time).
            const float ratio = step / spacing;
            const float corrected = 1.0f - (ratio == 0.5f ? std::sqrt(1.0f - a) : std::pow(1.0f - a, ratio));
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
