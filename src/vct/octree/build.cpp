// Octree construction, top-down level by level (paper §4.1; OpenGL Insights ch. 22 §22.5):
// flag → allocate child tiles → initialise, from the root to the leaves, then bricks.
#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstring>
#include <iterator>
#include <type_traits>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <fmt/format.h>

#include "vct/filter/mipmap.h"
#include "vct/octree/octree.h"

namespace vct {

using svo::kNull;

void BrickPool::resize(uint32_t bricks, bool withColor) {
    count = bricks;
    const size_t n = size_t(bricks) * svo::kBrickSamples;
    surface = PoolArray<svo::SurfaceRecord>(n);
    light = PoolArray<svo::LightRecord>(n);
    color = withColor ? PoolArray<Half3>(n) : PoolArray<Half3>();
    lit = PoolArray<uint8_t>(bricks);
}

size_t BrickPool::bytes() const {
    return surface.size() * svo::kSampleBytes + color.size() * svo::kColorBytes + lit.size();
}

void DirectionalPool::resize(uint32_t bricks, bool withColor) {
    count = bricks;
    const size_t n = size_t(bricks) * svo::kFaces * svo::kBrickSamples;
    opacityRadiance = PoolArray<svo::OpacityRadiance>(n);
    color = withColor ? PoolArray<Half3>(n) : PoolArray<Half3>();
    emission = PoolArray<Half3>(n);
}

size_t DirectionalPool::bytes() const {
    return opacityRadiance.size() * svo::kDirectionalSampleBytes + color.size() * svo::kColorBytes;
}

size_t Octree::nodeBytes() const {
    return nodes.size() * sizeof(svo::Node) + nodeKey.size() * sizeof(uint32_t) +
           levelStart.size() * sizeof(uint32_t);
}

uint32_t Octree::findNodeByKey(int level, uint32_t key) const {
    if (level < 0 || level > leafLevel) return kNull;
    // Two sorted runs: the static nodes, then the dynamic ones.
    const uint32_t runs[2][2] = {
            {levelStart[size_t(level)], levelStaticEnd(level)},
            {levelStaticEnd(level),
             levelStaticEnd(level) +
                     (dynamic.levelDynamic.empty() ? 0 : dynamic.levelDynamic[size_t(level)])}};
    for (const auto& run : runs) {
        const auto begin = nodeKey.begin() + run[0], end = nodeKey.begin() + run[1];
        const auto it = std::lower_bound(begin, end, key);
        if (it != end && *it == key) return uint32_t(it - nodeKey.begin());
    }
    return kNull;
}

uint32_t Octree::findNode(int level, ivec3 c) const {
    if (level < 0 || level > leafLevel) return kNull;
    const int n = 1 << level;
    if (c.x < 0 || c.y < 0 || c.z < 0 || c.x >= n || c.y >= n || c.z >= n) return kNull;
    return findNodeByKey(level, mortonEncode(uint32_t(c.x), uint32_t(c.y), uint32_t(c.z)));
}

namespace {

constexpr size_t kNodeRecordBytes = sizeof(svo::Node) + sizeof(uint32_t);
constexpr size_t kBrickBytes = svo::kBrickSamples * svo::kSampleBytes + sizeof(uint8_t);  // + BrickPool::lit
constexpr size_t kBrickColorBytes = svo::kBrickSamples * svo::kColorBytes;
constexpr size_t kDirectionalBrickBytes = svo::kBrickSamples * svo::kFaces * svo::kDirectionalSampleBytes;

// First index of the cells inside the node with `key` at `level` (cells are Morton-sorted).
size_t firstCell(const std::vector<VoxelCell>& cells, uint32_t key, int shift) {
    const uint64_t lo = uint64_t(key) << shift;
    return size_t(std::lower_bound(cells.begin(), cells.end(), lo,
                                   [](const VoxelCell& c, uint64_t k) { return uint64_t(c.morton) < k; }) -
                  cells.begin());
}

Error limitError(const char* what, uint64_t need, uint64_t limit) {
    return Error{
            fmt::format("octree: the {} would need {:.1f} MiB, over the limit of {:.1f} MiB (--max-memory); "
                        "lower the voxel resolution",
                        what, double(need) / 1048576.0, double(limit) / 1048576.0)};
}

}  // namespace

namespace {

// The parent-level keys of `children` (sorted keys of one level) and of the parent positions
// that a child touches across a face, edge or corner (inside the `parentsPerAxis`³ grid).
std::vector<uint32_t> parentsAndTouched(const std::vector<uint32_t>& children, int parentsPerAxis) {
    if (children.empty()) return {};
    // Which of a parent's 8 children touch the side (dx, dy, dz) ∈ {−1,0,1}³: on each axis, any
    // child for 0, those at local 0 for −1, at local 1 for +1.
    std::array<uint8_t, 27> touching{};
    for (int k = 0; k < 27; ++k) {
        const ivec3 d(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
        for (uint32_t c = 0; c < 8; ++c) {
            const ivec3 b(int(c & 1), int((c >> 1) & 1), int(c >> 2));
            bool t = true;
            for (int a = 0; a < 3; ++a) t = t && (d[a] == 0 || (d[a] == 1) == (b[a] == 1));
            if (t) touching[size_t(k)] |= uint8_t(1u << c);
        }
    }
    std::vector<uint32_t> own;
    std::vector<uint8_t> masks;
    for (const uint32_t m : children) {
        if (own.empty() || own.back() != (m >> 3)) {
            own.push_back(m >> 3);
            masks.push_back(0);
        }
        masks.back() |= uint8_t(1u << (m & 7u));
    }
    tbb::enumerable_thread_specific<std::vector<uint32_t>> found;
    tbb::parallel_for(
            tbb::blocked_range<size_t>(0, own.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
                std::vector<uint32_t>& out = found.local();
                for (size_t i = r.begin(); i < r.end(); ++i) {
                    const ivec3 l = mortonDecode(own[i]);
                    for (int k = 0; k < 27; ++k) {
                        if (k == 13 || !(masks[i] & touching[size_t(k)])) continue;
                        const ivec3 q = l + ivec3(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
                        if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= parentsPerAxis || q.y >= parentsPerAxis ||
                            q.z >= parentsPerAxis)
                            continue;
                        const uint32_t key = mortonEncode(uint32_t(q.x), uint32_t(q.y), uint32_t(q.z));
                        if (!std::binary_search(own.begin(), own.end(), key)) out.push_back(key);
                    }
                }
            });
    std::vector<uint32_t> keys = std::move(own);
    for (const std::vector<uint32_t>& part : found) keys.insert(keys.end(), part.begin(), part.end());
    tbb::parallel_sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    return keys;
}

}  // namespace

std::vector<std::vector<uint32_t>> dataNodeKeys(const std::vector<uint32_t>& cells, int resolution,
                                                bool shell) {
    const int leafLevel = std::countr_zero(unsigned(resolution)) - 1;
    std::vector<std::vector<uint32_t>> keys(size_t(leafLevel) + 1);
    // The cells are the leaves' children: a leaf touched by a cell holds data with the shell.
    for (int level = leafLevel; level >= 0; --level) {
        if (level == leafLevel && shell) {
            keys[size_t(level)] = parentsAndTouched(cells, resolution / 2);
            continue;
        }
        const std::vector<uint32_t>& children = level == leafLevel ? cells : keys[size_t(level) + 1];
        std::vector<uint32_t>& parents = keys[size_t(level)];
        for (const uint32_t k : children)
            if (parents.empty() || parents.back() != (k >> 3)) parents.push_back(k >> 3);
    }
    return keys;
}

LevelNeighborhood levelNeighborhood(const Octree& octree, int level, const LevelNeighborhood& parentLevel) {
    const uint32_t start = octree.levelStart[size_t(level)];
    LevelNeighborhood out(octree.levelNodeCount(level));
    if (level == 0) {
        out[0].fill(kNull);
        out[0][13] = 0;
        return out;
    }
    const uint32_t parentStart = octree.levelStart[size_t(level) - 1];
    const uint32_t parents = octree.levelNodeCount(level - 1);
    tbb::parallel_for(
            tbb::blocked_range<uint32_t>(0, parents, 256), [&](const tbb::blocked_range<uint32_t>& r) {
                for (uint32_t pi = r.begin(); pi < r.end(); ++pi) {
                    const svo::Node& parent = octree.nodes[parentStart + pi];
                    if (parent.children == kNull) continue;
                    const auto& pn = parentLevel[pi];
                    for (uint32_t ci = 0; ci < 8; ++ci) {
                        const ivec3 bits(int(ci & 1), int((ci >> 1) & 1), int((ci >> 2) & 1));
                        auto& entry = out[parent.children + ci - start];
                        for (int dz = -1; dz <= 1; ++dz)
                            for (int dy = -1; dy <= 1; ++dy)
                                for (int dx = -1; dx <= 1; ++dx) {
                                    const ivec3 q =
                                            bits + ivec3(dx, dy, dz);  // in [−1, 2]: the parent's tile ± 1
                                    const ivec3 po((q.x + 2) / 2 - 1, (q.y + 2) / 2 - 1, (q.z + 2) / 2 - 1);
                                    const uint32_t np =
                                            pn[size_t((po.x + 1) + 3 * (po.y + 1) + 9 * (po.z + 1))];
                                    uint32_t n = kNull;
                                    if (np != kNull && octree.nodes[np].children != kNull)
                                        n = octree.nodes[np].children + svo::childIndex(uint32_t(q.x & 1),
                                                                                        uint32_t(q.y & 1),
                                                                                        uint32_t(q.z & 1));
                                    entry[size_t((dx + 1) + 3 * (dy + 1) + 9 * (dz + 1))] = n;
                                }
                    }
                }
            });
    return out;
}

const std::vector<LevelNeighborhood>& Octree::neighborhoods() const {
    if (!derived) derived = std::make_shared<DerivedStructure>();
    if (derived->neighborhoods.empty()) {
        derived->neighborhoods.resize(size_t(leafLevel));
        for (int level = 0; level < leafLevel; ++level)
            derived->neighborhoods[size_t(level)] = levelNeighborhood(
                    *this, level,
                    level == 0 ? LevelNeighborhood{} : derived->neighborhoods[size_t(level) - 1]);
    }
    return derived->neighborhoods;
}

namespace {
// Where DerivedStructure::leafCellAt holds the cell at local position m (its low 3 Morton bits) of
// leaf-level node i (index within the level): in its tile of 8 leaves (i / 8), at the tile-local
// cell x + 4y + 16z, x = 2·(i's bit 0) + (m's bit 0) and so on.
size_t leafCellIndex(uint32_t i, uint32_t m) {
    const uint32_t c = i & 7u;
    const uint32_t x = 2 * (c & 1) + (m & 1), y = (c & 2) + ((m >> 1) & 1), z = ((c >> 1) & 2) + (m >> 2);
    return size_t(i & ~7u) * 8 + x + 4 * y + 16 * z;
}
}  // namespace

const DerivedStructure& Octree::leafCells(const Voxelization& voxels) const {
    neighborhoods();
    DerivedStructure& d = *derived;
    if (d.cellsData == voxels.cells.data() && d.cellsSize == voxels.cells.size() && !d.leafCellAt.empty())
        return d;
    const uint32_t start = levelStart[size_t(leafLevel)];
    const uint32_t count = levelNodeCount(leafLevel);
    d.leafCellAt = PoolArray<uint32_t>(std::max(size_t(count) * 8, size_t(64)));
    d.leafCellRun = PoolArray<uint64_t>(count);
    // Each leaf's cells: a contiguous run of the Morton-sorted cells (at most 8).
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, count, 1024),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                          for (uint32_t i = r.begin(); i < r.end(); ++i) {
                              for (uint32_t m = 0; m < 8; ++m) d.leafCellAt[leafCellIndex(i, m)] = kNull;
                              d.leafCellRun[i] = 0;
                              const uint32_t key = nodeKey[start + i];
                              if (key == kNull) continue;  // a free reserve slot
                              const size_t first = firstCell(voxels.cells, key, 3);
                              size_t c = first;
                              for (; c < voxels.cells.size() && (voxels.cells[c].morton >> 3) == key; ++c)
                                  d.leafCellAt[leafCellIndex(i, voxels.cells[c].morton & 7u)] = uint32_t(c);
                              d.leafCellRun[i] = uint64_t(first) << 4 | uint64_t(c - first);
                          }
                      });
    d.cellCentroid = PoolArray<vec3>(voxels.cells.size());
    tbb::parallel_for(size_t(0), voxels.cells.size(),
                      [&](size_t c) { d.cellCentroid[c] = voxels.cells[c].centroid; });
    d.cellsData = voxels.cells.data();
    d.cellsSize = voxels.cells.size();
    return d;
}

