#include "vct/render/direct.h"

#include <algorithm>
#include <vector>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

namespace vct {
namespace {

float powerHeuristic(float a, float b) {
    const float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

// Towards a delta light (or the sky) at `distance` (infinite: directional).
Ray shadowRay(const SurfacePoint& sp, vec3 wi, float distance) {
    return Ray{offsetRayOrigin(sp.position, sp.ng, wi), wi, 0.0f,
               std::isfinite(distance) ? distance * (1.0f - 1e-4f) : std::numeric_limits<float>::infinity()};
}

bool visible(const RayScene& rays, const SurfacePoint& sp, vec3 wi, float distance) {
    return !rays.occluded(shadowRay(sp, wi, distance));
}

// To a point on an emitter: both ends are offset off their surfaces, so the ray neither starts in
// the shading point's triangle nor ends in the emitter's (a fraction of the distance is not enough
// between nearby surfaces at grazing angles).
bool visible(const RayScene& rays, const SurfacePoint& sp, const LightSample& ls) {
    const vec3 from = offsetRayOrigin(sp.position, sp.ng, ls.wi);
    const vec3 to = offsetRayOrigin(ls.point, ls.normal, -ls.wi);
    Ray shadow{from, to - from, 0.0f, 1.0f};
    return !rays.occluded(shadow);
}

}  // namespace

namespace {

// What delta light i adds at sp seen from wo if nothing blocks `shadow`; false if it adds nothing
// anyway (behind the surface, black, or no reflection that way), without a ray.
bool deltaContribution(const LightSampler& lights, size_t i, const SurfacePoint& sp, vec3 wo, vec3& added,
                       Ray& shadow) {
    const LightSample ls = lights.sampleDelta(i, sp.position);
    const float cosN = glm::dot(ls.wi, sp.n);
    if (cosN <= 0.0f || maxComponent(ls.radiance) <= 0.0f) return false;
    const vec3 f = evalBsdf(sp, wo, ls.wi);
    if (maxComponent(f) <= 0.0f) return false;
    added = f * ls.radiance * cosN;
    shadow = shadowRay(sp, ls.wi, ls.distance);
    return true;
}

}  // namespace

vec3 directFromDeltaLights(const RayScene& rays, const LightSampler& lights, const SurfacePoint& sp,
                           vec3 wo) {
    vec3 sum(0.0f);
    for (size_t i = 0; i < lights.deltaCount(); ++i) {
        vec3 added;
        Ray shadow;
        if (deltaContribution(lights, i, sp, wo, added, shadow) && !rays.occluded(shadow)) sum += added;
    }
    return sum;
}

namespace {

// The sampled part of estimateDirect: emitters and (with `environment`) the sky.
vec3 estimateSampled(const RayScene& rays, const LightSampler& lights, const SurfacePoint& sp, vec3 wo,
                     Rng& rng, bool environment) {
    vec3 sum(0.0f);
    const bool sky = environment && lights.hasEnvironment();
    if (!lights.hasEmitters() && !sky) return sum;

    auto addLightSample = [&](const LightSample& ls, bool isEnvironment) {
        const float cosN = glm::dot(ls.wi, sp.n);
        if (ls.pdf <= 0.0f || cosN <= 0.0f || maxComponent(ls.radiance) <= 0.0f) return;
        const vec3 f = evalBsdf(sp, wo, ls.wi);
        if (maxComponent(f) <= 0.0f) return;
        if (ls.onSurface ? !visible(rays, sp, ls) : !visible(rays, sp, ls.wi, ls.distance)) return;
        (void)isEnvironment;
        const float w = powerHeuristic(ls.pdf, pdfBsdf(sp, wo, ls.wi));
        sum += f * ls.radiance * (cosN * w / ls.pdf);
    };
    if (lights.hasEmitters()) addLightSample(lights.sampleEmitter(sp.position, rng), false);
    if (sky) addLightSample(lights.sampleEnvironment(sp.n, rng), true);

    // One BSDF sample, weighted against whichever strategy could have produced its direction.
    const BsdfSample bs = sampleBsdf(sp, wo, rng);
    const float cosN = glm::dot(bs.wi, sp.n);
    if (bs.pdf <= 0.0f || cosN <= 0.0f) return sum;
    const Ray ray{offsetRayOrigin(sp.position, sp.ng, bs.wi), bs.wi};
    const Hit hit = rays.intersect(ray);
    if (!hit.valid()) {
        if (!sky) return sum;
        const float w = powerHeuristic(bs.pdf, lights.pdfEnvironment(sp.n, bs.wi));
        sum += bs.f * lights.environment(bs.wi) * (cosN * w / bs.pdf);
        return sum;
    }
    if (!lights.hasEmitters()) return sum;
    const vec3 le = emissionAt(rays.scene(), hit.mesh, hit.triangle, hit.u, hit.v);
    if (maxComponent(le) <= 0.0f) return sum;
    const WorldMesh& wm = rays.worldMesh(hit.mesh);
    const uint32_t* idx = &rays.scene().meshes[hit.mesh].indices[3 * size_t(hit.triangle)];
    const vec3 p0 = wm.positions[idx[0]], p1 = wm.positions[idx[1]], p2 = wm.positions[idx[2]];
    const vec3 y = ray.origin + hit.t * ray.dir;
    const vec3 ngY = glm::normalize(glm::cross(p1 - p0, p2 - p0));
    const float w = powerHeuristic(bs.pdf, lights.pdfEmitter(ray.origin, hit.mesh, hit.triangle, y, ngY));
    sum += bs.f * le * (cosN * w / bs.pdf);
    return sum;
}

}  // namespace

vec3 estimateDirect(const RayScene& rays, const LightSampler& lights, const SurfacePoint& sp, vec3 wo,
                    Rng& rng) {
    return directFromDeltaLights(rays, lights, sp, wo) + estimateSampled(rays, lights, sp, wo, rng, true);
}

namespace {

// directFromDeltaLights of the G-buffer samples [first, first + count) of a row, into `out`: the
// same sums in the same order (per sample, light by light), with the shadow rays of a light
// traced 16 samples at a time as one packet (the sun's shadow rays are parallel, and a packet of
// them traces much faster than its rays one at a time; the image is byte-identical).
void deltaLightsOfRow(const RayScene& rays, const LightSampler& lights, const GSample* first, int count,
                      vec3* out) {
    std::fill_n(out, count, vec3(0.0f));
    constexpr int kPacket = 16;
    Ray batch[kPacket];
    vec3 contribution[kPacket];
    int slot[kPacket], pending = 0;
    auto flush = [&] {
        bool occluded[kPacket];
        rays.occluded16(batch, pending, occluded);
        for (int k = 0; k < pending; ++k)
            if (!occluded[k]) out[slot[k]] += contribution[k];
        pending = 0;
    };
    for (size_t i = 0; i < lights.deltaCount(); ++i) {
        for (int k = 0; k < count; ++k) {
            const GSample& gs = first[k];
            if (!gs.hit ||
                !deltaContribution(lights, i, gs.surface, -gs.viewDir, contribution[pending], batch[pending]))
                continue;
            slot[pending++] = k;
            if (pending == kPacket) flush();
        }
        flush();  // this light's rays before the next light's: each sample sums in light order
    }
}

}  // namespace

Image shadeDirect(const RayScene& rays, const LightSampler& lights, const GBuffer& g, int lightSamples,
                  uint64_t seed, bool environment) {
    Image img(g.width, g.height);
    const int perSample = std::max(1, lightSamples / g.samplesPerPixel);
    const bool sampled = lights.hasEmitters() || (environment && lights.hasEnvironment());
    tbb::parallel_for(tbb::blocked_range2d<int>(0, g.height, 16, 0, g.width, 16), [&](const auto& r) {
        // The row's samples (x, s) are contiguous in the G-buffer.
        const int rowSamples = (r.cols().end() - r.cols().begin()) * g.samplesPerPixel;
        std::vector<vec3> delta(static_cast<size_t>(rowSamples));
        for (int y = r.rows().begin(); y < r.rows().end(); ++y) {
            const GSample* row = &g.at(r.cols().begin(), y, 0);
            deltaLightsOfRow(rays, lights, row, rowSamples, delta.data());
            for (int x = r.cols().begin(); x < r.cols().end(); ++x) {
                vec3 sum(0.0f);
                for (int s = 0; s < g.samplesPerPixel; ++s) {
                    const GSample& gs = g.at(x, y, s);
                    if (!gs.hit) {
                        sum += lights.environment(gs.viewDir);
                        continue;
                    }
                    const vec3 wo = -gs.viewDir;
                    // Delta lights are exact: once per sample, not once per light sample.
                    vec3 l = gs.surface.emission + delta[size_t(&gs - row)];
                    if (sampled) {
                        Rng rng(hashSeed(seed, uint64_t(y) << 32 | uint32_t(x), uint64_t(s)), 0x5eed);
                        vec3 acc(0.0f);
                        for (int k = 0; k < perSample; ++k)
                            acc += estimateSampled(rays, lights, gs.surface, wo, rng, environment);
                        l += acc / float(perSample);
                    }
                    sum += l;
                }
                img.at(x, y) = sum / float(g.samplesPerPixel);
            }
        }
    });
    return img;
}

}  // namespace vct
