// sampleOctree (octree/sample.h): trilinear inside a node's brick, quadrilinear between levels,
// zero in empty space, and the directional blend of the anisotropic levels.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "octree/reference.h"
#include "vct/core/rng.h"
#include "vct/filter/mipmap.h"
#include "vct/octree/sample.h"

namespace vct {
namespace {

using svo::kNull;
using test::Attributes;

Attributes toAttributes(const VoxelSample& s) {
    return Attributes{s.opacity, s.color, s.normal, s.emission, s.radiance, s.lightDir};
}

// The node of `level` containing p (the region's max face belongs to the last node) has a brick.
bool hasBrick(const Octree& o, vec3 p, int level) {
    const float size = float(o.grid.resolution >> level);
    const ivec3 c = glm::min(ivec3(glm::floor(p / size)), ivec3((1 << level) - 1));
    const uint32_t n = o.findNode(level, c);
    return n != kNull && o.nodes[n].brick != kNull;
}

// The dense pyramid's trilinear value at an integer level where the point's node has a brick,
// else zero (the sampler does not look into empty nodes, even where the dense trilinear value
// near their faces is nonzero — see docs/octree.md, "Sampling").
Attributes reference(const Octree& o, const test::DensePyramid& dense, vec3 p, int level) {
    if (!hasBrick(o, p, level)) return Attributes{};
    return test::trilinear(dense.iso[size_t(level)], test::spacing(o.grid.resolution, level), p);
}

// Random points (half of them near cells, so that both levels tend to have bricks) at random
// fractional levels: sampleOctree equals the quadrilinear interpolation of the dense pyramid.
// Tolerance: that of the stored values of the coarser level (test::storedTolerance, the halves'
// rounding; InnerBricksEqualTheDensePyramid), which trilinear weights summing to 1 carry over.
TEST(OctreeSample, EqualsQuadrilinearInterpolationOfTheDensePyramid) {
    for (const int resolution : {16, 32}) {
        SCOPED_TRACE("R=" + std::to_string(resolution));
        const Voxelization v = test::shellScene(resolution, 31 + uint64_t(resolution));
        const Octree o = test::buildTestOctree(v);
        const test::DensePyramid dense = test::buildDensePyramid(v);
        Rng rng(uint64_t(resolution), 3);
        const float r = float(resolution);
        size_t both = 0, empty = 0;
        for (int i = 0; i < 4000; ++i) {
            vec3 p;
            if (i % 2 == 0) {
                p = vec3(rng.next(), rng.next(), rng.next()) * r;
            } else {
                const ivec3 c = mortonDecode(v.cells[size_t(rng.nextU32() % v.cells.size())].morton);
                p = glm::clamp(vec3(c) + vec3(rng.next(), rng.next(), rng.next()) * 3.0f - 1.0f, vec3(0.0f),
                               vec3(r));
            }
            const float level = rng.next() * float(o.leafLevel);
            const int l0 = int(std::floor(level));
            const float t = level - float(l0);
            const Attributes want = l0 >= o.leafLevel ? reference(o, dense, p, l0)
                                                      : test::mix(reference(o, dense, p, l0),
                                                                  reference(o, dense, p, l0 + 1), t);
            const Attributes got = toAttributes(sampleOctree(o, p, level));
            ASSERT_LE(test::maxRelativeDifference(got, want), test::storedTolerance(o.leafLevel, l0))
                    << "p = (" << p.x << ", " << p.y << ", " << p.z << ") level " << level;
            if (hasBrick(o, p, l0) && (l0 >= o.leafLevel || hasBrick(o, p, l0 + 1))) ++both;
            if (!hasBrick(o, p, l0)) ++empty;
        }
        EXPECT_GT(both, 1000u);
        EXPECT_GT(empty, 100u);
    }
}

// Exact zeros: every attribute of a point in a node without a brick (at the sampled level), or
// outside the region [0, R]³, or at a non-finite position.
TEST(OctreeSample, EmptyNodesAndOutsideTheRegionAreExactlyZero) {
    const Voxelization v = test::shellScene(32, 41);
    const Octree o = test::buildTestOctree(v);
    Rng rng(5, 9);
    size_t checked = 0;
    for (int i = 0; i < 20000; ++i) {
        const vec3 p = vec3(rng.next(), rng.next(), rng.next()) * 32.0f;
        const int level = int(rng.nextU32() % uint32_t(o.levels()));
        if (hasBrick(o, p, level)) continue;
        ++checked;
        ASSERT_TRUE(test::isZero(toAttributes(sampleOctree(o, p, float(level)))))
                << "p = (" << p.x << ", " << p.y << ", " << p.z << ") level " << level;
        ASSERT_TRUE(
                test::isZero(toAttributes(sampleOctree(o, p, float(level), glm::normalize(vec3(1, -2, 3))))));
    }
    EXPECT_GT(checked, 1000u);
    const float nan = std::nanf("");
    for (const vec3 p : {vec3(-0.01f, 16, 16), vec3(16, 32.01f, 16), vec3(16, 16, -5), vec3(40, 40, 40),
                         vec3(nan, 16, 16), vec3(16, INFINITY, 16)})
        for (const float level : {0.0f, 1.5f, 4.0f}) {
            EXPECT_TRUE(test::isZero(toAttributes(sampleOctree(o, p, level))))
                    << "p = (" << p.x << ", " << p.y << ", " << p.z << ") level " << level;
            EXPECT_TRUE(test::isZero(toAttributes(sampleOctree(o, p, level, vec3(0, 0, 1)))));
        }
}

// Level 2.25 is ¾ of level 2 plus ¼ of level 3, and levels outside [0, leafLevel] clamp.
// Tolerance 1e-6 relative: one float lerp. The clamps are exact (the same computation).
TEST(OctreeSample, FractionalLevelsInterpolateTheIntegerLevels) {
    const Voxelization v = test::shellScene(32, 51);
    const Octree o = test::buildTestOctree(v);
    Rng rng(6, 1);
    size_t nonzero = 0;
    for (int i = 0; i < 2000; ++i) {
        const vec3 p = vec3(rng.next(), rng.next(), rng.next()) * 32.0f;
        const Attributes l2 = toAttributes(sampleOctree(o, p, 2.0f)),
                         l3 = toAttributes(sampleOctree(o, p, 3.0f));
        const Attributes want = test::mix(l2, l3, 0.25f);
        ASSERT_LE(test::maxRelativeDifference(toAttributes(sampleOctree(o, p, 2.25f)), want), 1e-6f);
        nonzero += !test::isZero(l2) && !test::isZero(l3);
        const vec3 d = glm::normalize(vec3(0.3f, -0.5f, 0.8f));
        const Attributes d2 = toAttributes(sampleOctree(o, p, 2.0f, d)),
                         d3 = toAttributes(sampleOctree(o, p, 3.0f, d));
        ASSERT_LE(test::maxRelativeDifference(toAttributes(sampleOctree(o, p, 2.25f, d)),
                                              test::mix(d2, d3, 0.25f)),
                  1e-6f);
        ASSERT_EQ(sampleOctree(o, p, -1.0f).opacity, sampleOctree(o, p, 0.0f).opacity);
        ASSERT_EQ(sampleOctree(o, p, -1.0f).color, sampleOctree(o, p, 0.0f).color);
        ASSERT_EQ(sampleOctree(o, p, 9.0f).opacity, sampleOctree(o, p, float(o.leafLevel)).opacity);
        ASSERT_EQ(sampleOctree(o, p, 9.0f).color, sampleOctree(o, p, float(o.leafLevel)).color);
    }
    EXPECT_GT(nonzero, 100u);
}

// The directional lookup: on an inner level, the face values facing the direction blended by the
// squared direction components; the isotropic attributes (normal, light direction) and the leaf
// level are not directional. Two opaque one-cell layers (x = 8 red, x = 9 green) as in
// filter_test.cpp, TwoColouredOpaqueLayers: at the level-2 sample (8, 8, 8), +X is opacity 1,
// colour (¾, ¼, 0); −X opacity 1, (½, ½, 0); ±Y, ±Z opacity ¾, (9/16, 3/16, 0).
// Tolerance 1e-6: at a lattice point the trilinear weights are exactly 1 and 0, and the blend
// weights are the float squares of a normalized direction (sum 1 within an ulp).
TEST(OctreeSample, DirectionalLookupBlendsTheFacesBySquaredComponents) {
    std::vector<VoxelCell> cells = test::slabCells(16, 8, 9, 1.0f, vec3(1, 0, 0));
    for (const VoxelCell& c : test::slabCells(16, 9, 10, 1.0f, vec3(0, 1, 0))) cells.push_back(c);
    const Octree o = test::buildTestOctree(test::makeVoxelization(16, std::move(cells)));
    const vec3 p(8.0f, 8.0f, 8.0f);
    const auto expectSample = [](const VoxelSample& s, float opacity, vec3 color, const char* what) {
        EXPECT_NEAR(s.opacity, opacity, 1e-6f) << what;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.color[c], color[c], 1e-6f) << what << " colour " << c;
    };
    const vec3 posX(0.75f, 0.25f, 0.0f), negX(0.5f, 0.5f, 0.0f), across(0.5625f, 0.1875f, 0.0f);
    expectSample(sampleOctree(o, p, 2.0f, vec3(1, 0, 0)), 1.0f, posX, "+X");
    expectSample(sampleOctree(o, p, 2.0f, vec3(-1, 0, 0)), 1.0f, negX, "-X");
    expectSample(sampleOctree(o, p, 2.0f, vec3(0, -1, 0)), 0.75f, across, "-Y");
    expectSample(sampleOctree(o, p, 2.0f, vec3(0, 0, 1)), 0.75f, across, "+Z");
    expectSample(sampleOctree(o, p, 2.0f, glm::normalize(vec3(1, 1, 0))), 0.5f * (1.0f + 0.75f),
                 0.5f * (posX + across), "(+X+Y)/√2");
    expectSample(sampleOctree(o, p, 2.0f, glm::normalize(vec3(-1, 2, 2))),
                 (1.0f + 4.0f * 0.75f + 4.0f * 0.75f) / 9.0f, (negX + 8.0f * across) / 9.0f, "(-1,2,2)/3");
    // Isotropic: the tent values (opacity ½, colour (⅜, ⅛, 0), normal (½, 0, 0)).
    const VoxelSample iso = sampleOctree(o, p, 2.0f);
    expectSample(iso, 0.5f, vec3(0.375f, 0.125f, 0.0f), "isotropic");
    const VoxelSample dirX = sampleOctree(o, p, 2.0f, vec3(1, 0, 0));
    EXPECT_EQ(dirX.normal, iso.normal);  // normal and light direction stay isotropic (exact)
    EXPECT_EQ(dirX.lightDir, iso.lightDir);
    EXPECT_NEAR(iso.normal.x, 0.5f, 1e-6f);

