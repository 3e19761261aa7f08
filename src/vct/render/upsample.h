// Depth- and normal-aware upsampling of a gather computed at a lower resolution (the interactive
// setting of `--gather-scale`; joint bilateral upsampling, Kopf et al. 2007, with the geometry of
// the full-resolution G-buffer as the guide). The diffuse indirect light varies slowly across a
// surface, but not across its edges: each full-resolution sample takes the low-resolution samples
// around it weighted by image distance (bilinear), by how far it lies from their tangent plane and
// by how much their normals agree; where none of them lies on its surface (an edge, a thin object)
// the caller gathers that sample at full resolution instead.
//
// Space: positions in voxel units (cells), so that the plane tolerance is in cells.
#pragma once

#include <cstdint>
#include <vector>

#include "vct/core/math.h"

namespace vct {

/// How much a sample at q (unit normal m) counts for a point p (unit normal n) as a sample of the
/// same surface, positions in voxel units: cos⁸ of the angle between the normals (0.5 at 24°), zero
/// beyond 60°, times a bell of p's distance d in cells from q's tangent plane (the cone gather
/// changes over a cell or two; another surface is further away): 1 / (1 + x + x²/2 + x³/6), x = d²,
/// the Taylor form of exp(d²) inverted (exp(−d²) within 0.01 for d ≤ 1; 0.042 for 0.018 at d = 2), as it is
/// evaluated 25 times per pixel by the filter. The upsampling's and the indirect filter's weight
/// (render/indirect_filter.h).
inline float surfaceAffinity(vec3 p, vec3 n, vec3 q, vec3 m) {
    const float c = glm::dot(n, m);
    if (c < 0.5f) return 0.0f;
    const float d = glm::dot(m, p - q);
    const float x = d * d;
    const float c2 = c * c, c4 = c2 * c2;
    return c4 * c4 / (1.0f + x * (1.0f + x * (0.5f + x * (1.0f / 6.0f))));
}

/// One low-resolution pixel's gather and where it was taken.
struct LowResSample {
    vec3 position{0.0f};  // voxel units
    vec3 normal{0.0f};    // unit
    vec3 value{0.0f};     // what is upsampled (the gathered radiance)
    float extra = 0.0f;   // a second channel (the occlusion)
    bool valid = false;   // the sample hit a surface and was gathered
};

/// A gather at 1/scale of the image resolution: low-resolution pixel (X, Y) was gathered at the
/// full-resolution pixel (X·scale + scale/2, Y·scale + scale/2) (clamped to the image).
struct LowResGather {
    int width = 0, height = 0, scale = 1;
    // Row-major; one record per sample, as the upsampling reads all of a sample's fields.
    std::vector<LowResSample> samples;

    void resize(int fullWidth, int fullHeight, int s);
    /// The full-resolution pixel that low-resolution pixel (X, Y) stands for.
    ivec2 fullPixel(int X, int Y, int fullWidth, int fullHeight) const;
};

/// Where a full-resolution point takes its value: up to four low-resolution samples and their
/// weights. They depend on the samples' positions and normals only, not on their values, so a
/// still camera over still geometry keeps them from frame to frame (render/gather_plan.h).
struct UpsampleTaps {
    // Below this total weight no low-resolution sample lies on the point's surface.
    static constexpr float kMinWeight = 1e-3f;

    uint32_t index[4] = {};  // into LowResGather::samples
    float weight[4] = {};    // unnormalized; a tap of weight 0 is unused
    float total = 0.0f;      // their sum

    /// False: no low-resolution sample lies on this surface; gather it instead.
    bool ok() const { return total >= kMinWeight; }
};

/// The taps of full-resolution pixel (x, y) for its surface point p (voxel units) with unit normal n.
UpsampleTaps upsampleTaps(const LowResGather& low, int x, int y, vec3 p, vec3 n);

struct Upsampled {
    vec3 value{0.0f};
    float extra = 0.0f;
};

/// The taps' weighted mean of the low-resolution values (taps.ok()).
Upsampled upsample(const LowResGather& low, const UpsampleTaps& taps);

}  // namespace vct
