// Sampling the octree (paper §5, used by the cone tracer): trilinear interpolation inside a
// node's brick at an integer level, quadrilinear between two levels for a fractional one.
// Positions are voxel coordinates of the R³ grid (voxelize.h); level L has sample spacing
// R / 2^(L+1) cells (the leaf level: one cell). Values are premultiplied as stored (layout.h).
// Empty space — a node without a brick, or outside the region — returns zero without descending
// further.
#pragma once

#include "vct/octree/octree.h"

namespace vct {

struct VoxelSample {
    float opacity = 0.0f;     // directional for anisotropic lookups on inner levels
    float isoOpacity = 0.0f;  // the isotropic opacity, the weight of normal and lightDir
    vec3 color{0.0f}, normal{0.0f}, emission{0.0f}, radiance{0.0f}, lightDir{0.0f};
};

/// Isotropic lookup at `level` ∈ [0, leafLevel] (fractional: quadrilinear).
VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level);

/// Anisotropic lookup along unit direction `dir` (the direction a cone travels): on inner levels,
/// the three face values facing the direction blended by the squared direction components
/// (colour, emission, radiance, opacity; normal and light direction are isotropic); on the leaf
/// level and for isotropic octrees the isotropic value.
VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level, vec3 dir);

/// Sample spacing of `level` in cells.
inline float levelSpacing(const Octree& octree, int level) {
    return float(octree.grid.resolution >> (level + 1));
}

}  // namespace vct
