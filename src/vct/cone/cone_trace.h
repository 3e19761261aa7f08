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
/// tests/vct/furnace_test.cpp). With a surface, the march also starts at a pseudo-random distance
/// in [0, 1) cell (a hash of the origin) that turns the finer samples' aliasing into noise.
struct ConeSurface {
    vec3 point{0.0f};
    vec3 normal{0.0f};
};

/// `origin` must already be offset from the surface it leaves; `dir` is unit; the cone's diameter
/// at distance t is max(1, 2·t·tanHalfAngle) cells.
ConeResult traceCone(const Octree& octree, vec3 origin, vec3 dir, float tanHalfAngle,
                     const ConeOptions& options, const ConeSurface* surface = nullptr);

/// Fraction (0..1) of a voxel's radiance that a cone travelling along `dir` sees (see the top
/// comment); normal and lightDir are the premultiplied sums, opacity their weight.
float litSideVisibility(vec3 normal, vec3 lightDir, float opacity, vec3 dir);

}  // namespace vct
