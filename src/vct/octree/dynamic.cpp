// The per-frame update of the octree's dynamic part (octree/dynamic.h; paper §4.3).
#include "vct/octree/dynamic.h"

#include <algorithm>
#include <iterator>

#include <fmt/format.h>

#include "vct/core/check.h"
#include "vct/filter/mipmap.h"

namespace vct {

using svo::kNull;

namespace {

// The keys at `level` of the nodes holding the cells (sorted, unique).
std::vector<uint32_t> levelKeys(const std::vector<uint32_t>& mortons, int shift) {
    std::vector<uint32_t> keys;
    for (const uint32_t m : mortons) {
        const uint32_t k = m >> shift;
        if (keys.empty() || keys.back() != k) keys.push_back(k);
    }
    return keys;
}

std::vector<uint32_t> mortonsOf(const Voxelization& v) {
    std::vector<uint32_t> m(v.cells.size());
    for (size_t i = 0; i < m.size(); ++i) m[i] = v.cells[i].morton;
    return m;
}

Error reserveError(const char* what, int level, uint64_t capacity) {
    return Error{fmt::format("octree: the dynamic reserve of {} (level {}, room for {}) is full", what, level,
                             capacity)};
}

// Gives back what the last update took: its dynamic nodes become free null slots, the static
// nodes it borrowed empty again (flagged, with their parents' filtering to redo).
void giveBack(Octree& o, std::vector<uint8_t>& changed) {
    DynamicPart& d = o.dynamic;
    for (const uint32_t n : d.borrowed) {
        o.nodes[n] = svo::Node{};
        changed[n] = 1;
    }
    d.borrowed.clear();
    for (int level = 0; level <= o.leafLevel; ++level) {
        const uint32_t begin = d.levelStaticEnd[size_t(level)];
        for (uint32_t n = begin; n < begin + d.levelDynamic[size_t(level)]; ++n) {
            o.nodes[n] = svo::Node{};
            o.nodeKey[n] = kNull;
        }
        d.levelDynamic[size_t(level)] = 0;
    }
    d.innerDynamic = d.leafDynamic = 0;
}

// Inserts the nodes holding the dynamic data (dataNodeKeys) top-down: each gets a child tile
// (inner levels) and a brick where it has none, in key order.
Result<DynamicUpdateStats> insert(Octree& o, const std::vector<std::vector<uint32_t>>& dataKeys) {
    DynamicPart& d = o.dynamic;
    DynamicUpdateStats stats;
    if (dataKeys[size_t(o.leafLevel)].empty()) return stats;
    std::vector<uint32_t> nodes = {0};  // the nodes of this level holding data, in key order
    for (int level = 0; level <= o.leafLevel; ++level) {
        const uint32_t staticEnd = d.levelStaticEnd[size_t(level)];
        const std::vector<uint32_t>& keys = dataKeys[size_t(level)];
        VCT_CHECK_EQ(keys.size(), nodes.size());
        const bool leaf = level == o.leafLevel;
        std::vector<uint32_t> next;
        for (size_t i = 0; i < nodes.size(); ++i) {
            const uint32_t n = nodes[i];
            svo::Node& node = o.nodes[n];
            const bool borrowing =
                    n < staticEnd && (node.brick == kNull || (!leaf && node.children == kNull));
            if (borrowing) d.borrowed.push_back(n);
            if (node.brick == kNull) {
                if (!leaf) {
                    const uint32_t room = o.levelBrickStart[size_t(o.leafLevel)] - d.innerBrickEnd;
                    if (d.innerDynamic == room) return reserveError("inner bricks", level, room);
                    node.brick = d.innerBrickEnd + d.innerDynamic++;
                } else {
                    const uint32_t room = o.bricks.count - d.leafBrickEnd;
                    if (d.leafDynamic == room) return reserveError("leaf bricks", level, room);
                    node.brick = d.leafBrickEnd + d.leafDynamic++;
                }
                ++stats.dynamicBricks;
            }
            if (leaf) continue;
            if (node.children == kNull) {
                const uint32_t childStart = d.levelStaticEnd[size_t(level) + 1];
                const uint32_t room = o.levelStart[size_t(level) + 2] - childStart;
                uint32_t& used = d.levelDynamic[size_t(level) + 1];
                if (used == room) return reserveError("node tiles", level + 1, room / svo::kTileNodes);
                node.children = childStart + used;
                for (uint32_t c = 0; c < uint32_t(svo::kTileNodes); ++c)
                    o.nodeKey[node.children + c] = (keys[i] << 3) | c;
                used += svo::kTileNodes;
                stats.dynamicNodes += svo::kTileNodes;
            }
        }
        if (leaf) break;
        // The children holding data, in key order: the next level's keys under each node's.
        const std::vector<uint32_t>& childKeys = dataKeys[size_t(level) + 1];
        size_t parent = 0;
        for (const uint32_t k : childKeys) {
            while (keys[parent] != (k >> 3)) ++parent;
            next.push_back(o.nodes[nodes[parent]].children + (k & 7u));
        }
        nodes = std::move(next);
    }
    stats.borrowed = uint32_t(d.borrowed.size());
    return stats;
}

// The leaves whose 4×4×4 block (their 2×2×2 cells and a one-cell shell) holds one of the cells.
std::vector<uint32_t> leavesAround(const Octree& o, const std::vector<uint32_t>& a,
                                   const std::vector<uint32_t>& b) {
    const int leaves = 1 << o.leafLevel;
    std::vector<uint32_t> keys;
    keys.reserve(8 * (a.size() + b.size()));
    for (const auto* list : {&a, &b})
        for (const uint32_t m : *list) {
            const ivec3 c = mortonDecode(m);
            // Cell c is in the block of leaf l when 2l − 1 ≤ c ≤ 2l + 2: l = ⌊(c − 1)/2⌋ or ⌊(c + 1)/2⌋.
            const ivec3 lo = ivec3(glm::floor(vec3(c - 1) * 0.5f)), hi = (c + 1) / 2;
            for (int z = lo.z; z <= hi.z; ++z)
                for (int y = lo.y; y <= hi.y; ++y)
                    for (int x = lo.x; x <= hi.x; ++x)
                        if (x >= 0 && y >= 0 && z >= 0 && x < leaves && y < leaves && z < leaves)
                            keys.push_back(mortonEncode(uint32_t(x), uint32_t(y), uint32_t(z)));
        }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    std::vector<uint32_t> nodes;
    nodes.reserve(keys.size());
    for (const uint32_t k : keys)
        if (const uint32_t n = o.findNodeByKey(o.leafLevel, k); n != kNull) nodes.push_back(n);
    return nodes;
}

// Flags the inner nodes whose filtering reads the cells: at each inner level, those within one
// node of a cell's node. A sample's tent reaches half a child node into the neighbours, whose
// own samples reach half of theirs, and so on down to the leaves' one-cell shell: less than one
// node in all. Found by position, so nodes that are gone (a dynamic subtree given back) count
// through their surviving neighbours.
void flagInnerAround(const Octree& o, const std::vector<uint32_t>& a, const std::vector<uint32_t>& b,
                     std::vector<uint8_t>& changed) {
    std::vector<uint32_t> cells;
    cells.reserve(a.size() + b.size());
    std::merge(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(cells));
    const int cellLevel = o.leafLevel + 1;
    for (int level = o.leafLevel - 1; level >= 0; --level) {
        const int n = 1 << level;
        std::vector<uint32_t> keys;
        for (const uint32_t k : levelKeys(cells, 3 * (cellLevel - level))) {
            const ivec3 c = mortonDecode(k);
            for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const ivec3 q = c + ivec3(dx, dy, dz);
                        if (q.x >= 0 && q.y >= 0 && q.z >= 0 && q.x < n && q.y < n && q.z < n)
                            keys.push_back(mortonEncode(uint32_t(q.x), uint32_t(q.y), uint32_t(q.z)));
                    }
        }
        std::sort(keys.begin(), keys.end());
        keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
        for (const uint32_t k : keys)
            if (const uint32_t node = o.findNodeByKey(level, k);
                node != kNull && o.nodes[node].brick != kNull)
                changed[node] = 1;
    }
}

}  // namespace

