#include "vct/reference/path_tracer.h"

#include <atomic>
#include <chrono>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include "vct/core/log.h"
#include "vct/render/camera.h"
#include "vct/render/direct.h"

namespace vct {
namespace {
// Beyond the first bounce, texture footprints grow as if each path segment were a cone of
// this spread (rad): a filtered texel average there is what the pixel integrates anyway.
constexpr float kSecondarySpread = 0.02f;
constexpr int kRouletteStart = 3;
}  // namespace

vec3 tracePath(const RayScene& rays, const LightSampler& lights, const Ray& primary, float spread,
               int bounces, Rng& rng, uint64_t& rayCount) {
    Ray ray = primary;
    Hit hit = rays.intersect(ray);
    ++rayCount;
    if (!hit.valid()) return lights.environment(ray.dir);
    SurfacePoint sp = makeSurfacePoint(rays, hit, ray.dir, hit.t * spread);
    vec3 radiance = sp.emission;
    vec3 throughput(1.0f);
    for (int depth = 0;; ++depth) {
        const vec3 wo = -ray.dir;
        radiance += throughput * estimateDirect(rays, lights, sp, wo, rng);
        rayCount += lights.deltaCount() + 3;
        if (depth >= bounces) break;
        const BsdfSample bs = sampleBsdf(sp, wo, rng);
        const float cosN = glm::dot(bs.wi, sp.n);
        if (bs.pdf <= 0.0f || cosN <= 0.0f) break;
        throughput *= bs.f * (cosN / bs.pdf);
        if (depth + 1 >= kRouletteStart) {
            const float survive = std::min(1.0f, std::max(0.05f, maxComponent(throughput)));
            if (rng.next() >= survive) break;
            throughput /= survive;
        }
        ray = Ray{offsetRayOrigin(sp.position, sp.ng, bs.wi), bs.wi};
        hit = rays.intersect(ray);
        ++rayCount;
        // Emission and sky met by this ray were counted by estimateDirect at the previous vertex.
        if (!hit.valid()) break;
        sp = makeSurfacePoint(rays, hit, ray.dir, hit.t * kSecondarySpread);
        if (!isFinite(throughput)) break;
    }
    return isFinite(radiance) ? radiance : vec3(0.0f);
}

PathTracerResult renderReference(const RayScene& rays, const LightSampler& lights, const CameraFrame& camera,
                                 const PathTracerOptions& options) {
    const int w = camera.width, h = camera.height;
    std::vector<glm::dvec3> sum(size_t(w) * size_t(h), glm::dvec3(0.0));
    std::atomic<uint64_t> totalRays{0};
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    // Each pass's path through its own part of the pixel (the same spread as the G-buffer's samples).
    const float spread = camera.sampleSpread(options.spp);
    int done = 0;
    double lastReport = 0.0;
    for (int pass = 0; pass < options.spp; ++pass) {
        tbb::parallel_for(tbb::blocked_range2d<int>(0, h, 8, 0, w, 8), [&](const auto& r) {
            uint64_t local = 0;
            for (int y = r.rows().begin(); y < r.rows().end(); ++y) {
                for (int x = r.cols().begin(); x < r.cols().end(); ++x) {
                    Rng rng(hashSeed(options.seed, uint64_t(y) << 32 | uint32_t(x), uint64_t(pass)), 0xa11ce);
                    // The pass's position in the pixel as the G-buffer's samples (camera.h), so
                    // that both renderers integrate the pixel alike.
                    const vec2 j = pixelJitter(options.seed, x, y, uint64_t(pass));
                    const Ray ray = camera.ray(float(x) + j.x, float(y) + j.y);
                    const vec3 l = tracePath(rays, lights, ray, spread, options.bounces, rng, local);
                    sum[size_t(y) * size_t(w) + size_t(x)] += glm::dvec3(l);
                }
            }
            totalRays += local;
        });
        done = pass + 1;
        const double t = elapsed();
        if (options.progress && t - lastReport > 2.0) {
            lastReport = t;
            info(fmt::format("reference: {}/{} samples per pixel, {:.1f} s", done, options.spp, t));
        }
        if (options.timeLimitS > 0.0 && t >= options.timeLimitS) {
            if (done < options.spp)
                info(fmt::format("reference: time limit {:.1f} s reached after {} of {} samples per pixel",
                                 options.timeLimitS, done, options.spp));
            break;
        }
    }
    PathTracerResult result;
    result.image = Image(w, h);
    for (size_t i = 0; i < sum.size(); ++i) result.image.pixels[i] = vec3(sum[i] / double(done));
    result.samplesPerPixel = done;
    result.rays = totalRays.load();
    return result;
}

}  // namespace vct