Result<Octree> buildOctreeStructure(const Voxelization& voxels, const OctreeOptions& options) {
    const int resolution = voxels.grid.resolution;
    VCT_CHECK(resolution >= 2 && std::has_single_bit(unsigned(resolution)));
    const OctreeReserve& reserve = options.reserve;
    const bool dynamic = !reserve.tiles.empty();
    if (voxels.cells.empty() && !dynamic)
        return Error{"octree: the scene has no surface inside the voxel region"};
    Octree o;
    o.grid = voxels.grid;
    o.leafLevel = std::countr_zero(unsigned(resolution)) - 1;
    o.fragments = voxels.fragments;
    o.anisotropic = options.anisotropic;
    o.shell = options.shell;
    if (dynamic) {
        VCT_CHECK_EQ(reserve.tiles.size(), size_t(o.levels()));
        o.dynamic.levelStaticEnd.assign(size_t(o.levels()), 0);
        o.dynamic.levelDynamic.assign(size_t(o.levels()), 0);
        o.dynamic.levelStaticEnd[0] = 1;
    }

    o.nodes.push_back(svo::Node{});
    o.nodeKey.push_back(0);
    o.levelStart = {0, 1};
    std::vector<uint32_t> mortons(voxels.cells.size());
    for (size_t i = 0; i < mortons.size(); ++i) mortons[i] = voxels.cells[i].morton;
    const std::vector<std::vector<uint32_t>> dataKeys = dataNodeKeys(mortons, resolution, options.shell);
    std::vector<uint8_t> holdsData = {1};  // per node: holds data
    for (int level = 0; level <= o.leafLevel; ++level) {
        const uint32_t begin = o.levelStart[size_t(level)], end = o.levelStaticEnd(level);
        // Flag: a node holds data if its key is among the level's data keys (whose parents hold
        // data in turn, so every such node lies in a tile of the level above).
        const std::vector<uint32_t>& keys = dataKeys[size_t(level)];
        tbb::parallel_for(tbb::blocked_range<uint32_t>(begin, end, 1024),
                          [&](const tbb::blocked_range<uint32_t>& r) {
                              for (uint32_t n = r.begin(); n < r.end(); ++n)
                                  holdsData[n] = std::binary_search(keys.begin(), keys.end(), o.nodeKey[n]);
                          });
        if (level == o.leafLevel) break;
        // The level's reserve (free null nodes) follows its static nodes.
        const uint32_t levelEnd = o.levelStart[size_t(level) + 1];
        // Allocate: an exclusive prefix sum over the flags numbers the child tiles.
        uint32_t tiles = 0;
        for (uint32_t n = begin; n < end; ++n) {
            if (!holdsData[n]) continue;
            o.nodes[n].children = levelEnd + svo::kTileNodes * tiles++;
        }
        const uint64_t staticEnd = uint64_t(levelEnd) + uint64_t(svo::kTileNodes) * tiles;
        const uint64_t nodeCount =
                staticEnd + (dynamic ? uint64_t(svo::kTileNodes) * reserve.tiles[size_t(level) + 1] : 0);
        if (nodeCount >= kNull)
            return Error{fmt::format("octree: {} nodes exceed the node pool's 32-bit index", nodeCount)};
        if (options.maxBytes && nodeCount * kNodeRecordBytes > options.maxBytes)
            return limitError("node pool", nodeCount * kNodeRecordBytes, options.maxBytes);
        // Initialise the new tiles: empty nodes whose keys extend their parent's.
        o.nodes.resize(nodeCount);
        o.nodeKey.resize(nodeCount, kNull);
        holdsData.resize(nodeCount, 0);
        tbb::parallel_for(tbb::blocked_range<uint32_t>(begin, end, 1024),
                          [&](const tbb::blocked_range<uint32_t>& r) {
                              for (uint32_t n = r.begin(); n < r.end(); ++n) {
                                  const uint32_t t = o.nodes[n].children;
                                  if (t == kNull) continue;
                                  for (uint32_t c = 0; c < 8; ++c) o.nodeKey[t + c] = (o.nodeKey[n] << 3) | c;
                              }
                          });
        if (dynamic) o.dynamic.levelStaticEnd[size_t(level) + 1] = uint32_t(staticEnd);
        o.levelStart.push_back(uint32_t(nodeCount));
    }

    // Bricks: one per node that holds data, numbered in node order (so by level, root first),
    // each reserve after the static bricks it extends.
    o.levelBrickStart.assign(size_t(o.levels()) + 1, 0);
    uint64_t bricks = 0;
    for (int level = 0; level <= o.leafLevel; ++level) {
        if (level == o.leafLevel && dynamic) {
            o.dynamic.innerBrickEnd = uint32_t(bricks);
            bricks += reserve.innerBricks;
        }
        o.levelBrickStart[size_t(level)] = uint32_t(bricks);
        for (uint32_t n = o.levelStart[size_t(level)]; n < o.levelStaticEnd(level); ++n)
            if (holdsData[n]) o.nodes[n].brick = uint32_t(bricks++);
    }
    o.levelBrickStart[size_t(o.levels())] = uint32_t(bricks);
    if (dynamic) {
        o.dynamic.leafBrickEnd = uint32_t(bricks);
        bricks += reserve.leafBricks;
    }
    if (bricks >= kNull)
        return Error{fmt::format("octree: {} bricks exceed the brick pool's 32-bit index", bricks)};
    const uint32_t innerBricks = o.levelBrickStart[size_t(o.leafLevel)];
    // The colour's bytes per brick, and per inner brick its directions'.
    const uint64_t colorBytes = options.color ? kBrickColorBytes : 0;
    const uint64_t total =
            uint64_t(o.nodes.size()) * kNodeRecordBytes + uint64_t(bricks) * (kBrickBytes + colorBytes) +
            (options.anisotropic ? uint64_t(innerBricks) * (kDirectionalBrickBytes + svo::kFaces * colorBytes)
                                 : 0);
    if (options.maxBytes && total > options.maxBytes)
        return limitError("node and brick pools", total, options.maxBytes);
    o.bricks.resize(uint32_t(bricks), options.color);
    if (options.anisotropic) o.directional.resize(innerBricks, options.color);
    return o;
}

