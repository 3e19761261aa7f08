// What the cone marches of cone_trace.cpp and cone_batch.cpp share: the surface clearance of the
// samples near the surface a cone leaves, the start jitter and the march's length. Internal to
// vct/cone.
#pragma once

#include <bit>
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

// A pseudo-random fraction of a cell from the origin's bits: the first sample's distance is
// jittered by up to one cell, so that the finer samples near surfaces, which would alias into
// bands parallel to nearby walls (visible in --mode ao), give fine noise instead. Deterministic:
// the same origin always gives the same march (no frame history).
inline float coneStartJitter(vec3 origin) {
    uint32_t h = std::bit_cast<uint32_t>(origin.x) * 0x9E3779B1u;
    h = (h ^ std::bit_cast<uint32_t>(origin.y)) * 0x85EBCA77u;
    h = (h ^ std::bit_cast<uint32_t>(origin.z)) * 0xC2B2AE3Du;
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    return float(h >> 8) * (1.0f / 16777216.0f);
}

// Where a march ends, in cells: ConeOptions::maxDistance, or the region's diagonal.
inline float coneMaxDistance(const Octree& octree, const ConeOptions& options) {
    return options.maxDistance > 0.0f ? options.maxDistance : float(octree.grid.resolution) * std::sqrt(3.0f);
}

}  // namespace vct
