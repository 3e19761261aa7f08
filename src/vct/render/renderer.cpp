#include "vct/render/renderer.h"

#include <chrono>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include "vct/reference/path_tracer.h"
#include "vct/render/direct.h"
#include "vct/render/gbuffer.h"

namespace vct {

int defaultSpp(RenderMode mode) { return mode == RenderMode::Direct ? 16 : 64; }

namespace {

Image shadeDirect(const RayScene& rays, const LightSampler& lights, const GBuffer& g, int lightSamples,
                  uint64_t seed) {
    Image img(g.width, g.height);
    const int perSample = std::max(1, lightSamples / g.samplesPerPixel);
    const bool sampled = lights.hasEmitters() || lights.hasEnvironment();
    tbb::parallel_for(tbb::blocked_range2d<int>(0, g.height, 16, 0, g.width, 16), [&](const auto& r) {
        for (int y = r.rows().begin(); y < r.rows().end(); ++y) {
            for (int x = r.cols().begin(); x < r.cols().end(); ++x) {
                vec3 sum(0.0f);
                for (int s = 0; s < g.samplesPerPixel; ++s) {
                    const GSample& gs = g.at(x, y, s);
                    if (!gs.hit) {
                        sum += lights.environment(gs.viewDir);
                        continue;
                    }
                    const vec3 wo = -gs.viewDir;
                    vec3 l = gs.surface.emission;
                    if (!sampled) {
                        l += directFromDeltaLights(rays, lights, gs.surface, wo);
                    } else {
                        Rng rng(hashSeed(seed, uint64_t(y) << 32 | uint32_t(x), uint64_t(s)), 0x5eed);
                        vec3 acc(0.0f);
                        for (int k = 0; k < perSample; ++k) acc += estimateDirect(rays, lights, gs.surface, wo, rng);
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

}  // namespace

Result<Image> renderImage(const Scene& scene, const RenderOptions& options, RenderStats* stats) {
    if (scene.triangleCount() == 0) return Error{"the scene has no triangles"};
    Result<CameraFrame> camera = makeCameraFrame(scene.camera, options.width, options.height);
    if (!camera) return camera.error();
    if (options.spp < 0) return Error{fmt::format("--spp {} is negative", options.spp)};
    if (options.aa < 1 || options.aa > 4096) return Error{fmt::format("--aa {} is outside 1..4096", options.aa)};
    if (options.bounces < 0 || options.bounces > 64)
        return Error{fmt::format("--bounces {} is outside 0..64", options.bounces)};

    const auto start = std::chrono::steady_clock::now();
    const RayScene rays(scene);
    const LightSampler lights(rays);
    const int spp = options.spp > 0 ? options.spp : defaultSpp(options.mode);
    Image image;
    RenderStats local;
    if (options.mode == RenderMode::Direct) {
        const GBuffer g = renderGBuffer(rays, *camera, options.aa, options.seed);
        image = shadeDirect(rays, lights, g, spp, options.seed);
        local.samplesPerPixel = options.aa;
    } else {
        PathTracerOptions pt;
        pt.spp = spp;
        pt.bounces = options.bounces;
        pt.seed = options.seed;
        pt.timeLimitS = options.timeLimitS;
        pt.progress = options.progress;
        PathTracerResult r = renderReference(rays, lights, *camera, pt);
        image = std::move(r.image);
        local.samplesPerPixel = r.samplesPerPixel;
        local.rays = r.rays;
    }
    local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = local;
    return image;
}

}  // namespace vct