    // Off the lattice, the blend is the same linear combination of the per-face lookups (the
    // trilinear weights are shared). Tolerance 1e-5 relative: float sums of 24 terms.
    Rng rng(8, 2);
    for (int i = 0; i < 500; ++i) {
        const vec3 q = vec3(5.0f + 6.0f * rng.next(), 16.0f * rng.next(), 16.0f * rng.next());
        const vec3 d = glm::normalize(vec3(rng.next() - 0.5f, rng.next() - 0.5f, rng.next() - 0.5f));
        const VoxelSample x = sampleOctree(o, q, 2.0f, vec3(d.x >= 0 ? 1 : -1, 0, 0));
        const VoxelSample y = sampleOctree(o, q, 2.0f, vec3(0, d.y >= 0 ? 1 : -1, 0));
        const VoxelSample z = sampleOctree(o, q, 2.0f, vec3(0, 0, d.z >= 0 ? 1 : -1));
        const VoxelSample got = sampleOctree(o, q, 2.0f, d);
        const vec3 d2 = d * d;
        EXPECT_NEAR(got.opacity, d2.x * x.opacity + d2.y * y.opacity + d2.z * z.opacity, 1e-5f);
        const vec3 color = d2.x * x.color + d2.y * y.color + d2.z * z.color;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got.color[c], color[c], 1e-5f);
    }