namespace {

// A leaf tile's 4×4×4 cells and their one-cell shell, 6×6×6 (forEachLeafBlock), x fastest.
using TileCells = std::array<uint32_t, 216>;

// The cells of a leaf tile and its one-cell shell, from its parent's neighbourhood, row by row:
// a row's 4 cells of one tile are 16 contiguous bytes of leafCellAt (a cell per entry of a
// 216-entry table, each through its own tile, would be a large part of the radiance write). Not
// inlined: inlined, it makes the leaf passes' own loops spill to the stack.
[[gnu::noinline]] void gatherTile(const Octree& o, const uint32_t* cellAt, uint32_t leafStart,
                                  const std::array<uint32_t, 27>& hood, TileCells& tile) {
    const uint32_t* at[27];
    for (int k = 0; k < 27; ++k) {
        const uint32_t p = hood[size_t(k)];
        const uint32_t first = p == kNull ? kNull : o.nodes[p].children;
        at[k] = first == kNull ? nullptr : cellAt + size_t(first - leafStart) * 8;
    }
    // Tile cell q ∈ [−1, 4] per axis (at q + 1): the neighbour tile floor(q / 4) + 1 ∈ {0, 1, 2}
    // and the cell q mod 4 within it.
    const auto split = [](int q, int& k, int& m) {
        k = q < 0 ? 0 : q < 4 ? 1 : 2;
        m = q < 0 ? 3 : q < 4 ? q : 0;
    };
    constexpr uint32_t kNulls[4] = {kNull, kNull, kNull, kNull};
    for (int qz = -1; qz <= 4; ++qz)
        for (int qy = -1; qy <= 4; ++qy) {
            int kz, mz, ky, my;
            split(qz, kz, mz);
            split(qy, ky, my);
            const int k = 3 * ky + 9 * kz, m = 4 * my + 16 * mz;
            uint32_t* row = &tile[size_t((qy + 1) * 6 + (qz + 1) * 36)];
            row[0] = at[k] ? at[k][m + 3] : kNull;
            std::memcpy(row + 1, at[k + 1] ? at[k + 1] + m : kNulls, sizeof(kNulls));
            row[5] = at[k + 2] ? at[k + 2][m] : kNull;
        }
}

// Whether fn takes a leaf's tile (fn(node, brick, parent, c, tile)) instead of its block.
template <typename Fn>
constexpr bool kTakesTile =
        std::is_invocable_v<Fn&, uint32_t, uint32_t, uint32_t, uint32_t, const TileCells&>;

// Calls fn(node, brick, block) for every leaf with a brick, where block holds the indices (into
// voxels.cells, or kNull) of the 4×4×4 cells around the leaf: its own 2×2×2 and a one-cell shell
// taken from the 26 neighbouring leaves; or, where fn takes them instead (kTakesTile),
// fn(node, brick, parent, c, tile): the parent's index within its level (kNull for the root leaf
// at R = 2), the leaf's child index c in its tile and the tile's cells (the leaves of one parent
// come one after another, on one thread, with the same tile).
// Multi-threaded over the leaves' parents: a tile's 8 leaves share a 6×6×6 block of cells, found
// through the parent's neighbourhood (the leaf level's own, 87 MB at R = 512 on Crytek Sponza, is
// not derived: Octree::neighborhoods). `skipParent(i)` (i: the parent's index within its level)
// leaves out a parent's leaves before their cells are gathered (not at R = 2, whose only leaf is
// the root).
template <typename Fn, typename SkipParent>
void forEachLeafBlock(const Octree& o, const Voxelization& voxels, Fn&& fn, SkipParent&& skipParent) {
    const int leaf = o.leafLevel;
    const DerivedStructure& derived = o.leafCells(voxels);
    const PoolArray<uint32_t>& cellAt = derived.leafCellAt;
    const uint32_t start = o.levelStart[size_t(leaf)];
    if (leaf == 0) {  // R = 2: the root is the only leaf
        const svo::Node& root = o.nodes[start];
        if (root.brick == kNull) return;
        std::array<uint32_t, 64> block;
        TileCells tile;
        tile.fill(kNull);
        for (int i = 0; i < 64; ++i) {
            const int b[3] = {i & 3, (i >> 2) & 3, i >> 4};
            const bool inside = b[0] >= 1 && b[0] <= 2 && b[1] >= 1 && b[1] <= 2 && b[2] >= 1 && b[2] <= 2;
            block[size_t(i)] =
                    inside ? cellAt[leafCellIndex(0, svo::childIndex(uint32_t(b[0] - 1), uint32_t(b[1] - 1),
                                                                     uint32_t(b[2] - 1)))]
                           : kNull;
            // The root's block cell b is tile cell q = b − 1 (its child index 0), at q + 1.
            tile[size_t(b[0] + 6 * b[1] + 36 * b[2])] = block[size_t(i)];
        }
        if constexpr (kTakesTile<Fn>) {
            fn(start, root.brick, kNull, 0u, tile);
        } else {
            fn(start, root.brick, block);
        }
        return;
    }
    const int parentLevel = leaf - 1;
    const LevelNeighborhood& hood = o.neighborhoods()[size_t(parentLevel)];
    const uint32_t parentStart = o.levelStart[size_t(parentLevel)];
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, o.levelNodeCount(parentLevel), 32),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                          TileCells tile;
                          std::array<uint32_t, 64> block;
                          for (uint32_t pi = r.begin(); pi < r.end(); ++pi) {
                              const uint32_t children = o.nodes[parentStart + pi].children;
                              if (children == kNull || skipParent(pi)) continue;
                              gatherTile(o, cellAt.data(), start, hood[pi], tile);
                              for (uint32_t c = 0; c < 8; ++c) {
                                  const uint32_t node = children + c;
                                  const uint32_t brick = o.nodes[node].brick;
                                  if (brick == kNull) continue;
                                  if constexpr (kTakesTile<Fn>) {
                                      fn(node, brick, pi, c, tile);
                                  } else {
                                      // The leaf's block cell b is tile cell q = 2·(its bit) − 1 + b, at q
                                      // + 1.
                                      const uint32_t cx = 2 * (c & 1), cy = (c & 2), cz = (c >> 1) & 2;
                                      for (uint32_t bz = 0; bz < 4; ++bz)
                                          for (uint32_t by = 0; by < 4; ++by)
                                              for (uint32_t bx = 0; bx < 4; ++bx)
                                                  block[bx + 4 * by + 16 * bz] =
                                                          tile[(cx + bx) + 6 * (cy + by) + 36 * (cz + bz)];
                                      fn(node, brick, block);
                                  }
                              }
                          }
                      });
}

