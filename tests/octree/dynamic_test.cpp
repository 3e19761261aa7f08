// The octree's dynamic part (octree/dynamic.h): static cells built once with a reserve, a moving
// object's cells inserted every frame. Exact properties: an update followed by the re-filter of
// what it flagged gives the same bits as building that frame from scratch (allocation is in key
// order, every sample a fixed-order sum), moving back restores the original octree, and the pools
// do not grow over many frames.
#include <gtest/gtest.h>

#include <map>

#include "octree/reference.h"
#include "vct/filter/mipmap.h"
#include "vct/octree/dynamic.h"

namespace vct {
namespace {

using svo::kNull;

constexpr int kResolution = 32;

// A moving object: a 5×4×3 block of cells (two materials) with its min corner at `at`.
Voxelization objectAt(ivec3 at) {
    std::vector<VoxelCell> cells;
    for (int z = 0; z < 3; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 5; ++x) {
                const ivec3 c = at + ivec3(x, y, z);
                if (glm::any(glm::lessThan(c, ivec3(0))) ||
                    glm::any(glm::greaterThanEqual(c, ivec3(kResolution))))
                    continue;
                cells.push_back(test::makeCell(c, 0.25f + 0.1f * float(x),
                                               x < 2 ? vec3(0.9f, 0.2f, 0.1f) : vec3(0.3f),
                                               glm::normalize(vec3(1.0f, float(y), 2.0f))));
            }
    return test::makeVoxelization(kResolution, std::move(cells));
}

// The static scene: a floor slab at y ∈ [0, 2) and a few scattered cells, sparse enough to leave
// empty nodes at every level above the floor (where the object borrows static nodes).
Voxelization staticCells() {
    std::vector<VoxelCell> cells = test::randomCells(kResolution, 11, 0.002f);
    std::map<uint32_t, VoxelCell> byKey;
    for (const VoxelCell& c : cells) byKey[c.morton] = c;
    for (int z = 0; z < kResolution; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < kResolution; ++x) {
                const VoxelCell c = test::makeCell(ivec3(x, y, z), 1.0f, vec3(0.6f), vec3(0, 1, 0));
                byKey[c.morton] = c;
            }
    cells.clear();
    for (const auto& [key, c] : byKey) cells.push_back(c);
    return test::makeVoxelization(kResolution, std::move(cells));
}

// As the renderer builds octrees with moving geometry: with the leaves' one-cell shell.
OctreeOptions optionsWithReserve(const Voxelization& dynamicCells, float growth) {
    OctreeOptions o;
    o.shell = true;
    o.color = true;  // every attribute is compared
    o.reserve = dynamicReserve(dynamicCells, std::countr_zero(unsigned(kResolution)) - 1, growth, o.shell);
    return o;
}

// The first frame's octree: the static cells and the object at `at`, with room for `growth` ×
// what the object needs.
Result<Octree> firstFrame(const Voxelization& fixed, ivec3 at, float growth) {
    const Voxelization first = objectAt(at);
    return buildDynamicOctree(fixed, first, mergeVoxelizations(fixed, first),
                              optionsWithReserve(first, growth));
}

// The static build of all the cells together (no reserve), with the shell.
Octree plainBuild(const Voxelization& v) {
    OctreeOptions o;
    o.shell = true;
    o.color = true;
    Result<Octree> built = buildOctree(v, o);
    EXPECT_TRUE(built.ok());
    return built.ok() ? std::move(built).value() : Octree{};
}

void expectSameStructure(const Octree& a, const Octree& b) {
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (size_t i = 0; i < a.nodes.size(); ++i) {
        ASSERT_EQ(a.nodes[i].children, b.nodes[i].children) << "node " << i;
        ASSERT_EQ(a.nodes[i].brick, b.nodes[i].brick) << "node " << i;
    }
    EXPECT_EQ(a.nodeKey, b.nodeKey);
    EXPECT_EQ(a.dynamic.levelDynamic, b.dynamic.levelDynamic);
    EXPECT_EQ(a.dynamic.innerDynamic, b.dynamic.innerDynamic);
    EXPECT_EQ(a.dynamic.leafDynamic, b.dynamic.leafDynamic);
}

// One frame: update to the object at `at`, then re-filter what the update flagged.
void moveTo(Octree& o, const Voxelization& fixed, ivec3 at) {
    const Voxelization moving = objectAt(at);
    const Voxelization merged = mergeVoxelizations(fixed, moving);
    std::vector<uint8_t> changed(o.nodes.size(), 0);
    const Result<DynamicUpdateStats> r = updateDynamicOctree(o, merged, moving, changed);
    ASSERT_TRUE(r.ok()) << r.error().message;
    refilterChanged(o, changed, FilterAttributes::All);
}

// Every node with a brick in `a` has one in `b` at the same level and key with the same samples
// (all attributes, isotropic and directional, exact), and both have as many: the octrees are the
// same data whatever their layouts.
void expectSameByKey(const Octree& a, const Octree& b) {
    ASSERT_EQ(a.leafLevel, b.leafLevel);
    for (int level = a.leafLevel; level >= 0; --level) {  // the deepest difference first
        size_t countA = 0, countB = 0;
        for (uint32_t n = a.levelStart[size_t(level)]; n < a.levelStart[size_t(level) + 1]; ++n) {
            if (a.nodes[n].brick == kNull) continue;
            ++countA;
            const uint32_t m = b.findNodeByKey(level, a.nodeKey[n]);
            ASSERT_NE(m, kNull) << "level " << level << " key " << a.nodeKey[n];
            SCOPED_TRACE(::testing::Message()
                         << "level " << level << " node at " << test::nodeCoords(a, n).x << ","
                         << test::nodeCoords(a, n).y << "," << test::nodeCoords(a, n).z
                         << (n < a.levelStaticEnd(level) ? " static" : " dynamic"));
            const uint32_t ba = a.nodes[n].brick, bb = b.nodes[m].brick;
            ASSERT_NE(bb, kNull);
            for (uint32_t s = 0; s < uint32_t(svo::kBrickSamples); ++s) {
                const size_t ia = svo::brickSampleIndex(ba, s), ib = svo::brickSampleIndex(bb, s);
                ASSERT_EQ(a.bricks.surface[ia], b.bricks.surface[ib]) << "level " << level << " sample " << s;
                ASSERT_EQ(a.bricks.light[ia], b.bricks.light[ib]);
                ASSERT_EQ(a.bricks.color[ia], b.bricks.color[ib]);
                if (level == a.leafLevel || !a.anisotropic) continue;
                for (uint32_t f = 0; f < uint32_t(svo::kFaces); ++f) {
                    const size_t da = svo::directionalIndex(ba, f, s), db = svo::directionalIndex(bb, f, s);
                    ASSERT_EQ(a.directional.opacityRadiance[da], b.directional.opacityRadiance[db]);
                    ASSERT_EQ(a.directional.color[da], b.directional.color[db]);
                    ASSERT_EQ(a.directional.emission[da], b.directional.emission[db]);
                }
            }
        }
        for (uint32_t n = b.levelStart[size_t(level)]; n < b.levelStart[size_t(level) + 1]; ++n)
            countB += b.nodes[n].brick != kNull;
        EXPECT_EQ(countA, countB) << "level " << level;
    }
}

const ivec3 kPath[] = {ivec3(3, 2, 4),   ivec3(4, 2, 4),   ivec3(6, 3, 5),   ivec3(9, 2, 9),
                       ivec3(15, 8, 16), ivec3(16, 8, 16), ivec3(29, 2, 28), ivec3(30, 6, 29)};

// Frame after frame along a path that crosses node borders at every level, the updated octree
// equals the from-scratch build of the same instant bit for bit: same layout (with the same
// reserve) and same values; and, by key, the plain static build of all the cells together.
TEST(DynamicOctree, EveryFrameEqualsThatFrameBuiltFromScratch) {
    const Voxelization fixed = staticCells();
    const OctreeOptions options = optionsWithReserve(objectAt(kPath[0]), 3.0f);
    Result<Octree> o = firstFrame(fixed, kPath[0], 3.0f);
    ASSERT_TRUE(o.ok()) << o.error().message;
    for (const ivec3 at : kPath) {
        SCOPED_TRACE(::testing::Message() << "object at " << at.x << "," << at.y << "," << at.z);
        moveTo(*o, fixed, at);
        const Voxelization moving = objectAt(at);
        const Voxelization merged = mergeVoxelizations(fixed, moving);
        Result<Octree> scratch = buildDynamicOctree(fixed, moving, merged, options);
        ASSERT_TRUE(scratch.ok());
        // The free reserve slots keep what earlier frames left there (never read): compared by
        // key, the bricks in use.
        expectSameStructure(*o, *scratch);
        expectSameByKey(*o, *scratch);
        expectSameByKey(*o, plainBuild(merged));
    }
}

// Moving the object away and back gives back the original octree exactly; with the object gone
// (no dynamic cells), the octree is the static build's data.
TEST(DynamicOctree, MovingAwayAndBackRestoresTheOctree) {
    const Voxelization fixed = staticCells();
    Result<Octree> o = firstFrame(fixed, kPath[0], 3.0f);
    ASSERT_TRUE(o.ok());
    const Octree original = *o;
    for (const ivec3 at : {kPath[3], kPath[6], kPath[4]}) moveTo(*o, fixed, at);
    moveTo(*o, fixed, kPath[0]);
    expectSameStructure(*o, original);
    expectSameByKey(*o, original);

    moveTo(*o, fixed, ivec3(-100));  // entirely outside: no dynamic cells
    EXPECT_EQ(o->dynamic.innerDynamic + o->dynamic.leafDynamic, 0u);
    EXPECT_TRUE(o->dynamic.borrowed.empty());
    expectSameByKey(*o, plainBuild(fixed));
}

// Pools: 1000 frames of a looping motion allocate nothing beyond the reserve, and each loop
// uses exactly what the first one used at the same phase (nothing leaks).
TEST(DynamicOctree, AThousandLoopingFramesDoNotGrowThePools) {
    const Voxelization fixed = staticCells();
    Result<Octree> o = firstFrame(fixed, kPath[0], 3.0f);
    ASSERT_TRUE(o.ok());
    const size_t nodes = o->nodes.size(), bricks = o->bricks.count,
                 bytes = o->nodeBytes() + o->bricks.bytes();
    constexpr int kLoop = 40;
    auto positionAt = [](int frame) {  // a closed path through several nodes
        const float phase = kTwoPi * float(frame % kLoop) / float(kLoop);
        return ivec3(14 + int(std::lround(9.0f * std::cos(phase))),
                     3 + int(std::lround(2.0f * std::sin(2 * phase))),
                     14 + int(std::lround(9.0f * std::sin(phase))));
    };
    std::vector<std::array<uint32_t, 3>> firstLoop;
    for (int frame = 0; frame < 1000; ++frame) {
        const Voxelization moving = objectAt(positionAt(frame));
        const Voxelization merged = mergeVoxelizations(fixed, moving);
        std::vector<uint8_t> changed(o->nodes.size(), 0);
        ASSERT_TRUE(updateDynamicOctree(*o, merged, moving, changed).ok()) << "frame " << frame;
        uint32_t dynamicNodes = 0;
        for (const uint32_t n : o->dynamic.levelDynamic) dynamicNodes += n;
        const std::array<uint32_t, 3> use = {dynamicNodes, o->dynamic.innerDynamic + o->dynamic.leafDynamic,
                                             uint32_t(o->dynamic.borrowed.size())};
        if (frame < kLoop)
            firstLoop.push_back(use);
        else
            ASSERT_EQ(use, firstLoop[size_t(frame % kLoop)]) << "frame " << frame;
    }
    EXPECT_EQ(o->nodes.size(), nodes);
    EXPECT_EQ(o->bricks.count, bricks);
    EXPECT_EQ(o->nodeBytes() + o->bricks.bytes(), bytes);
}

// A reserve too small for where the object goes is an error naming the reserve, not an
// overflow.
TEST(DynamicOctree, AFullReserveIsAnErrorNamingIt) {
    const Voxelization fixed = staticCells();
    Result<Octree> o = firstFrame(fixed, kPath[0], 1.0f);
    ASSERT_TRUE(o.ok());
    // Four copies of the object spread over the region need four times the room.
    std::vector<VoxelCell> cells;
    for (const ivec3 at : {ivec3(2, 8, 2), ivec3(20, 8, 2), ivec3(2, 20, 20), ivec3(20, 20, 20)})
        for (const VoxelCell& c : objectAt(at).cells) cells.push_back(c);
    std::sort(cells.begin(), cells.end(),
              [](const VoxelCell& a, const VoxelCell& b) { return a.morton < b.morton; });
    const Voxelization moving = test::makeVoxelization(kResolution, cells);
    std::vector<uint8_t> changed(o->nodes.size(), 0);
    const Result<DynamicUpdateStats> r =
            updateDynamicOctree(*o, mergeVoxelizations(fixed, moving), moving, changed);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("dynamic reserve"), std::string::npos) << r.error().message;
}

// Only dynamic geometry: the static part is the root alone, and the frames still equal their
// from-scratch builds.
TEST(DynamicOctree, ASceneOfOnlyDynamicCellsWorks) {
    const Voxelization none = test::makeVoxelization(kResolution, {});
    const Voxelization first = objectAt(kPath[1]);
    const OctreeOptions options = optionsWithReserve(first, 3.0f);
    Result<Octree> o = buildDynamicOctree(none, first, first, options);
    ASSERT_TRUE(o.ok()) << o.error().message;
    moveTo(*o, none, kPath[2]);
    expectSameByKey(*o, plainBuild(objectAt(kPath[2])));
}

// Random jumps (the object appears and vanishes next to static nodes of every level): each frame
// still equals its from-scratch build.
TEST(DynamicOctree, RandomJumpsEqualTheirFromScratchBuilds) {
    const Voxelization fixed = staticCells();
    Result<Octree> o = firstFrame(fixed, kPath[0], 4.0f);
    ASSERT_TRUE(o.ok());
    uint64_t state = 12345;
    auto next = [&](int n) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return int((state >> 33) % uint64_t(n));
    };
    for (int frame = 0; frame < 60; ++frame) {
        const ivec3 at(next(28), next(28), next(28));
        SCOPED_TRACE(::testing::Message()
                     << "frame " << frame << " object at " << at.x << "," << at.y << "," << at.z);
        moveTo(*o, fixed, at);
        const Voxelization moving = objectAt(at);
        expectSameByKey(*o, plainBuild(mergeVoxelizations(fixed, moving)));
        if (::testing::Test::HasFatalFailure()) return;
    }
}
}  // namespace
}  // namespace vct
