// Sampling the octree (paper §5, used by the cone tracer): trilinear interpolation inside a
// node's brick at an integer level, quadrilinear between two levels for a fractional one.
// Positions are voxel coordinates of the R³ grid (voxelize.h); level L has sample spacing
// R / 2^(L+1) cells (the leaf level: one cell). Values are premultiplied as stored (layout.h).
// Empty space — a node without a brick, or outside the region — returns zero without descending
// further.
#pragma once

#include "vct/core/simd.h"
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
/// level and for isotropic octrees the isotropic value. The colour is zero in an octree built
/// without OctreeOptions::color.
VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level, vec3 dir);

/// What a cone composites (VoxelSample without the colour): the cone tracer's lookups.
struct ConeSample {
    float opacity = 0.0f;
    float isoOpacity = 0.0f;
    vec3 normal{0.0f}, emission{0.0f}, radiance{0.0f}, lightDir{0.0f};
};

/// The cone tracer's lookups (the same values as sampleOctree's fields, paper §5.2's "octree
/// descent that re-uses the previous sample's path"): it keeps the node path of its last lookup
/// and starts the next descent at the deepest node both positions share — a cone's successive
/// samples, and the two levels of a quadrilinear sample, share most of it. It reads only what a
/// cone composites (no colour; on anisotropic inner levels, no isotropic radiance or emission; no
/// directional emission in an octree without emitters, Octree::emissive — the isotropic emission
/// shares its record, and the AVX2 path its load, with the radiance).
/// The scalar path takes sampleOctree's sums in its order (equal up to the compiler's choice of
/// FMA contractions, an ulp); the AVX2 path reads each corner's record (layout.h) with one load,
/// a brick row's pair of directional records with one, and sums in another order (equal within
/// float rounding: tests/octree/sample_test.cpp).
/// One per thread and cone: it is a small cache, not thread-safe.
class ConeSampler {
  public:
    explicit ConeSampler(const Octree& octree, SimdPath path = activeSimdPath());

    /// As sampleOctree(octree, voxelPos, level[, *dir]); dir (unit) = nullptr: isotropic.
    ConeSample sample(vec3 voxelPos, float level, const vec3* dir);

    /// Nodes visited by descents since construction (the cost the path re-use saves).
    uint64_t nodeVisits() const { return visits_; }

  private:
    static constexpr int kMaxLevels = 16;
    ConeSample sampleLevel(vec3 p, int level, const vec3* dir);
    // Levels l0 and l0 + 1 with shares 1 − t and t (t = 0: l0 alone) in one AVX2 accumulation.
    ConeSample sampleAvx2(vec3 p, int l0, float t, const vec3* dir);
    uint32_t descend(vec3 p, int level, vec3& nodeMin, float& nodeSize);
    bool leafCell(vec3 p, ivec3& cell) const;
    int pathTo(ivec3 cell, int level);

    const Octree& octree_;
    SimdPath simd_;
    int log2Resolution_;
    ivec3 cell_{-1};  // the leaf-grid cell of the cached path
    int depth_ = 0;   // path_[0..depth_] are the nodes containing cell_
    uint32_t path_[kMaxLevels];
    uint64_t visits_ = 0;
};

/// The AVX2 brick sums of ConeSampler's lookups, for a caller that found the nodes itself (the
/// cone batch's vector descent, cone/cone_batch.cpp): the lookup at p (inside the region, `cell`
/// its leaf-grid cell) on level l0 and, where t > 0, with shares 1 − t and t, on l0 + 1, where
/// brick0 and brick1 are the bricks of the nodes containing p on those levels (svo::kNull: no
/// brick, or no node). x86-64 only, and only where detectedSimdPath() is kAvx2 or wider.
ConeSample coneSampleFromBricks(const Octree& octree, vec3 p, ivec3 cell, int l0, float t, uint32_t brick0,
                                uint32_t brick1, const vec3* dir);

/// Sample spacing of `level` in cells.
inline float levelSpacing(const Octree& octree, int level) {
    return float(octree.grid.resolution >> (level + 1));
}

}  // namespace vct