template <typename Fn>
void forEachLeafBlock(const Octree& o, const Voxelization& voxels, Fn&& fn) {
    forEachLeafBlock(o, voxels, fn, [](uint32_t) { return false; });
}

// The same for the listed leaves only (nodes of the leaf level; those without a brick are
// skipped), each block's cells found by their Morton codes: the same indices as forEachLeafBlock.
template <typename Fn>
void forListedLeafBlocks(const Octree& o, const Voxelization& voxels, const std::vector<uint32_t>& leaves,
                         Fn&& fn) {
    const int n = voxels.grid.resolution;
    tbb::parallel_for(
            tbb::blocked_range<size_t>(0, leaves.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
                std::array<uint32_t, 64> block;
                for (size_t i = r.begin(); i < r.end(); ++i) {
                    const uint32_t node = leaves[i];
                    const uint32_t brick = o.nodes[node].brick;
                    if (brick == kNull) continue;
                    const ivec3 base = 2 * mortonDecode(o.nodeKey[node]) - 1;
                    for (int k = 0; k < 64; ++k) {
                        const ivec3 c = base + ivec3(k & 3, (k >> 2) & 3, k >> 4);
                        block[size_t(k)] = kNull;
                        if (c.x < 0 || c.y < 0 || c.z < 0 || c.x >= n || c.y >= n || c.z >= n) continue;
                        const uint32_t m = mortonEncode(uint32_t(c.x), uint32_t(c.y), uint32_t(c.z));
                        const auto it = std::lower_bound(
                                voxels.cells.begin(), voxels.cells.end(), m,
                                [](const VoxelCell& cell, uint32_t key) { return cell.morton < key; });
                        if (it != voxels.cells.end() && it->morton == m)
                            block[size_t(k)] = uint32_t(it - voxels.cells.begin());
                    }
                    fn(node, brick, block);
                }
            });
}

