// What the cone marches of cone_trace.cpp and cone_batch.cpp share: the surface clearance of the
// samples near the surface a cone leaves and the march's length. Internal to
// vct/cone.
#pragma once

#include <cmath>
#include <cstdint>

#include "vct/cone/cone_trace.h"
#include "vct/core/math.h"

namespace vct {

// Footprint clearance. A sample of spacing h (the cone diameter picks the level) interpolates
// lattice values that each filter the cells within one spacing of them, so it takes in geometry up
// to about 2h away, and the leaf box filter adds a cell: a surface's own voxels (one cell thick)
// enter a sample whose centre is less than ≈ 1 + 3h above the surface's tangent plane. The ring
// cones of the diffuse set are tangent to that plane, so at their own level they would always see
// the surface they leave (an open plane would light and occlude itself). Samples therefore use the
// spacing min(d, (height − kConeSurfaceReach) / kConeClearance): near the surface a finer level
// than the cone's diameter, i.e. the cone's cross-section is represented by its part away from the
// surface, and the cones do not mistake their own surface for an occluder. Clearance 3 keeps a
// plane's self-lighting below 0.5 %, 2 does not (tests/vct/furnace_test.cpp). Lifting the sample
// centres along the normal instead would bend the cones towards it.
constexpr float kConeClearance = 3.0f;
constexpr float kConeSurfaceReach = 1.0f;  // cells: the surface's own voxels and the leaf box filter

// Where a march ends, in cells: ConeOptions::maxDistance, or the region's diagonal.
inline float coneMaxDistance(const Octree& octree, const ConeOptions& options) {
    return options.maxDistance > 0.0f ? options.maxDistance : float(octree.grid.resolution) * std::sqrt(3.0f);
}

}  // namespace vct
