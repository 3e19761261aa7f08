// Surface points and the material model (scene.h): Lambertian albedo + normalized Phong lobe
// f = ρ/π + ks·(n+2)/(2π)·max(0, r·wi)^n with r the mirror direction of wo, + emission.
// All directions are world space, unit length, pointing away from the surface. Surfaces are
// two-sided: the normals are flipped to the side the ray came from.
#pragma once

#include "vct/core/math.h"
#include "vct/core/rng.h"
#include "vct/render/ray_scene.h"

namespace vct {

struct SurfacePoint {
    vec3 position{0.0f};
    vec3 ng{0.0f, 1.0f, 0.0f};  // geometric normal, on the side of the incoming ray
    vec3 n{0.0f, 1.0f, 0.0f};   // shading normal (interpolated, normal-mapped), same side
    vec2 uv{0.0f};
    vec3 albedo{0.0f};
    vec3 specular{0.0f};
    float exponent = 1.0f;
    vec3 emission{0.0f};  // W/(m²·sr), leaves both sides
    uint32_t mesh = 0;
    uint32_t triangle = 0;
};

/// Shades a hit of a ray with direction `dir`. `footprint` is the width (m) of the ray's
/// footprint at the hit, used to pick texture mip levels (0 = finest).
SurfacePoint makeSurfacePoint(const RayScene& rays, const Hit& hit, vec3 dir, float footprint);

/// Emitted radiance of an emissive triangle at barycentrics (u, v), both sides.
vec3 emissionAt(const Scene& scene, uint32_t mesh, uint32_t triangle, float u, float v);

struct BsdfSample {
    vec3 wi{0.0f};
    vec3 f{0.0f};      // BSDF value (1/sr)
    float pdf = 0.0f;  // solid angle
};

/// f(wo, wi) without the cosine.
vec3 evalBsdf(const SurfacePoint& sp, vec3 wo, vec3 wi);
float pdfBsdf(const SurfacePoint& sp, vec3 wo, vec3 wi);
/// Samples the diffuse lobe (cosine) or the Phong lobe, chosen by their luminance.
BsdfSample sampleBsdf(const SurfacePoint& sp, vec3 wo, Rng& rng);

vec3 sampleCosineHemisphere(vec3 n, float u1, float u2);

}  // namespace vct