// The 8 cells around corner (sx, sy, sz) of the leaf are block cells (s + {0,1})³, summed in this
// fixed order so that every brick sharing the corner gets the same bits. Each comes with its
// trilinear weight at the corner for its centroid (voxelize.h): the corner is at cell-local
// 1 − c on each axis, so the weight is Π (c = 0 ? centroid : 1 − centroid); 1/8 for a centroid at
// the cell's centre.
// `centroid(c)`: cell c's centroid (from DerivedStructure::cellCentroid where it is derived: 12
// bytes a cell instead of a 60-byte VoxelCell's cache line).
template <typename Centroid, typename Fn>
void forCornerCells(const Centroid& centroid, const std::array<uint32_t, 64>& block, uint32_t sx, uint32_t sy,
                    uint32_t sz, Fn&& fn) {
    for (uint32_t cz = 0; cz < 2; ++cz)
        for (uint32_t cy = 0; cy < 2; ++cy)
            for (uint32_t cx = 0; cx < 2; ++cx) {
                const uint32_t c = block[(sx + cx) + 4 * (sy + cy) + 16 * (sz + cz)];
                if (c == kNull) continue;
                const vec3 g = centroid(c);
                fn(c, (cx ? 1.0f - g.x : g.x) * (cy ? 1.0f - g.y : g.y) * (cz ? 1.0f - g.z : g.z));
            }
}

}  // namespace

namespace {

// Eight floats as one AVX register (GCC vector extensions), for the leaf radiance sums: a row of
// a tile's samples in its lanes.
typedef float Float8 __attribute__((vector_size(32)));

// Without emitters (Octree::emissive) the emission stays the pool's zero, and the light pool's
// pages untouched until injection writes the radiance: their first touch is a large part of a build.
// kColor: the pool keeps the colour (OctreeOptions::color).
template <bool kColor, typename Centroid>
void writeLeafGeometry(BrickPool& b, const Voxelization& voxels, const Centroid& centroid, bool emissive,
                       uint32_t brick, const std::array<uint32_t, 64>& block) {
    for (uint32_t sz = 0; sz < 3; ++sz)
        for (uint32_t sy = 0; sy < 3; ++sy)
            for (uint32_t sx = 0; sx < 3; ++sx) {
                float a = 0.0f;
                vec3 col(0.0f), nrm(0.0f), em(0.0f);
                forCornerCells(centroid, block, sx, sy, sz, [&](uint32_t c, float w) {
                    const VoxelCell& cell = voxels.cells[c];
                    a += w * cell.opacity;
                    if (kColor) col += w * cell.color;
                    nrm += w * cell.normal;
                    em += w * cell.emission;
                });
                const size_t s = svo::brickSampleIndex(brick, svo::brickSampleOffset(sx, sy, sz));
                b.surface[s].opacity = a;
                b.surface[s].normal = nrm;
                if (kColor) b.color[s] = col;
                if (emissive) b.light[s].emission = em;
            }
}

// The leaf's geometry with the octree's attributes: the colour where the pool keeps it.
template <typename Centroid>
void writeLeafGeometry(Octree& o, const Voxelization& voxels, const Centroid& centroid, uint32_t brick,
                       const std::array<uint32_t, 64>& block) {
    if (o.bricks.hasColor())
        writeLeafGeometry<true>(o.bricks, voxels, centroid, o.emissive, brick, block);
    else
        writeLeafGeometry<false>(o.bricks, voxels, centroid, o.emissive, brick, block);
}

}  // namespace

