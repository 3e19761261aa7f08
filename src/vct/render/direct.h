// Direct lighting at a surface point: every delta light exactly (one shadow ray each), emissive
// triangles and the sky by multiple importance sampling (Veach 1995, power heuristic) of one
// light sample and one BSDF sample. Shared by `--mode direct` and the reference path tracer so
// that the two agree by construction at --bounces 0.
#pragma once

#include "vct/core/rng.h"
#include "vct/image/image.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"
#include "vct/render/surface.h"

namespace vct {

/// Radiance (W/(m²·sr)) reflected at sp towards wo from direct light; emission of sp excluded.
vec3 estimateDirect(const RayScene& rays, const LightSampler& lights, const SurfacePoint& sp, vec3 wo,
                    Rng& rng);

/// Delta lights only (exact, no randomness).
vec3 directFromDeltaLights(const RayScene& rays, const LightSampler& lights, const SurfacePoint& sp, vec3 wo);

/// The direct-light pass over a G-buffer: emission seen + direct light, averaged over each pixel's
/// samples; `lightSamples` per pixel for emitters and sky (delta lights are exact, one shadow ray
/// per G-buffer sample). Without `environment` the sky's light on surfaces is left out (the cone
/// tracer's --sky-light cones gathers it; the sky seen directly stays).
Image shadeDirect(const RayScene& rays, const LightSampler& lights, const GBuffer& g, int lightSamples,
                  uint64_t seed, bool environment = true);

}  // namespace vct
