// Dynamic geometry in the octree (paper §4.3, "fully dynamic content"; OpenGL Insights ch. 22
// §22.5.4): the static geometry is voxelized and built once, with room kept free after it (a
// static high-water mark per level: OctreeReserve); every frame the dynamic meshes are voxelized
// again and their cells inserted into that room. An update first gives back everything the last
// one took — the reserves are emptied and the static nodes it gave children or a brick
// ("borrowed") become empty again — then allocates for the new cells, top-down, in key order
// (deterministic), and rewrites the leaf bricks whose 4×4×4 cell block held a dynamic cell last
// frame or holds one now. Static nodes and bricks are never rebuilt, dropping the dynamic part
// costs what it holds, and the pools stay at their reserved size whatever the number of frames.
//
// After an update the inner levels still hold the old filtering of what changed: refilterChanged
// (filter/mipmap.h) with the update's flags brings them to this frame.
#pragma once

#include <cstdint>
#include <vector>

#include "vct/core/result.h"
#include "vct/octree/octree.h"

namespace vct {

/// Room for dynamic cells like `dynamicCells`: per level, `growth` × the number of nodes that hold
/// them (dataNodeKeys with `shell`; each may need a child tile and a brick), plus one, so that the
/// object may move and turn before the reserve runs out.
OctreeReserve dynamicReserve(const Voxelization& dynamicCells, int leafLevel, float growth = 2.0f,
                             bool shell = true);

struct DynamicUpdateStats {
    uint32_t dynamicNodes = 0;     // nodes allocated in the reserves
    uint32_t dynamicBricks = 0;    // bricks allocated in the reserves
    uint32_t borrowed = 0;         // static nodes given children or a brick
    uint32_t leavesRewritten = 0;  // leaf bricks whose geometry was rewritten
};

/// Gives back the last update's dynamic part, inserts `dynamicCells` (this frame's voxelization
/// of the dynamic meshes; `merged` = mergeVoxelizations(static cells, dynamicCells)) and rewrites
/// the geometry of the leaves around the old and new dynamic cells from `merged`. Flags in
/// `changed` (one per node, zero-initialised by the caller) the leaves rewritten, the borrowed
/// nodes given back and the inner nodes whose filtering reaches the old or new dynamic cells, for
/// refilterChanged. Errors when a reserve is too small, naming it; the octree is then half
/// updated and must be rebuilt (buildDynamicOctree with a larger reserve).
Result<DynamicUpdateStats> updateDynamicOctree(Octree& octree, const Voxelization& merged,
                                               const Voxelization& dynamicCells,
                                               std::vector<uint8_t>& changed);

/// From scratch: the static structure with `options.reserve`, the dynamic cells inserted, every
/// leaf brick written from `merged` and every level filtered — what a sequence's first frame
/// builds, and again when a reserve runs out.
Result<Octree> buildDynamicOctree(const Voxelization& staticCells, const Voxelization& dynamicCells,
                                  const Voxelization& merged, const OctreeOptions& options);

}  // namespace vct
