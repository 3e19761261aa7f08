// Voxel cone tracing (paper §5.2): a cone from a point along a direction with an aperture marches
// the octree; the sample level follows the cone diameter (level = leaf − log2(diameter / leaf
// spacing); finer near the surface the cone leaves, see ConeSurface), samples are quadrilinear, compositing
// is front to back with the opacity corrected for the step length (α' = 1 − (1 − α)^(step / spacing)), and
// the march stops at full opacity, at the maximum distance or when it leaves the voxel region (after one last
// sample on its border).
//
// Space: voxel coordinates of the R³ grid (cells); distances in cells.
//
// Lit side: a voxel's radiance is the outgoing radiance of its surface's lit side. Its lit-side
// normal is the averaged normal turned towards the averaged light direction; a cone arriving from
// behind it (from the unlit side of a wall) sees the radiance scaled by a visibility factor that
// falls from 1 to 0 as the cone turns from facing the lit side to facing the unlit one, blended
// towards 1 when the averaged normal is short (spread normals: no side to tell).
#pragma once

#include <cmath>
#include <cstdint>

#include "vct/octree/octree.h"

namespace vct {

struct ConeOptions {
    float stepFactor = 0.5f;   // step = stepFactor × cone diameter (at least stepFactor × 1 cell)
    float maxDistance = 0.0f;  // cells; 0 = the region's diagonal
    bool anisotropic = false;  // use the directional values on inner levels (if the octree has them)
    float aoFalloff = 0.0f;    // λ (1/cell) of the occlusion weight 1/(1 + λ·r)
    // Where a sample near the surface is finer than the cone (see ConeSurface), add two taps
    // beside it across the cone, parallel to the surface, so that a lone cone (the glossy one)
    // keeps its blur along the surface. Off for the diffuse set, whose cones overlap.
    bool lateralTaps = false;
};

struct ConeResult {
    vec3 radiance{0.0f};     // radiance gathered along the cone (mean over its cross-section)
    vec3 emission{0.0f};     // emission gathered along the cone (same compositing)
    float opacity = 0.0f;    // accumulated opacity
    float occlusion = 0.0f;  // opacity accumulated with the 1/(1 + λr) falloff (ambient occlusion)
    uint32_t samples = 0;    // octree lookups
};

/// The surface a cone leaves: a point on it and its unit normal (voxel coordinates). Samples near
/// it use a level finer than the cone's diameter, so that their footprint stays clear of the
/// surface's tangent plane (≈ 1 + 3 spacings above it): wide cones leaving a plane never see the
/// plane's own voxels (a plane cannot light or occlude itself; measured in
/// tests/vct/furnace_test.cpp). With a surface, the march also starts `start` cells along the
/// cone, in [0, 1), which spreads the finer samples' aliasing (chosen from ids: interleavedConeStart,
/// hashedConeStart below).
struct ConeSurface {
    vec3 point{0.0f};
    vec3 normal{0.0f};
    float start = 0.0f;
};

// Where a cone that leaves a surface takes its first sample: a fraction of a cell in [0, 1), so
// that the finer samples near surfaces, which would alias into bands parallel to nearby walls
// (visible in --mode ao), are spread over the cell. The caller picks it from integer ids
// (ConeSurface::start), never from float bits, so that any backend finds the same march.
//
// A pixel's cones start at its place in a 4×4 ordered-dither (Bayer) pattern, shifted per sample
// of the pixel: every 4×4 window of the image holds the 16 starts, so that the indirect light's
// filter (render/indirect_filter.h), whose window weighs each of the pattern's phases equally,
// averages the march over all of them, and neighbouring pixels differ as much as they can.
inline float interleavedConeStart(uint32_t x, uint32_t y, uint32_t sample) {
    static constexpr uint8_t kBayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
    const float f = (float(kBayer[y & 3u][x & 3u]) + 0.5f) * (1.0f / 16.0f) + float(sample) * 0.6180340f;
    return f - std::floor(f);
}

// A start for the cones of an id (a voxel cell's): a hash of it, uniform in [0, 1).
inline float hashedConeStart(uint64_t id) {
    uint64_t h = (id + 0x9E3779B97F4A7C15ull) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 31)) * 0x94D049BB133111EBull;
    h ^= h >> 29;
    return float(h >> 40) * (1.0f / 16777216.0f);
}

/// `origin` must already be offset from the surface it leaves; `dir` is unit; the cone's diameter
/// at distance t is max(1, 2·t·tanHalfAngle) cells.
ConeResult traceCone(const Octree& octree, vec3 origin, vec3 dir, float tanHalfAngle,
                     const ConeOptions& options, const ConeSurface* surface = nullptr);

/// Fraction (0..1) of a voxel's radiance that a cone travelling along `dir` sees (see the top
/// comment); normal and lightDir are the premultiplied sums, opacity their weight.
float litSideVisibility(vec3 normal, vec3 lightDir, float opacity, vec3 dir);

}  // namespace vct
