// The G-buffer: what the primary rays see, per pixel and per anti-aliasing sample. It is the
// input of every shading pass (direct light, cone-traced indirect light).
#pragma once

#include <algorithm>
#include <vector>

#include "vct/render/camera.h"
#include "vct/render/surface.h"

namespace vct {

struct GSample {
    SurfacePoint surface;  // valid only if hit
    vec3 viewDir{0.0f};    // unit, from the camera towards the sample
    float depth = 0.0f;    // distance along the ray (m); infinity on a miss
    bool hit = false;
};

struct GBuffer {
    int width = 0;
    int height = 0;
    int samplesPerPixel = 1;
    std::vector<GSample> samples;  // (y·width + x)·samplesPerPixel + s
    // What renderGBuffer traced it for (with the geometry, which the caller tracks).
    CameraFrame camera;
    uint64_t seed = 0;
    // Which renderGBuffer call wrote it, unique in the process (0: none): what is derived from
    // it (render/gather_plan.h) is kept while this is.
    uint64_t generation = 0;

    /// Whether renderGBuffer of this camera, sample count and seed would write what this holds,
    /// the geometry unchanged: the frame loops keep it then (a light animation seen by a still
    /// camera traces no primary rays after its first frame).
    bool holds(const CameraFrame& c, int samplesPerPixel_, uint64_t seed_) const {
        return !samples.empty() && c == camera && std::max(1, samplesPerPixel_) == samplesPerPixel &&
               seed_ == seed;
    }

    GSample& at(int x, int y, int s) {
        return samples[(size_t(y) * size_t(width) + size_t(x)) * size_t(samplesPerPixel) + size_t(s)];
    }
    const GSample& at(int x, int y, int s) const {
        return samples[(size_t(y) * size_t(width) + size_t(x)) * size_t(samplesPerPixel) + size_t(s)];
    }
};

/// Pixel-sample positions: with one sample the pixel centre, else spread over the pixel by
/// pixelJitter (camera.h; deterministic for the seed).
vec2 pixelSamplePosition(int x, int y, int s, int samplesPerPixel, uint64_t seed);

/// Traces the primary rays (multi-threaded over tiles).
GBuffer renderGBuffer(const RayScene& rays, const CameraFrame& camera, int samplesPerPixel, uint64_t seed);
/// The same into `out`, re-using its memory (a frame loop keeps one G-buffer: no new pages to
/// fault in every frame); the result is the same.
void renderGBuffer(const RayScene& rays, const CameraFrame& camera, int samplesPerPixel, uint64_t seed,
                   GBuffer& out);

}  // namespace vct