namespace {
bool anyEmission(const Voxelization& voxels) {
    return std::any_of(voxels.cells.begin(), voxels.cells.end(),
                       [](const VoxelCell& c) { return maxComponent(c.emission) > 0.0f; });
}
}  // namespace

void writeLeafBricks(Octree& o, const Voxelization& voxels) {
    o.emissive = anyEmission(voxels);
    const vec3* centroids = o.leafCells(voxels).cellCentroid.data();
    const auto centroid = [centroids](uint32_t c) { return centroids[c]; };
    forEachLeafBlock(o, voxels, [&](uint32_t, uint32_t brick, const std::array<uint32_t, 64>& block) {
        writeLeafGeometry(o, voxels, centroid, brick, block);
    });
}

void writeLeafBricks(Octree& o, const Voxelization& voxels, const std::vector<uint32_t>& leaves) {
    o.emissive = o.emissive || anyEmission(voxels);
    const auto centroid = [&voxels](uint32_t c) { return voxels.cells[c].centroid; };
    forListedLeafBlocks(o, voxels, leaves,
                        [&](uint32_t, uint32_t brick, const std::array<uint32_t, 64>& block) {
                            writeLeafGeometry(o, voxels, centroid, brick, block);
                        });
}

namespace {

// A leaf tile's 6×6×6 cells (TileCells) as dense rows, for its samples' sums in 8 lanes (one row
// of 5 samples at once): per component of the light (radiance, light direction) and of the
// centroid, cell (x, y, z) at x + 8y + 48z. The light is zero where there is no lit cell; a
// centroid there is an earlier tile's (in [0, 1]³, or the initial zeros), a finite weight of that
// zero light. The lanes past a row's 6 cells are zero, and 8 floats at the end take the last
// row's wide loads. With the cells' states
// as bits (cell x + 6y + 36z), so that a leaf's 4×4×4 block is tested with a mask of them.
constexpr int kDenseRow = 8, kDensePlane = 6 * kDenseRow, kDenseCells = 6 * kDensePlane + kDenseRow;
struct DenseTile {
    alignas(32) float light[6][kDenseCells] = {};
    alignas(32) float centroid[3][kDenseCells] = {};
    uint64_t lit[4], differs[4];  // the cells' states (writeLeafRadiance's kLit, kDiffers)
    bool rowLit[36];              // per row of cells (y + 6z), whether it holds a lit cell
};

bool anyOf(const uint64_t a[4], const uint64_t b[4]) {
    return ((a[0] & b[0]) | (a[1] & b[1]) | (a[2] & b[2]) | (a[3] & b[3])) != 0;
}

// Per child c of a tile, its leaf's 4×4×4 block of tile cells (forEachLeafBlock) as bits.
const std::array<std::array<uint64_t, 4>, 8>& leafBlockMasks() {
    static const std::array<std::array<uint64_t, 4>, 8> masks = [] {
        std::array<std::array<uint64_t, 4>, 8> m{};
        for (uint32_t c = 0; c < 8; ++c) {
            const uint32_t ox = 2 * (c & 1), oy = c & 2, oz = (c >> 1) & 2;
            for (uint32_t bz = 0; bz < 4; ++bz)
                for (uint32_t by = 0; by < 4; ++by)
                    for (uint32_t bx = 0; bx < 4; ++bx) {
                        const uint32_t i = (ox + bx) + 6 * (oy + by) + 36 * (oz + bz);
                        m[c][i / 64] |= uint64_t(1) << (i % 64);
                    }
        }
        return m;
    }();
    return masks;
}

// The tile's cells' states (and their rows'): `lit` and `differs` are writeLeafRadiance's bits
// (differs 0: no previous light, none differ).
void tileStates(const TileCells& cells, const uint8_t* cellState, uint8_t lit, uint8_t differs,
                DenseTile& d) {
    for (int w = 0; w < 4; ++w) d.lit[w] = d.differs[w] = 0;
    for (int row = 0; row < 36; ++row) {
        uint8_t any = 0;
        for (int x = 0; x < 6; ++x) {
            const int i = x + 6 * row;
            const uint32_t c = cells[size_t(i)];
            const uint8_t state = c == kNull ? 0 : cellState[c];
            d.lit[i / 64] |= uint64_t((state & lit) != 0) << (i % 64);
            if (differs) d.differs[i / 64] |= uint64_t((state & differs) != 0) << (i % 64);
            any |= state;
        }
        d.rowLit[row] = (any & lit) != 0;
    }
}

// The lit cells' light and centroids into the dense rows (tileStates first).
void fillDenseTile(const TileCells& cells, const std::vector<CellLight>& light, const vec3* centroids,
                   DenseTile& d) {
    for (auto& component : d.light) std::fill(std::begin(component), std::end(component), 0.0f);
    for (int w = 0; w < 4; ++w)
        for (uint64_t bits = d.lit[w]; bits != 0; bits &= bits - 1) {
            const int i = 64 * w + std::countr_zero(bits);
            const int at = i % 6 + kDenseRow * (i / 6 % 6) + kDensePlane * (i / 36);
            const CellLight& l = light[cells[size_t(i)]];
            const vec3 g = centroids[cells[size_t(i)]];
            for (int k = 0; k < 3; ++k) {
                d.light[k][at] = l.radiance[k];
                d.light[3 + k][at] = l.lightDir[k];
                d.centroid[k][at] = g[k];
            }
        }
}

// Eight floats from p (through a reference: a vector returned by value changes the ABI between
// builds with and without AVX, which GCC warns of).
void load8(const float* p, Float8& v) {
    std::memcpy(&v, p, sizeof(v));
}

// The tile's 5×5×5 samples (k = x + 5y + 25z): the 8 cells around each (forCornerCells: the same
// weights, products and sums in the same order; a dark or missing cell adds zeros, and a row of
// them is left out, which keeps the sums), a row of 5 samples in the lanes of one vector, narrowed
// to halves as the bricks store them.
void sumDenseTile(const DenseTile& d, Half3 radiance[125], Half3 lightDir[125]) {
    const Float8 one = {1, 1, 1, 1, 1, 1, 1, 1};
    for (int z = 0; z < 5; ++z)
        for (int y = 0; y < 5; ++y) {
            Float8 sum[6] = {};
            for (int cz = 0; cz < 2; ++cz)
                for (int cy = 0; cy < 2; ++cy) {
                    if (!d.rowLit[(y + cy) + 6 * (z + cz)]) continue;
                    for (int cx = 0; cx < 2; ++cx) {
                        const int at = cx + kDenseRow * (y + cy) + kDensePlane * (z + cz);
                        Float8 gx, gy, gz, l;
                        load8(d.centroid[0] + at, gx);
                        load8(d.centroid[1] + at, gy);
                        load8(d.centroid[2] + at, gz);
                        const Float8 w = (cx ? one - gx : gx) * (cy ? one - gy : gy) * (cz ? one - gz : gz);
                        for (int k = 0; k < 6; ++k) {
                            load8(d.light[k] + at, l);
                            sum[k] += w * l;
                        }
                    }
                }
            Half h[6][8];
            for (int k = 0; k < 6; ++k) {
                float f[8];
                std::memcpy(f, &sum[k], sizeof(f));
                narrow8(f, h[k]);
            }
            for (int x = 0; x < 5; ++x) {
                const int s = x + 5 * y + 25 * z;
                for (int k = 0; k < 3; ++k) radiance[s].c[k] = h[k][x], lightDir[s].c[k] = h[3 + k][x];
            }
        }
}

}  // namespace