    // The leaf level has no directions, and neither has an isotropic octree: exactly the
    // isotropic lookup. Between the last inner level and the leaves, the lerp of the two.
    const vec3 q(8.3f, 7.6f, 9.1f), d = glm::normalize(vec3(1, 1, 0));
    const VoxelSample leafDir = sampleOctree(o, q, 3.0f, d), leafIso = sampleOctree(o, q, 3.0f);
    EXPECT_EQ(leafDir.opacity, leafIso.opacity);
    EXPECT_EQ(leafDir.color, leafIso.color);
    const VoxelSample half = sampleOctree(o, q, 2.5f, d), inner = sampleOctree(o, q, 2.0f, d);
    EXPECT_NEAR(half.opacity, 0.5f * (inner.opacity + leafIso.opacity), 1e-6f);
    std::vector<VoxelCell> cells2 = test::slabCells(16, 8, 9, 1.0f, vec3(1, 0, 0));
    const Octree isoTree = test::buildTestOctree(test::makeVoxelization(16, std::move(cells2)), false);
    const VoxelSample a = sampleOctree(isoTree, p, 2.0f, vec3(1, 0, 0)), b = sampleOctree(isoTree, p, 2.0f);
    EXPECT_EQ(a.opacity, b.opacity);
    EXPECT_EQ(a.color, b.color);
}

