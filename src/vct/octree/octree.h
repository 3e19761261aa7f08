// The sparse voxel octree (paper §4, OpenGL Insights ch. 22) built on the CPU from a voxelization:
// node pool + brick pool (layout.h), built top-down level by level, leaf bricks filled from the
// voxel cells, inner bricks filtered bottom-up (filter/mipmap.h).
//
// Space: voxel coordinates of the R³ grid (voxelize.h): cell (i,j,k) spans [i,i+1)×[j,j+1)×[k,k+1).
// A node at level L spans R/2^L cells per axis; leaves (level log2(R) − 1) span 2 cells, so a leaf
// brick's samples are one cell apart, at cell corners.
//
// Leaf samples: a sample at a cell corner is shared by up to 8 cells (and up to 8 leaves); its
// value is the trilinear splat of those cells' (premultiplied) values at their surface centroids,
// empty cells counting as zero (a centred centroid gives each corner 1/8: the box filter). Every
// brick holding a sample computes it from the same cells in the same order, so shared samples are
// equal bit for bit (the border transfer of the paper is built into the gather; docs/octree.md).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "vct/core/math.h"
#include "vct/core/memory.h"
#include "vct/core/result.h"
#include "vct/octree/layout.h"
#include "vct/voxelize/voxelize.h"

namespace vct {

/// Room kept free for dynamic geometry (octree/dynamic.h): per level, node tiles after the static
/// ones; bricks after the static inner bricks and after the static leaf bricks.
struct OctreeReserve {
    std::vector<uint32_t> tiles;  // per level (index = level, 0 unused: the root is never dynamic)
    uint32_t innerBricks = 0;
    uint32_t leafBricks = 0;
};

struct OctreeOptions {
    bool anisotropic = true;  // 6 directional values per sample on inner levels
    uint64_t maxBytes = 0;    // 0 = no limit; else the build fails before allocating more
    OctreeReserve reserve;    // none by default: a static octree
    bool shell = false;       // data leaves include the one-cell shell (dataNodeKeys)
    // The colour (opacity × albedo) per sample and, on anisotropic inner levels, per direction
    // (layout.h). Only the voxel view reads it: the cones read the injected radiance, which has the
    // albedo in it, and further bounces take it from the voxel cells. Without it (the default)
    // neither colour array exists, the leaves and the filter neither compute nor write it (93 MB
    // at R = 512 on Crytek Sponza), and a lookup's colour is zero.
    bool color = false;
};

/// Flat arrays, one per record (layout.h), indexed by brickSampleIndex.
struct BrickPool {
    uint32_t count = 0;
    PoolArray<svo::SurfaceRecord> surface;  // opacity, normal, light direction
    PoolArray<svo::LightRecord> light;      // radiance, emission
    PoolArray<Half3> color;                 // opacity × albedo; empty without OctreeOptions::color
    // Per brick: 0 where its light — radiance and light direction, and on an inner brick its
    // directional radiance — is known to be zero at every sample (as the pools start), else 1.
    // Every pass that writes light keeps it (writeLeafRadiance, the light filters of
    // filter/mipmap.h): a light pass leaves a brick whose inputs are all dark as it is when it
    // holds zeros already (a sun over Crytek Sponza lights the neighbourhoods of 30 % of the
    // leaves' parents at R = 512).
    PoolArray<uint8_t> lit;
    void resize(uint32_t bricks, bool withColor);
    bool hasColor() const { return !color.empty(); }
    size_t bytes() const;
};

/// Directional values of the inner bricks (bricks [0, count) are the inner ones: bricks are
/// allocated level by level from the root), indexed by directionalIndex (layout.h).
struct DirectionalPool {
    uint32_t count = 0;
    PoolArray<svo::OpacityRadiance> opacityRadiance;
    PoolArray<Half3> color, emission;  // color: empty without OctreeOptions::color
    void resize(uint32_t bricks, bool withColor);
    bool hasColor() const { return !color.empty(); }
    size_t bytes() const;
};

/// The dynamic part of an octree (octree/dynamic.h): what the last update allocated in the
/// reserves and which static nodes it gave children or a brick (to be given back next update).
struct DynamicPart {
    std::vector<uint32_t> levelStaticEnd;  // static nodes of L: [levelStart[L], levelStaticEnd[L])
    std::vector<uint32_t> levelDynamic;    // dynamic nodes of L: levelDynamic[L] after levelStaticEnd[L]
    uint32_t innerBrickEnd = 0, innerDynamic = 0;  // inner reserve: [innerBrickEnd, +innerDynamic)
    uint32_t leafBrickEnd = 0, leafDynamic = 0;    // leaf reserve: [leafBrickEnd, +leafDynamic)
    std::vector<uint32_t> borrowed;  // static nodes given children or a brick, by level, key order
    std::vector<uint32_t> cells;     // Morton codes of the dynamic cells inserted
};

/// Per node of a level, its 27 same-level neighbours (levelNeighborhood); on huge pages (108 B per
/// node: 26 MB for the 239,617 inner nodes of Crytek Sponza at R = 512).
using LevelNeighborhood = PoolArray<std::array<uint32_t, 27>>;

/// What the passes that gather across node borders derive from the nodes alone (and, for the
/// leaves' cell runs, from one voxelization): kept while neither changes, so that the frames of a
/// static scene derive them once (a moving light re-filters every frame).
struct DerivedStructure {
    // Per inner level 0..leafLevel − 1: the leaf passes find a leaf's neighbours through its
    // parent's (the leaf level's own would be 87 MB of the 113 at R = 512 on Crytek Sponza).
    std::vector<LevelNeighborhood> neighborhoods;
    // Per tile of 8 leaf-level nodes (t = (i − levelStart[leafLevel]) / 8: leaves come in tiles),
    // the index of its cell at tile-local (x, y, z) ∈ [0, 4)³ in the voxelization they were
    // derived for, at leafCellAt[64t + x + 4y + 16z], or kNull (so that a row of a tile's cells
    // is 16 contiguous bytes): 32 B per leaf, read instead of the 60-byte cells themselves.
    // Both on huge pages, first touched by the parallel passes that fill them (in 4 KB pages, from
    // one thread, their 66 MB at R = 512 would be a large part of writeLeafBricks' time).
    const VoxelCell* cellsData = nullptr;
    size_t cellsSize = 0;
    PoolArray<uint32_t> leafCellAt;
    // Per leaf-level node, its cells' run in that voxelization as first index << 4 | count
    // (count ≤ 8): a tile's 8 leaves' runs are one run, so a pass over a tile's own cells reads
    // 64 bytes here instead of leafCellAt's 256.
    PoolArray<uint64_t> leafCellRun;
    PoolArray<vec3> cellCentroid;  // per cell of that voxelization (a compact copy)
};

struct Octree {
    VoxelGrid grid;
    int leafLevel = 0;  // log2(R) − 1; levels 0..leafLevel
    std::vector<svo::Node> nodes;
    std::vector<uint32_t> nodeKey;  // Morton key of the node's coordinates at its level
    // Nodes of level L are [levelStart[L], levelStart[L+1]): the static ones sorted by key, then
    // (with a reserve) the dynamic ones sorted by key, then free slots (null nodes).
    std::vector<uint32_t> levelStart;
    // Static bricks of level L: [levelBrickStart[L], levelBrickStart[L+1]); the reserves sit after
    // the static inner bricks (before levelBrickStart[leafLevel]) and after the static leaf bricks.
    std::vector<uint32_t> levelBrickStart;
    DynamicPart dynamic;  // levelStaticEnd empty: no reserve (a static octree)
    BrickPool bricks;
    DirectionalPool directional;  // empty unless anisotropic
    bool anisotropic = false;
    bool shell = false;  // built with OctreeOptions::shell
    // Some leaf brick was written with emission (writeLeafBricks; stays set after a partial
    // write, so it may be true with none left): cones skip the emission arrays when false.
    bool emissive = false;
    uint64_t fragments = 0;

