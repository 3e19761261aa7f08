// The octree's structure (node pool, tiles, bricks, neighbour links), its leaf bricks against a
// dense reference, the bitwise equality of shared samples, and the memory limit.
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>

#include <gtest/gtest.h>

#include "octree/reference.h"
#include "vct/octree/octree.h"

namespace vct {
namespace {

using svo::kNull;
using test::nodeCoords;

struct Case {
    int resolution;
    uint64_t seed;
    float density;
};

// Sparse random sets (a few percent of the cells, and the region's 8 corner cells), fixed seeds;
// R = 16 and 32, plus the degenerate R = 2 (the root is the leaf), R = 4 and a sparser R = 64.
constexpr Case kCases[] = {{16, 1, 0.03f}, {16, 2, 0.10f}, {32, 3, 0.02f},  {32, 4, 0.005f},
                           {2, 8, 0.5f},   {4, 9, 0.2f},   {64, 10, 0.002f}};

std::string caseName(const Case& c) {
    return "R=" + std::to_string(c.resolution) + " seed=" + std::to_string(c.seed);
}

TEST(OctreeKeys, MortonLowBitsAreTheChildIndex) {
    // Exact: node keys extend their parent's by the child index c = x + 2y + 4z (layout.h), which
    // is the Morton code's low 3 bits (voxelize.h: bit 3i is x's bit i, 3i+1 y's, 3i+2 z's).
    for (uint32_t c = 0; c < 8; ++c)
        EXPECT_EQ(mortonEncode(c & 1, (c >> 1) & 1, c >> 2), svo::childIndex(c & 1, (c >> 1) & 1, c >> 2));
    EXPECT_EQ(mortonEncode(5, 3, 6) >> 3, mortonEncode(2, 1, 3));
    EXPECT_EQ(mortonEncode(5, 3, 6) & 7u, svo::childIndex(1, 1, 0));
    EXPECT_EQ(mortonDecode(mortonEncode(517, 3, 1000)), ivec3(517, 3, 1000));
}

TEST(OctreeStructure, MatchesTheCellSet) {
    for (const Case& tc : kCases)
        for (const bool shell : {false, true}) {
            SCOPED_TRACE(caseName(tc) + (shell ? " shell" : ""));
            const Voxelization v = test::makeVoxelization(
                    tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
            OctreeOptions options;
            options.shell = shell;
            options.color = true;
            Result<Octree> built = buildOctree(v, options);
            ASSERT_TRUE(built.ok());
            const Octree& o = *built;
            const int leaf = o.leafLevel;
            ASSERT_EQ(1 << (leaf + 1), tc.resolution);  // leaf level = log2 R − 1
            ASSERT_EQ(o.levelStart.size(), size_t(o.levels()) + 1);
            ASSERT_EQ(o.levelBrickStart.size(), size_t(o.levels()) + 1);
            EXPECT_EQ(o.levelStart[0], 0u);
            EXPECT_EQ(o.levelStart[1], 1u);
            EXPECT_EQ(o.levelStart.back(), o.nodes.size());
            EXPECT_EQ(o.nodeKey.size(), o.nodes.size());
            EXPECT_EQ(o.levelBrickStart[0], 0u);
            EXPECT_EQ(o.levelBrickStart.back(), o.bricks.count);

            for (int level = 0; level <= leaf; ++level) {
                SCOPED_TRACE("level " + std::to_string(level));
                // The nodes that must hold data: the ancestors (at this level) of the cells; with the
                // shell, of the leaves whose 4×4×4 block (own cells and a one-cell shell) holds a
                // cell: for cell c, the leaves l with 2l − 1 ≤ c ≤ 2l + 2 on each axis.
                std::set<uint32_t> expected;
                const int leaves = tc.resolution / 2;
                for (const VoxelCell& cell : v.cells) {
                    if (!shell) {
                        expected.insert(cell.morton >> (3 * (leaf + 1 - level)));
                        continue;
                    }
                    const ivec3 c = mortonDecode(cell.morton);
                    for (int z = 0; z < leaves; ++z)
                        for (int y = 0; y < leaves; ++y)
                            for (int x = 0; x < leaves; ++x) {
                                const ivec3 l(x, y, z);
                                if (glm::all(glm::lessThanEqual(2 * l - 1, c)) &&
                                    glm::all(glm::lessThanEqual(c, 2 * l + 2)))
                                    expected.insert(mortonEncode(uint32_t(x), uint32_t(y), uint32_t(z)) >>
                                                    (3 * (leaf - level)));
                            }
                }
                const uint32_t begin = o.levelStart[size_t(level)], end = o.levelStart[size_t(level) + 1];
                ASSERT_LE(begin, end);
                std::set<uint32_t> withBrick;
                uint32_t flagged = 0, nextBrick = o.levelBrickStart[size_t(level)];
                for (uint32_t n = begin; n < end; ++n) {
                    const uint32_t key = o.nodeKey[n];
                    EXPECT_LT(uint64_t(key), uint64_t(1) << (3 * level));
                    if (n > begin) {
                        EXPECT_LT(o.nodeKey[n - 1], key) << "keys of a level are sorted and unique";
                    }
                    const svo::Node& node = o.nodes[n];
                    if (node.brick != kNull) {
                        withBrick.insert(key);
                        EXPECT_EQ(node.brick, nextBrick++) << "bricks are numbered in node order";
                    }
                    if (level == leaf) {
                        EXPECT_EQ(node.children, kNull);
                        continue;
                    }
                    // A node gets a child tile exactly when it holds data.
                    EXPECT_EQ(node.children != kNull, node.brick != kNull);
                    if (node.children == kNull) continue;
                    ++flagged;
                    ASSERT_GE(node.children, o.levelStart[size_t(level) + 1]);
                    ASSERT_LE(node.children + 8, o.levelStart[size_t(level) + 2]);
                    for (uint32_t c = 0; c < 8; ++c) EXPECT_EQ(o.nodeKey[node.children + c], (key << 3) | c);
                }
                EXPECT_EQ(withBrick, expected);
                EXPECT_EQ(nextBrick, o.levelBrickStart[size_t(level) + 1]);
                if (level < leaf) {
                    EXPECT_EQ(o.levelNodeCount(level + 1), 8 * flagged);
                }
            }
            // Pools: one 27-sample brick per data node, directional values for the inner ones.
            const size_t samples = size_t(o.bricks.count) * svo::kBrickSamples;
            EXPECT_EQ(o.bricks.surface.size(), samples);
            EXPECT_EQ(o.bricks.light.size(), samples);
            EXPECT_EQ(o.bricks.color.size(), samples);
            EXPECT_EQ(o.directional.count, o.levelBrickStart[size_t(leaf)]);
            const size_t dirSamples = size_t(o.directional.count) * svo::kFaces * svo::kBrickSamples;
            EXPECT_EQ(o.directional.opacityRadiance.size(), dirSamples);
            for (const auto* a : {&o.directional.color, &o.directional.emission})
                EXPECT_EQ(a->size(), dirSamples);
            EXPECT_EQ(o.bricks.lit.size(), o.bricks.count);
            EXPECT_EQ(o.bricks.bytes(), samples * 38 + o.bricks.count);  // 16 + 16 + 6 (layout.h), lit
            EXPECT_EQ(o.directional.bytes(), dirSamples * 20);           // 8 + 6 + 6
        }
}

TEST(OctreeStructure, FindNodeAndNeighbourLinks) {
    for (const Case& tc : kCases) {
        SCOPED_TRACE(caseName(tc));
        const Voxelization v =
                test::makeVoxelization(tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
        const Octree o = test::buildTestOctree(v);
        LevelNeighborhood hood;
        for (int level = 0; level <= o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            const int n = 1 << level;
            const uint32_t begin = o.levelStart[size_t(level)];
            // findNode against an exhaustive scan of the level's coordinates.
            std::unordered_map<uint32_t, uint32_t> byKey;
            for (uint32_t i = begin; i < o.levelStart[size_t(level) + 1]; ++i) byKey[o.nodeKey[i]] = i;
            for (int z = 0; z < n; ++z)
                for (int y = 0; y < n; ++y)
                    for (int x = 0; x < n; ++x) {
                        const auto it = byKey.find(mortonEncode(uint32_t(x), uint32_t(y), uint32_t(z)));
                        ASSERT_EQ(o.findNode(level, ivec3(x, y, z)), it == byKey.end() ? kNull : it->second);
                    }
            for (const ivec3 outside : {ivec3(-1, 0, 0), ivec3(0, n, 0), ivec3(0, 0, -1), ivec3(n, n, n)})
                EXPECT_EQ(o.findNode(level, outside), kNull);

            hood = levelNeighborhood(o, level, hood);
            ASSERT_EQ(hood.size(), o.levelNodeCount(level));
            for (uint32_t i = 0; i < hood.size(); ++i) {
                const uint32_t node = begin + i;
                const ivec3 c = nodeCoords(o, node);
                for (int k = 0; k < 27; ++k) {
                    const ivec3 off(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
                    ASSERT_EQ(hood[i][size_t(k)], o.findNode(level, c + off))
                            << "node " << node << " offset " << k;
                }
            }
        }
        EXPECT_EQ(o.findNode(o.levels(), ivec3(0)), kNull);
    }
}

// findNode at a level outside [0, leafLevel] is kNull. Under the debug-asan preset (UBSan) this
// currently fails: build.cpp computes 1 << level before checking the level ("shift exponent -1
// is negative"), undefined behaviour that a Release build happens to survive.
TEST(OctreeStructure, FindNodeOutsideTheLevelsIsNull) {
    const Octree o = test::buildTestOctree(test::makeVoxelization(16, test::randomCells(16, 1, 0.03f)));
    EXPECT_EQ(o.findNode(-1, ivec3(0)), kNull);
    EXPECT_EQ(o.findNode(-40, ivec3(0)), kNull);
    EXPECT_EQ(o.findNode(40, ivec3(0)), kNull);
}

TEST(OctreeLeaves, EqualTheDenseCornerLattice) {
    // Tolerance: the stored halves' rounding, 2⁻¹¹ relative to max(1, |value|) (test::storedTolerance
    // of the leaf level); the reference sums the 8 cells in double, the octree in float.
    for (const Case& tc : kCases) {
        SCOPED_TRACE(caseName(tc));
        const Voxelization v =
                test::makeVoxelization(tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
        const Octree o = test::buildTestOctree(v);
        const test::DensePyramid dense = test::buildDensePyramid(v);
        const test::Lattice<test::Attributes>& leaf = dense.iso[size_t(o.leafLevel)];
        size_t nonzero = 0;
        test::forEachBrickSample(o, o.leafLevel,
                                 [&](uint32_t node, uint32_t brick, uint32_t offset, ivec3 g) {
                                     const test::Attributes got = test::brickSample(o, brick, offset);
                                     const test::Attributes& want = leaf.at(g);
                                     ASSERT_LE(test::maxRelativeDifference(got, want),
                                               test::storedTolerance(o.leafLevel, o.leafLevel))
                                             << "node " << node << " offset " << offset;
                                     // Light injection fills these later; the static build leaves them zero
                                     // (exactly).
                                     ASSERT_EQ(got.radiance, vec3(0.0f));
                                     ASSERT_EQ(got.lightDir, vec3(0.0f));
                                     nonzero += got.opacity > 0.0f;
                                 });
        EXPECT_GT(nonzero, v.cells.size());  // each cell touches 8 corners
    }
}

// Every sample shared by several bricks of a level holds bit-identical values in all of them
// (exact comparison of the bytes), for the isotropic and the directional attributes.
TEST(OctreeSharedSamples, AreBitwiseEqualInEveryBrickAtEveryLevel) {
    for (const Case& tc : kCases) {
        SCOPED_TRACE(caseName(tc));
        const Voxelization v =
                test::makeVoxelization(tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
        const Octree o = test::buildTestOctree(v);
        size_t shared = 0;
        for (int level = 0; level <= o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            const int n = 2 << level;
            // Global lattice index → the first (brick, offset) holding it.
            std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> first;
            test::forEachBrickSample(o, level, [&](uint32_t, uint32_t brick, uint32_t offset, ivec3 g) {
                const uint64_t key =
                        uint64_t(g.x) + uint64_t(n + 1) * (uint64_t(g.y) + uint64_t(n + 1) * uint64_t(g.z));
                const auto [it, inserted] = first.emplace(key, std::make_pair(brick, offset));
                if (inserted) return;
                ++shared;
                const test::Attributes a = test::brickSample(o, it->second.first, it->second.second);
                const test::Attributes b = test::brickSample(o, brick, offset);
                ASSERT_EQ(std::memcmp(&a, &b, sizeof(a)), 0) << "sample " << g.x << "," << g.y << "," << g.z;
                if (level == o.leafLevel) return;
                for (uint32_t f = 0; f < svo::kFaces; ++f) {
                    const test::Directional da =
                            test::directionalSample(o, it->second.first, f, it->second.second);
                    const test::Directional db = test::directionalSample(o, brick, f, offset);
                    ASSERT_EQ(std::memcmp(&da, &db, sizeof(da)), 0) << "face " << f;
                }
            });
        }
        if (tc.resolution > 2) {
            EXPECT_GT(shared, 0u);  // R = 2 has a single node
        }
    }
}

TEST(OctreeLimits, MaxBytesTooSmallIsAnErrorNamingTheOptionAndTheNeed) {
    const Voxelization v = test::makeVoxelization(32, test::randomCells(32, 5, 0.02f));
    const Octree full = test::buildTestOctree(v);
    // The build's own accounting (build.cpp): per node its word pair and key; per brick 27
    // samples × 38 B (layout.h's records) and its lit flag (BrickPool::lit); per inner brick
    // 27 × 6 × 20 B of directional values.
    const uint64_t nodeRecord = sizeof(svo::Node) + 4;
    const uint64_t need = uint64_t(full.nodes.size()) * nodeRecord +
                          uint64_t(full.bricks.count) * (27 * 38 + 1) +
                          uint64_t(full.directional.count) * 27 * 6 * 20;
    EXPECT_EQ(need, full.nodes.size() * nodeRecord + full.bricks.bytes() + full.directional.bytes());

    OctreeOptions options;
    options.color = true;     // as buildTestOctree
    options.maxBytes = need;  // exactly enough
    EXPECT_TRUE(buildOctree(v, options).ok());

    options.maxBytes = need - 1;
    const Result<Octree> tooSmall = buildOctree(v, options);
    ASSERT_FALSE(tooSmall.ok());
    const std::string& message = tooSmall.error().message;
    EXPECT_NE(message.find("--max-memory"), std::string::npos) << message;
    char needMiB[64];
    std::snprintf(needMiB, sizeof(needMiB), "%.1f MiB", double(need) / 1048576.0);
    EXPECT_NE(message.find(needMiB), std::string::npos) << message << " (expected " << needMiB << ")";

    // A limit below the node pool fails while allocating the tiles, before any brick.
    options.maxBytes = 100;
    const Result<Octree> tiny = buildOctree(v, options);
    ASSERT_FALSE(tiny.ok());
    EXPECT_NE(tiny.error().message.find("--max-memory"), std::string::npos) << tiny.error().message;
    EXPECT_NE(tiny.error().message.find("MiB"), std::string::npos) << tiny.error().message;

    // The isotropic octree needs no directional values, so the same limit is enough for it.
    options.anisotropic = false;
    options.maxBytes = need - uint64_t(full.directional.count) * 27 * 6 * 40;
    EXPECT_TRUE(buildOctree(v, options).ok());
}

// Two builds of the same cells are identical bit for bit (exact), whatever the thread schedule:
// allocation is a prefix sum in key order, every sample a fixed-order sum.
TEST(OctreeStructure, BuildIsDeterministic) {
    const Voxelization v = test::makeVoxelization(32, test::randomCells(32, 7, 0.05f));
    const Octree a = test::buildTestOctree(v), b = test::buildTestOctree(v);
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (size_t i = 0; i < a.nodes.size(); ++i) {
        ASSERT_EQ(a.nodes[i].children, b.nodes[i].children);
        ASSERT_EQ(a.nodes[i].brick, b.nodes[i].brick);
    }
    EXPECT_EQ(a.nodeKey, b.nodeKey);
    test::expectSamePools(a, b);
}

TEST(OctreeLimits, NoCellsIsAnError) {
    const Voxelization v = test::makeVoxelization(16, {});
    const Result<Octree> o = buildOctree(v, OctreeOptions{});
    ASSERT_FALSE(o.ok());
    EXPECT_FALSE(o.error().message.empty());
    EXPECT_FALSE(buildOctreeStructure(v, OctreeOptions{}).ok());
}

TEST(OctreeIsotropic, HasTheSameIsotropicValuesAndNoDirectionalPool) {
    // Exact: the isotropic values do not depend on the anisotropic option.
    const Voxelization v = test::makeVoxelization(16, test::randomCells(16, 6, 0.1f));
    const Octree a = test::buildTestOctree(v, true), i = test::buildTestOctree(v, false);
    EXPECT_FALSE(i.anisotropic);
    EXPECT_EQ(i.directional.count, 0u);
    EXPECT_TRUE(i.directional.opacityRadiance.empty());
    ASSERT_EQ(a.bricks.count, i.bricks.count);
    EXPECT_EQ(a.bricks.surface, i.bricks.surface);
    EXPECT_EQ(a.bricks.light, i.bricks.light);
    EXPECT_EQ(a.bricks.color, i.bricks.color);
}

}  // namespace
}  // namespace vct
