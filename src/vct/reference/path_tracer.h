// The reference: a unidirectional path tracer over the same scene description and material
// model as the cone tracer, with next-event estimation (direct.h: delta lights exact, emitters
// and sky by MIS) at every vertex and Russian roulette after 3 bounces. It is the ground truth
// every image-quality figure of vct is measured against.
//
// Bounce counting matches `--bounces B` of the cone tracer: B counts reflections after light
// leaves its source (emitters and the sky are sources), not counting the final one towards the
// camera; so B = 0 is direct light, B = 1 adds one indirect bounce. Alpha-masked holes are
// passed through (Embree filters) and are no bounce.
#pragma once

#include <cstdint>

#include "vct/image/image.h"
#include "vct/render/camera.h"
#include "vct/render/lights.h"

namespace vct {

struct PathTracerOptions {
    int spp = 64;
    int bounces = 1;
    uint64_t seed = 1;
    double timeLimitS = 0.0;  // 0 = no limit; else stop after the pass that crosses it
    bool progress = false;
};

struct PathTracerResult {
    Image image;
    int samplesPerPixel = 0;  // completed passes (each pass is one jittered path per pixel)
    uint64_t rays = 0;
};

PathTracerResult renderReference(const RayScene& rays, const LightSampler& lights, const CameraFrame& camera,
                                 const PathTracerOptions& options);

/// One path from the primary ray; exposed for tests. `spread` (rad): the primary ray cone's
/// spread for texture mip levels (CameraFrame::sampleSpread). `rayCount` is incremented by the
/// rays traced.
vec3 tracePath(const RayScene& rays, const LightSampler& lights, const Ray& primary, float spread,
               int bounces, Rng& rng, uint64_t& rayCount);

}  // namespace vct