// A query sequence like the cone tracer's — marches along random rays, at growing fractional
// levels, with random jumps between them and points outside the region — so that the path the
// sampler re-uses is sometimes right, sometimes partly and sometimes not at all.
struct Query {
    vec3 p;
    float level;
    vec3 dir;
};
std::vector<Query> coneLikeQueries(const Octree& o, uint64_t seed) {
    Rng rng(seed, 1);
    const float r = float(o.grid.resolution);
    std::vector<Query> q;
    for (int ray = 0; ray < 300; ++ray) {
        const vec3 origin = vec3(rng.next(), rng.next(), rng.next()) * r;
        const vec3 dir = glm::normalize(vec3(rng.next(), rng.next(), rng.next()) - 0.5f);
        float level = float(o.leafLevel) * (0.5f + 0.5f * rng.next());
        for (float t = 0.0f; t < 1.2f * r; t += 0.3f + rng.next()) {
            q.push_back({origin + t * dir, level, dir});
            level = std::max(0.0f, level - 0.2f * rng.next());
            if (rng.next() < 0.05f) q.push_back({vec3(rng.next(), rng.next(), rng.next()) * r, 1.3f, dir});
        }
    }
    return q;
}

bool nearlyEqual(float a, float b) {
    return std::abs(a - b) <= 1e-6f * std::max(1.0f, std::abs(b));
}
bool nearlyEqual(vec3 a, vec3 b) {
    return nearlyEqual(a.x, b.x) && nearlyEqual(a.y, b.y) && nearlyEqual(a.z, b.z);
}
bool nearlyEqual(const ConeSample& a, const ConeSample& b) {
    return nearlyEqual(a.opacity, b.opacity) && nearlyEqual(a.isoOpacity, b.isoOpacity) &&
           nearlyEqual(a.normal, b.normal) && nearlyEqual(a.lightDir, b.lightDir) &&
           nearlyEqual(a.radiance, b.radiance) && nearlyEqual(a.emission, b.emission);
}

// ConeSampler, scalar path: sampleOctree's fields, whatever path it re-uses (the descent starts
// lower but must find the same node: a wrong one gives another value, far outside the
// tolerance, or zero instead of a value). Tolerance 1e-6 relative to max(1, |value|): the same
// sums in the same order, but the compiler may contract a different subset of them into FMAs
// (measured: at most 1 ulp). The path re-use must also pay: fewer node visits than descents from
// the root (the bound, a third, is loose for the cone-like sequence).
TEST(ConeSampler, ScalarPathEqualsSampleOctree) {
    for (const bool anisotropic : {true, false}) {
        SCOPED_TRACE(anisotropic ? "anisotropic" : "isotropic");
        const Octree o = test::litShellOctree(32, anisotropic);
        ConeSampler sampler(o, SimdPath::kScalar);
        uint64_t fromRoot = 0;
        size_t nonzero = 0;
        for (const Query& q : coneLikeQueries(o, anisotropic ? 3 : 4)) {
            for (const vec3* dir : {&q.dir, static_cast<const vec3*>(nullptr)}) {
                const VoxelSample w =
                        dir ? sampleOctree(o, q.p, q.level, *dir) : sampleOctree(o, q.p, q.level);
                const ConeSample want{w.opacity, w.isoOpacity, w.normal, w.emission, w.radiance, w.lightDir};
                const ConeSample got = sampler.sample(q.p, q.level, dir);
                ASSERT_TRUE(nearlyEqual(got, want))
                        << q.p.x << " " << q.p.y << " " << q.p.z << " level " << q.level << ": opacity "
                        << got.opacity << " vs " << want.opacity;
                ASSERT_EQ(got.opacity == 0.0f, want.opacity == 0.0f);
                nonzero += want.opacity > 0.0f && glm::dot(want.radiance, want.radiance) > 0.0f;
                const int l0 = int(std::floor(std::clamp(q.level, 0.0f, float(o.leafLevel))));
                fromRoot += uint64_t(l0) + (l0 < o.leafLevel ? uint64_t(l0) + 1 : 0);
            }
        }
        EXPECT_GT(nonzero, 2000u);
        EXPECT_LT(sampler.nodeVisits(), fromRoot / 3) << "path re-use saved too little";
    }
}