void writeLeafRadiance(Octree& o, const Voxelization& voxels, const std::vector<CellLight>& light,
                       const std::vector<CellLight>* previous, std::vector<uint8_t>* changed,
                       const std::vector<uint8_t>* litCells) {
    VCT_CHECK_EQ(light.size(), voxels.cells.size());
    if (previous) VCT_CHECK_EQ(previous->size(), light.size());
    if (changed) VCT_CHECK_EQ(changed->size(), o.nodes.size());
    BrickPool& b = o.bricks;
    const DerivedStructure& derived = o.leafCells(voxels);
    const vec3* centroids = derived.cellCentroid.data();
    // Per cell, whether it has light (kLit) and whether that differs from `previous` (kDiffers),
    // as bytes: the leaves' tests of their 64 cells would otherwise read the light itself, 24 (and
    // 48) times the bytes, whose cache misses would be a large part of the write.
    // Without `previous` the states are `litCells` where given (1 = kLit): the pass over every
    // cell's light is then not made (51 MB at R = 512 on Crytek Sponza).
    constexpr uint8_t kLit = 1, kDiffers = 2;
    if (litCells) VCT_CHECK_EQ(litCells->size(), light.size());
    const bool given = litCells && !previous;
    PoolArray<uint8_t> ownStates(given ? 0 : light.size());
    if (!given)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, light.size(), 4096),
                          [&](const tbb::blocked_range<size_t>& r) {
                              for (size_t c = r.begin(); c < r.end(); ++c) {
                                  const CellLight& l = light[c];
                                  const bool lit = l.radiance != vec3(0.0f) || l.lightDir != vec3(0.0f);
                                  const bool differs = previous && (l.radiance != (*previous)[c].radiance ||
                                                                    l.lightDir != (*previous)[c].lightDir);
                                  ownStates[c] = uint8_t((lit ? kLit : 0) | (differs ? kDiffers : 0));
                              }
                          });
    const uint8_t* cellState = given ? litCells->data() : ownStates.data();
    // A tile of leaves whose cells and shell are dark and whose bricks hold zeros keeps them, and
    // is left out before its cells are gathered (that gather, for every parent, would be a large
    // part of the write; the sun lights 30 % of the tiles of Sponza at R = 512); so is one
    // whose cells and shell hold the last light, no leaf flagged (a sun moving over a static sky:
    // every cell is lit, and the tiles whose light holds are the most). Per parent, its own 4×4×4
    // cells' states ORed: its 8 leaves' cells are their runs (leafCellRun). A tile's
    // cells are within its parent's 27-neighbourhood's.
    const int leaf = o.leafLevel;
    const uint32_t leafStart = o.levelStart[size_t(leaf)];
    const uint32_t parentStart = leaf > 0 ? o.levelStart[size_t(leaf - 1)] : 0;
    const uint32_t parents = leaf > 0 ? o.levelNodeCount(leaf - 1) : 0;
    PoolArray<uint8_t> ownState(parents);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, parents, 1024),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                          for (uint32_t pi = r.begin(); pi < r.end(); ++pi) {
                              const uint32_t children = o.nodes[parentStart + pi].children;
                              if (children == kNull) {
                                  ownState[pi] = 0;
                                  continue;
                              }
                              // The tile's cells (its leaves' runs follow each other: the span of their
                              // cells), eight states at a time.
                              size_t c = SIZE_MAX, end = 0;
                              for (uint32_t k = 0; k < 8; ++k) {
                                  const uint64_t run = derived.leafCellRun[children - leafStart + k];
                                  if ((run & 15u) == 0) continue;
                                  c = std::min(c, size_t(run >> 4));
                                  end = std::max(end, size_t(run >> 4) + size_t(run & 15u));
                              }
                              uint64_t any = 0;
                              for (; c < end && end - c >= 8; c += 8) {
                                  uint64_t eight;
                                  std::memcpy(&eight, cellState + c, sizeof(eight));
                                  any |= eight;
                              }
                              for (; c < end; ++c) any |= cellState[c];
                              any |= any >> 32;
                              any |= any >> 16;
                              any |= any >> 8;
                              ownState[pi] = uint8_t(any);
                          }
                      });
    const LevelNeighborhood* hood = leaf > 0 ? &o.neighborhoods()[size_t(leaf - 1)] : nullptr;
    const auto skipParent = [&](uint32_t pi) {
        const uint32_t children = o.nodes[parentStart + pi].children;
        bool litBrick = false;
        for (uint32_t c = 0; c < 8; ++c) {
            if (changed && (*changed)[children + c]) return false;
            const uint32_t brick = o.nodes[children + c].brick;
            litBrick = litBrick || (brick != kNull && b.lit[brick]);
        }
        if (litBrick && !previous) return false;
        // Written unless dark and holding zeros, or holding the last light: the neighbourhood's
        // states until that is decided (most of a lit tile's are lit).
        uint8_t around = 0;
        const auto written = [&] {
            return (litBrick || (around & kLit)) && (!previous || (around & kDiffers));
        };
        for (const uint32_t p : (*hood)[pi]) {
            if (p != kNull) around |= ownState[p - parentStart];
            if (written()) return false;
        }
        return true;
    };
    // A tile's 5×5×5 distinct samples, summed once for the leaves that share them (a face
    // sample is a corner of two leaves' bricks, an edge one of four), per thread for the parent
    // whose leaves it writes (forEachLeafBlock gives a parent's leaves to one thread, in a row).
    struct TileSamples {
        uint64_t call = 0;
        uint32_t parent = kNull;
        bool summed = false;
        DenseTile dense;
        Half3 radiance[125], lightDir[125];  // as the bricks store them
    };
    static std::atomic<uint64_t> calls{0};
    const uint64_t call = ++calls;
    const auto& blockMasks = leafBlockMasks();
    const auto writeLeaf = [&](uint32_t node, uint32_t brick, uint32_t parent, uint32_t child,
                               const TileCells& cells) {
        static thread_local TileSamples tile;
        if (tile.call != call || tile.parent != parent) {
            tile.call = call;
            tile.parent = parent;
            tile.summed = false;
            tileStates(cells, cellState, kLit, previous ? kDiffers : 0, tile.dense);
        }
        // A leaf whose cells are all dark gets zeros, and keeps them where it holds them already
        // (then nothing changed, whatever the last light: a brick holding zeros had dark cells).
        const bool dark = !anyOf(tile.dense.lit, blockMasks[child].data());
        if (dark && !b.lit[brick]) return;
        if (previous && !(changed && (*changed)[node]) &&
            !anyOf(tile.dense.differs, blockMasks[child].data()))
            return;
        if (changed) (*changed)[node] = 1;
        b.lit[brick] = !dark;
        if (!tile.summed) {
            // The tile's bricks' lines requested for the stores below while its samples are summed
            // (requested just before each leaf's stores, they came too late to help).
            for (uint32_t c = 0; c < 8; ++c) {
                const uint32_t lb = o.nodes[node - child + c].brick;
                if (lb == kNull) continue;
                const char* lp = reinterpret_cast<const char*>(&b.light[svo::brickSampleIndex(lb, 0)]);
                const char* sp = reinterpret_cast<const char*>(&b.surface[svo::brickSampleIndex(lb, 0)]);
                for (int i = 0; i < 27 * 16; i += 64)
                    __builtin_prefetch(lp + i, 1), __builtin_prefetch(sp + i, 1);
                __builtin_prefetch(lp + 27 * 16 - 1, 1), __builtin_prefetch(sp + 27 * 16 - 1, 1);
            }
            fillDenseTile(cells, light, centroids, tile.dense);
            sumDenseTile(tile.dense, tile.radiance, tile.lightDir);
            tile.summed = true;
        }
        // The leaf's sample s is tile sample s + 2·(its bit) per axis.
        const uint32_t ox = 2 * (child & 1), oy = child & 2, oz = (child >> 1) & 2;
        for (uint32_t sz = 0; sz < 3; ++sz)
            for (uint32_t sy = 0; sy < 3; ++sy)
                for (uint32_t sx = 0; sx < 3; ++sx) {
                    const uint32_t k = (ox + sx) + 5 * (oy + sy) + 25 * (oz + sz);
                    const size_t s = svo::brickSampleIndex(brick, svo::brickSampleOffset(sx, sy, sz));
                    b.light[s].radiance = tile.radiance[k];
                    b.surface[s].lightDir = tile.lightDir[k];
                }
    };
    forEachLeafBlock(o, voxels, writeLeaf, skipParent);
}

