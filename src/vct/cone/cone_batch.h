// Many cones at once (paper §5.2's march, as cone_trace.h): the diffuse gather's cones, which all
// leave surfaces, with one aperture and one set of options. On the AVX2 path eight cones march in
// lock-step, a SIMD lane each: the march's arithmetic (positions, the surface clearance, the
// sample level's log2, the opacity correction's power, the lit-side test and the front-to-back
// compositing) runs for eight cones in one instruction stream, and a lane whose cone ends takes
// the next cone of the batch, so that the lanes stay full while cones of different lengths
// finish. The octree lookups stay per lane (ConeSampler, each lane with its own cached path).
// The scalar path is traceCone for each cone: the reference.
//
// Space: voxel coordinates of the R³ grid (cells), as cone_trace.h.
#pragma once

#include <span>

#include "vct/cone/cone_trace.h"
#include "vct/core/simd.h"

namespace vct {

/// A cone leaving a surface: `origin` already offset from it, `dir` unit.
struct ConeQuery {
    vec3 origin{0.0f};
    vec3 dir{0.0f, 0.0f, 1.0f};
    ConeSurface surface;
};

/// results[i] = traceCone(octree, q.origin, q.dir, tanHalfAngle, options, &q.surface) for
/// q = queries[i], equal within float rounding on the AVX2 path (its log2 and power are
/// polynomials of a few ulps; tests/vct/cone_batch_test.cpp). options.lateralTaps must be off
/// (it is for a lone cone). results.size() == queries.size().
void traceCones(const Octree& octree, std::span<const ConeQuery> queries, float tanHalfAngle,
                const ConeOptions& options, std::span<ConeResult> results, SimdPath path = activeSimdPath());

}  // namespace vct
