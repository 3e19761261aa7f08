#include "vct/render/gbuffer.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include "vct/core/memory.h"

namespace vct {

Result<CameraFrame> makeCameraFrame(const Camera& camera, int width, int height) {
    if (width <= 0 || height <= 0)
        return Error{fmt::format("image size {}x{} is not positive", width, height)};
    const vec3 view = camera.target - camera.position;
    const float len = glm::length(view);
    if (!(len > 1e-9f) || !isFinite(view))
        return Error{
                "camera: position and target coincide (or are not finite); the view direction is undefined"};
    CameraFrame f;
    f.origin = camera.position;
    f.forward = view / len;
    const vec3 right = glm::cross(f.forward, camera.up);
    const float rl = glm::length(right);
    if (!(rl > 1e-6f * std::max(1.0f, glm::length(camera.up))))
        return Error{
                "camera: up is parallel to the view direction (or zero); the image orientation is undefined"};
    f.right = right / rl;
    f.up = glm::cross(f.right, f.forward);
    if (!(camera.fovYDeg > 0.0f && camera.fovYDeg < 180.0f))
        return Error{fmt::format("camera: fov_y_deg {} is outside (0, 180)", camera.fovYDeg)};
    f.tanHalfFovY = std::tan(glm::radians(camera.fovYDeg) * 0.5f);
    f.width = width;
    f.height = height;
    f.pixelSpread = 2.0f * f.tanHalfFovY / float(height);
    return f;
}

vec2 pixelJitter(uint64_t seed, int x, int y, uint64_t s) {
    // 1/φ₂ and 1/φ₂², φ₂ the plastic number (the real root of x³ = x + 1); in double, so that the
    // lattice stays exact to float for millions of samples.
    constexpr double kA1 = 0.7548776662466927, kA2 = 0.5698402909980532;
    Rng rng(hashSeed(seed, uint64_t(uint32_t(y)) << 32 | uint32_t(x)), 0x9e37);
    const double jx = double(rng.next()) + kA1 * double(s), jy = double(rng.next()) + kA2 * double(s);
    // float(1 − 2⁻⁵³) rounds to 1: kept below it.
    const auto frac = [](double v) { return std::min(float(v - std::floor(v)), 0x1.fffffep-1f); };
    return vec2(frac(jx), frac(jy));
}

vec2 pixelSamplePosition(int x, int y, int s, int samplesPerPixel, uint64_t seed) {
    if (samplesPerPixel <= 1) return vec2(float(x) + 0.5f, float(y) + 0.5f);
    return vec2(float(x), float(y)) + pixelJitter(seed, x, y, uint64_t(s));
}

GBuffer renderGBuffer(const RayScene& rays, const CameraFrame& camera, int samplesPerPixel, uint64_t seed) {
    GBuffer g;
    renderGBuffer(rays, camera, samplesPerPixel, seed, g);
    return g;
}

void renderGBuffer(const RayScene& rays, const CameraFrame& camera, int samplesPerPixel, uint64_t seed,
                   GBuffer& g) {
    g.width = camera.width;
    g.height = camera.height;
    g.samplesPerPixel = std::max(1, samplesPerPixel);
    g.camera = camera;
    g.seed = seed;
    static std::atomic<uint64_t> generations{0};
    g.generation = ++generations;
    // ~100 B per sample, 100 MB at 720p: on huge pages (core/memory.h), as its first touch in 4 KB
    // pages would be a large part of the stage; and kept from frame to frame by the frame loops,
    // as even in huge pages the first touch of a new buffer shows in the stage's time.
    const size_t sampleCount = size_t(g.width) * size_t(g.height) * size_t(g.samplesPerPixel);
    if (g.samples.capacity() < sampleCount) {
        g.samples = {};
        g.samples.reserve(sampleCount);
        adviseHugePages(g.samples.data(), sampleCount * sizeof(GSample));
    }
    g.samples.resize(sampleCount);
    tbb::parallel_for(tbb::blocked_range2d<int>(0, g.height, 16, 0, g.width, 16), [&](const auto& r) {
        // 4×4-pixel blocks as 16-ray packets (primary rays are coherent; on a CPU without
        // native 16-ray packets, two of 8).
        constexpr int kPacket = 16, kBlock = 4;
        Ray batch[kPacket];
        GSample* out[kPacket];
        int count = 0;
        const float spread = camera.sampleSpread(g.samplesPerPixel);
        auto flush = [&] {
            Hit hits[kPacket];
            rays.intersect16(batch, count, hits);
            for (int k = 0; k < count; ++k) {
                GSample& gs = *out[k];  // every field a pass reads is written (a re-used buffer)
                gs.viewDir = batch[k].dir;
                gs.hit = hits[k].valid();
                if (!gs.hit) {
                    gs.depth = std::numeric_limits<float>::infinity();
                    continue;
                }
                gs.depth = hits[k].t;
                gs.surface = makeSurfacePoint(rays, hits[k], batch[k].dir, hits[k].t * spread);
            }
            count = 0;
        };
        for (int by = r.rows().begin(); by < r.rows().end(); by += kBlock) {
            for (int bx = r.cols().begin(); bx < r.cols().end(); bx += kBlock) {
                for (int y = by; y < std::min(by + kBlock, r.rows().end()); ++y) {
                    for (int x = bx; x < std::min(bx + kBlock, r.cols().end()); ++x) {
                        for (int s = 0; s < g.samplesPerPixel; ++s) {
                            const vec2 p = pixelSamplePosition(x, y, s, g.samplesPerPixel, seed);
                            batch[count] = camera.ray(p.x, p.y);
                            out[count++] = &g.at(x, y, s);
                            if (count == kPacket) flush();
                        }
                    }
                }
                flush();
            }
        }
    });
}

}  // namespace vct
