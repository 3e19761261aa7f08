// Light sampling for next-event estimation: delta lights (directional, point, spot), emissive
// triangles chosen by power and sampled uniformly by area, and the environment (uniform sky:
// cosine-weighted about the normal; map: by luminance·sinθ over its texels). Directions are
// world space, unit, pointing from the shading point towards the light.
#pragma once

#include <vector>

#include "vct/core/math.h"
#include "vct/core/rng.h"
#include "vct/render/ray_scene.h"

namespace vct {

/// Equirectangular mapping, +Y up: u = 0.5 + atan2(x, −z)/(2π), v = acos(y)/π (v = 0 at the
/// zenith, the image's top row).
vec2 directionToEquirect(vec3 d);
vec3 equirectToDirection(vec2 uv);

struct LightSample {
    vec3 wi{0.0f};
    vec3 radiance{0.0f};    // for delta lights: the incident irradiance-like term (W/m² per unit cos)
    float distance = 0.0f;  // to the light point; infinity for directional and sky
    float pdf = 0.0f;       // solid angle; 0 for delta lights
    bool delta = false;
    // Emitter samples: the sampled point and its geometric normal, so that shadow rays can stop
    // just in front of the emitter's surface instead of a fraction of the distance before it.
    vec3 point{0.0f};
    vec3 normal{0.0f};
    bool onSurface = false;
};

class LightSampler {
  public:
    explicit LightSampler(const RayScene& rays);

    /// Environment radiance arriving along -d (d points away from the scene).
    vec3 environment(vec3 d) const;
    bool hasEnvironment() const { return envLuminance_ > 0.0f; }
    bool hasEmitters() const { return !emitters_.empty(); }

    /// Incident contribution of delta light `i` at p: wi, the unoccluded Li (W/m² after the
    /// cosine is applied by the caller) and the distance for the shadow ray.
    LightSample sampleDelta(size_t i, vec3 p) const;
    size_t deltaCount() const;

    /// One emissive-triangle sample seen from p; pdf in solid angle (0 if none or backfacing
    /// degenerate).
    LightSample sampleEmitter(vec3 p, Rng& rng) const;
    /// Solid-angle pdf that sampleEmitter would give for the point y on triangle (mesh, tri)
    /// seen from p along wi.
    float pdfEmitter(vec3 p, uint32_t mesh, uint32_t triangle, vec3 y, vec3 ngAtY) const;

    /// One environment sample for a surface with normal n.
    LightSample sampleEnvironment(vec3 n, Rng& rng) const;
    float pdfEnvironment(vec3 n, vec3 wi) const;

  private:
    struct Emitter {
        uint32_t mesh, triangle;
        float area;
    };
    const RayScene& rays_;
    std::vector<Emitter> emitters_;
    std::vector<float> emitterCdf_;  // normalized, emitters_.size() entries
    std::vector<float> emitterProb_;
    std::vector<std::vector<uint32_t>> emitterOfTriangle_;  // per mesh: emitter index or UINT32_MAX
    // Environment map importance sampling: marginal over rows, conditional over columns.
    std::vector<float> rowCdf_;
    std::vector<float> colCdf_;  // height × width
    std::vector<float> texelProb_;
    float envLuminance_ = 0.0f;
};

}  // namespace vct