    int levels() const { return leafLevel + 1; }
    uint32_t levelNodeCount(int level) const {
        return levelStart[size_t(level) + 1] - levelStart[size_t(level)];
    }
    /// Node at `level` with integer coordinates c, or kNull if the octree has none there.
    uint32_t findNode(int level, ivec3 c) const;
    uint32_t findNodeByKey(int level, uint32_t key) const;
    /// End of the static nodes of `level` (levelStart[level + 1] without a reserve).
    uint32_t levelStaticEnd(int level) const {
        return dynamic.levelStaticEnd.empty() ? levelStart[size_t(level) + 1]
                                              : dynamic.levelStaticEnd[size_t(level)];
    }
    size_t nodeBytes() const;

    /// levelNeighborhood of every inner level, derived on first use and kept until forgetDerived(). The
    /// first use fills the cache: not from two threads at once (the passes call it before their
    /// parallel loops).
    const std::vector<LevelNeighborhood>& neighborhoods() const;
    /// The leaves' cell runs in `voxels` (re-derived when called with another voxelization).
    const DerivedStructure& leafCells(const Voxelization& voxels) const;
    /// Whoever changes nodes (octree/dynamic.h) or a voxelization's cells in place calls this.
    void forgetDerived() { derived.reset(); }
    // Shared between copies of the octree (it is immutable once derived); a copy that changes
    // its nodes forgets its own pointer only.
    mutable std::shared_ptr<DerivedStructure> derived;
};

/// The keys of the nodes that hold data, per level (index = level, each sorted and unique): the
/// leaves that contain cells and their ancestors. With `shell`, every leaf with a cell in its
/// 4×4×4 block (its own 2×2×2 cells and a one-cell shell), i.e. whose corner samples are not all
/// zero. A leaf without a brick reads as empty, so a leaf next to a surface needs its brick for
/// the samples on its face: else the field drops to zero across the face, and a surface moving
/// into the leaf makes its brick, face samples included, appear at once — a jump of the light
/// (tests/vct/flicker_test.cpp). The shell costs 1.6× the octree memory (Sponza, R = 256), so
/// only octrees with dynamic geometry take it (docs/vct.md, "Temporal stability"). (An inner
/// node's tent also reaches half a child into its neighbours; bricks for those too would cost
/// 1.9× and do not change the measured flicker.) `cellMortons`: sorted.
std::vector<std::vector<uint32_t>> dataNodeKeys(const std::vector<uint32_t>& cellMortons, int resolution,
                                                bool shell);

/// Top-down build of the node pool and brick allocation (paper §4.1): per level, flag the nodes
/// that hold data (the ancestors of dataLeafKeys), give each flagged node a 2×2×2 child tile, initialise,
/// repeat to the leaves; then one brick per node that holds data. Allocation uses an exclusive prefix sum
/// over the flags — the deterministic equivalent of the paper's atomic counter: the same tiles, in key order
/// whatever the thread schedule. With options.reserve, free room for dynamic nodes and bricks follows the
/// static ones (and no cells is no error: the root alone). Errors when options.maxBytes would be exceeded.
Result<Octree> buildOctreeStructure(const Voxelization& voxels, const OctreeOptions& options);

/// Fills the leaf bricks' opacity, colour (where kept), normal and emission from the voxel cells
/// (see the top comment). Without emitters (Octree::emissive) the emission is left at the pool's
/// zero.
void writeLeafBricks(Octree& octree, const Voxelization& voxels);
/// The same for the listed leaf nodes only (those without a brick are skipped): the same bits as
/// the full pass gives them.
void writeLeafBricks(Octree& octree, const Voxelization& voxels, const std::vector<uint32_t>& leaves);

/// Light of one voxel cell (light injection), premultiplied like VoxelCell.
struct CellLight {
    vec3 radiance{0.0f};  // opacity × mean outgoing diffuse radiance over all the cell's surface
    vec3 lightDir{0.0f};  // opacity × mean unit direction towards the light (radiance-weighted)
};

/// Fills the leaf bricks' radiance and light direction from per-cell light (indexed like
/// voxels.cells), with the same box filter as writeLeafBricks. With `previous` (the light written
/// last time, same cells), only the leaves whose 4×4×4 cell neighbourhood holds a cell whose light
/// differs are rewritten — this is how a frame finds what its light injection changed, exactly
/// (finer than the paper's light-view map) — and, with `changed` (one flag per node), they are
/// flagged for refilterChanged (filter/mipmap.h). Leaves already flagged in `changed` (their
/// geometry was rewritten: octree/dynamic.h) are rewritten whatever `previous` says. Keeps
/// BrickPool::lit: a leaf whose cells are all dark is left as it is where it holds zeros already.
/// `litCells` (optional, one per cell): 1 where `light` holds light (radiance or light direction
/// not zero), else 0, as injectDeltaLights gives them; without `previous`, the pass does not then
/// find them itself.
void writeLeafRadiance(Octree& octree, const Voxelization& voxels, const std::vector<CellLight>& light,
                       const std::vector<CellLight>* previous = nullptr,
                       std::vector<uint8_t>* changed = nullptr,
                       const std::vector<uint8_t>* litCells = nullptr);

/// The whole static build: structure, leaf bricks, filtering of the inner levels' geometry (no
/// light yet: FilterAttributes::Geometry).
Result<Octree> buildOctree(const Voxelization& voxels, const OctreeOptions& options);

struct OctreeTimings {
    double voxelizeMs = 0.0;
    double buildMs = 0.0;   // structure + leaf bricks
    double filterMs = 0.0;  // inner levels
};

/// From a scene: voxel grid at `resolution`, voxelization, build, filtering, timed.
Result<Octree> buildSceneOctree(const Scene& scene, int resolution, const OctreeOptions& options,
                                OctreeTimings* timings = nullptr);

/// The 26 same-level neighbours of every node of `level`, as an array of 27 entries per node
/// (offset (dx,dy,dz) ∈ {−1,0,1}³ at (dx+1) + 3(dy+1) + 9(dz+1); entry 13 is the node itself),
/// derived top-down from the parent level's — O(1) per node. Used by the passes that gather
/// across node borders.
LevelNeighborhood levelNeighborhood(const Octree& octree, int level, const LevelNeighborhood& parentLevel);

}  // namespace vct