Result<Octree> buildSceneOctree(const Scene& scene, int resolution, const OctreeOptions& options,
                                OctreeTimings* timings) {
    using Clock = std::chrono::steady_clock;
    auto ms = [](Clock::time_point a, Clock::time_point b) {
        return std::chrono::duration<double, std::milli>(b - a).count();
    };
    Result<VoxelGrid> grid = makeVoxelGrid(scene, resolution);
    if (!grid) return grid.error();
    const auto t0 = Clock::now();
    Result<Voxelization> voxelized = voxelize(scene, *grid, options.maxBytes);
    if (!voxelized) return voxelized.error();
    const Voxelization& voxels = *voxelized;
    const auto t1 = Clock::now();
    Result<Octree> o = buildOctreeStructure(voxels, options);
    if (!o) return o;
    writeLeafBricks(*o, voxels);
    const auto t2 = Clock::now();
    filterOctree(*o, FilterAttributes::Geometry);
    const auto t3 = Clock::now();
    if (timings) *timings = OctreeTimings{ms(t0, t1), ms(t1, t2), ms(t2, t3)};
    return o;
}

Result<Octree> buildOctree(const Voxelization& voxels, const OctreeOptions& options) {
    Result<Octree> o = buildOctreeStructure(voxels, options);
    if (!o) return o;
    writeLeafBricks(*o, voxels);
    filterOctree(*o, FilterAttributes::Geometry);
    return o;
}

}  // namespace vct
