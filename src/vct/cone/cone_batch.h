// Many cones at once (paper §5.2's march, as cone_trace.h): the diffuse gather's cones, which all
// leave surfaces, with one aperture and one set of options, marched in SIMD lanes (sixteen on the
// AVX-512 path, eight on the AVX2 path; a lane whose cone ends takes the next cone of the batch).
// The scalar path is traceCone for each cone: the reference, which the lanes match within the
// tolerances of tests/octree/cone_batch_test.cpp. How the lanes march: docs/vct.md.
//
// Space: voxel coordinates of the R³ grid (cells), as cone_trace.h.
#pragma once

#include <span>
#include <vector>

#include "vct/cone/cone_trace.h"
#include "vct/core/simd.h"

namespace vct {

/// A cone leaving a surface: `origin` already offset from it, `dir` unit.
struct ConeQuery {
    vec3 origin{0.0f};
    vec3 dir{0.0f, 0.0f, 1.0f};
    ConeSurface surface;
};

/// The nodes of the octree's top levels in dense grids, so that a descent starts at depth
/// min(level, depth) with one lookup instead of walking down from the root: for each level
/// k ≤ depth, the node containing each cell of its 2^k grid (x fastest; kNull in empty space),
/// the grids one after the other from level 0. Derived from the octree's structure: make it anew
/// after a build or a dynamic update. At depth 5: 37,449 entries, 146 KiB.
struct TopNodes {
    static constexpr int kMaxDepth = 5;
    int depth = 0;  // min(kMaxDepth, leafLevel)
    std::vector<uint32_t> nodes;
};
TopNodes topNodes(const Octree& octree);

/// results[i] = traceCone(octree, q.origin, q.dir, tanHalfAngle, options, &q.surface) for
/// q = queries[i], equal within float rounding on the AVX2 and AVX-512 paths (their log2 and power are
/// polynomials of a few ulps; tests/octree/cone_batch_test.cpp). options.lateralTaps must be off
/// (it is for a lone cone). results.size() == queries.size(); `top` = topNodes(octree).
void traceCones(const Octree& octree, const TopNodes& top, std::span<const ConeQuery> queries,
                float tanHalfAngle, const ConeOptions& options, std::span<ConeResult> results,
                SimdPath path = activeSimdPath());

}  // namespace vct