// The AVX2 path (where the CPU has it) equals the scalar one within float rounding: it adds the
// same products per attribute in another order (pairs of corners per load). Tolerance as above:
// a few ulps of sums of at most 24 terms of magnitude ≤ 1.
TEST(ConeSampler, Avx2PathEqualsTheScalarPathWithinRounding) {
    if (detectedSimdPath() < SimdPath::kAvx2) GTEST_SKIP() << "this CPU has no AVX2";
    for (const bool anisotropic : {true, false}) {
        SCOPED_TRACE(anisotropic ? "anisotropic" : "isotropic");
        const Octree o = test::litShellOctree(32, anisotropic);
        ConeSampler scalar(o, SimdPath::kScalar), avx2(o, SimdPath::kAvx2);
        size_t differ = 0, n = 0;
        for (const Query& q : coneLikeQueries(o, 5)) {
            for (const vec3* dir : {&q.dir, static_cast<const vec3*>(nullptr)}) {
                const ConeSample a = scalar.sample(q.p, q.level, dir), b = avx2.sample(q.p, q.level, dir);
                ASSERT_TRUE(nearlyEqual(b, a)) << q.p.x << " " << q.p.y << " " << q.p.z << " level "
                                               << q.level << ": opacity " << b.opacity << " vs " << a.opacity
                                               << ", radiance " << b.radiance.x << " vs " << a.radiance.x;
                differ += b.radiance != a.radiance;
                ++n;
            }
        }
        RecordProperty("bitwise_different_fraction", std::to_string(double(differ) / double(n)));
    }
}

// The colour (OctreeOptions::color) is a group of its own: without it no other value changes
// (bit-equal pools, exact), its arrays are absent (the pools' bytes shrink by exactly theirs), and
// a lookup's colour is zero; with it, the isotropic and the directional lookups' colours are
// there and differ, so the comparison covers both arrays.
TEST(OctreeSample, ColourIsOptional) {
    const Voxelization v = test::makeVoxelization(32, test::randomCells(32, 11, 0.05f));
    const Octree with = test::buildTestOctree(v);
    Result<Octree> built = buildOctree(v, OctreeOptions{});
    ASSERT_TRUE(built.ok());
    const Octree& without = *built;
    ASSERT_TRUE(with.bricks.hasColor() && with.directional.hasColor());
    EXPECT_FALSE(without.bricks.hasColor());
    EXPECT_FALSE(without.directional.hasColor());
    EXPECT_EQ(without.bricks.surface, with.bricks.surface);
    EXPECT_EQ(without.bricks.light, with.bricks.light);
    EXPECT_EQ(without.directional.opacityRadiance, with.directional.opacityRadiance);
    EXPECT_EQ(without.directional.emission, with.directional.emission);
    EXPECT_EQ(without.bricks.bytes() + with.bricks.color.size() * sizeof(Half3), with.bricks.bytes());
    EXPECT_EQ(without.directional.bytes() + with.directional.color.size() * sizeof(Half3),
              with.directional.bytes());
    Rng rng(7, 1);
    int coloured = 0, blended = 0;
    for (int i = 0; i < 200; ++i) {
        const vec3 p(32.0f * rng.next(), 32.0f * rng.next(), 32.0f * rng.next());
        const float level = 3.0f * rng.next();  // inner levels: directional
        const vec3 dir = glm::normalize(vec3(rng.next(), rng.next(), rng.next()) - 0.5f);
        const VoxelSample a = sampleOctree(without, p, level, dir), b = sampleOctree(with, p, level, dir);
        const VoxelSample isoA = sampleOctree(without, p, level), isoB = sampleOctree(with, p, level);
        EXPECT_EQ(a.opacity, b.opacity);
        EXPECT_EQ(a.radiance, b.radiance);
        EXPECT_EQ(a.emission, b.emission);
        EXPECT_EQ(a.normal, b.normal);
        EXPECT_EQ(isoA.opacity, isoB.opacity);
        EXPECT_EQ(a.color, vec3(0.0f));
        EXPECT_EQ(isoA.color, vec3(0.0f));
        coloured += isoB.color != vec3(0.0f);
        blended += b.color != isoB.color;
    }
    // Both colours are present where there is geometry, and the directional one is not the
    // isotropic one: the test compares something.
    EXPECT_GT(coloured, 20);
    EXPECT_GT(blended, 20);
}

}  // namespace
}  // namespace vct