OctreeReserve dynamicReserve(const Voxelization& dynamicCells, int leafLevel, float growth, bool shell) {
    VCT_CHECK_GE(growth, 1.0f);
    const auto dataKeys = dataNodeKeys(mortonsOf(dynamicCells), dynamicCells.grid.resolution, shell);
    VCT_CHECK_EQ(dataKeys.size(), size_t(leafLevel) + 1);
    OctreeReserve r;
    r.tiles.assign(size_t(leafLevel) + 1, 0);
    auto grown = [&](size_t n) { return uint32_t(std::ceil(double(n) * double(growth))) + 1; };
    for (int level = 0; level <= leafLevel; ++level) {
        const size_t nodes = dataKeys[size_t(level)].size();
        if (level < leafLevel)
            r.innerBricks += grown(nodes);
        else
            r.leafBricks = grown(nodes);
        if (level + 1 <= leafLevel) r.tiles[size_t(level) + 1] = grown(nodes);
    }
    return r;
}

Result<DynamicUpdateStats> updateDynamicOctree(Octree& o, const Voxelization& merged,
                                               const Voxelization& dynamicCells,
                                               std::vector<uint8_t>& changed) {
    VCT_CHECK(!o.dynamic.levelStaticEnd.empty());  // built with a reserve
    VCT_CHECK_EQ(changed.size(), o.nodes.size());
    o.forgetDerived();
    VCT_CHECK_EQ(merged.grid.resolution, o.grid.resolution);
    const std::vector<uint32_t> previous = std::move(o.dynamic.cells);
    giveBack(o, changed);
    std::vector<uint32_t> now = mortonsOf(dynamicCells);
    Result<DynamicUpdateStats> stats = insert(o, dataNodeKeys(now, o.grid.resolution, o.shell));
    if (!stats) return stats;
    const std::vector<uint32_t> leaves = leavesAround(o, previous, now);
    writeLeafBricks(o, merged, leaves);
    for (const uint32_t n : leaves)
        if (o.nodes[n].brick != kNull) {
            changed[n] |= 1;
            ++stats->leavesRewritten;
        }
    flagInnerAround(o, previous, now, changed);
    o.dynamic.cells = std::move(now);
    return stats;
}

Result<Octree> buildDynamicOctree(const Voxelization& staticCells, const Voxelization& dynamicCells,
                                  const Voxelization& merged, const OctreeOptions& options) {
    VCT_CHECK(!options.reserve.tiles.empty());
    Result<Octree> o = buildOctreeStructure(staticCells, options);
    if (!o) return o;
    std::vector<uint8_t> changed(o->nodes.size(), 0);
    Result<DynamicUpdateStats> inserted = updateDynamicOctree(*o, merged, dynamicCells, changed);
    if (!inserted) return inserted.error();
    writeLeafBricks(*o, merged);
    filterOctree(*o, FilterAttributes::Geometry);  // no light yet
    return o;
}

}  // namespace vct
