// traceCones (cone/cone_batch.h): eight or sixteen cones per SIMD lane set give what traceCone gives for
// each, in the queries' order, for batches of any size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "octree/reference.h"
#include "vct/cone/cone_batch.h"
#include "vct/core/rng.h"

namespace vct {
namespace {

// Cones leaving random surface points of the region: unit normals, directions in the normal's
// hemisphere, origins two cells off the surface as the gather's. Some points lie near the
// region's border (the cones' last sample is clamped onto it) and some outside it (the cone ends
// before its first sample).
std::vector<ConeQuery> randomQueries(const Octree& o, size_t count, uint64_t seed) {
    Rng rng(seed, 2);
    const float r = float(o.grid.resolution);
    std::vector<ConeQuery> q(count);
    for (size_t i = 0; i < count; ++i) {
        vec3 p = vec3(rng.next(), rng.next(), rng.next()) * r;
        if (i % 10 == 0) p.x = r * (i % 20 == 0 ? 1.02f : 0.98f);
        const vec3 n = glm::normalize(vec3(rng.next(), rng.next(), rng.next()) - 0.5f);
        vec3 d = glm::normalize(vec3(rng.next(), rng.next(), rng.next()) - 0.5f);
        if (glm::dot(d, n) < 0.0f) d = -d;
        q[i] = ConeQuery{p + 2.0f * n, d, ConeSurface{p, n}};
    }
    return q;
}

float relativeDifference(float a, float b) {
    return std::abs(a - b) / std::max(1.0f, std::abs(b));
}

float largestDifference(const ConeResult& a, const ConeResult& b) {
    float d =
            std::max(relativeDifference(a.opacity, b.opacity), relativeDifference(a.occlusion, b.occlusion));
    for (int c = 0; c < 3; ++c)
        d = std::max({d, relativeDifference(a.radiance[c], b.radiance[c]),
                      relativeDifference(a.emission[c], b.emission[c])});
    return d;
}

// The lanes (AVX2's eight and AVX-512's sixteen) against traceCone, cone by cone, for the diffuse
// aperture (60°) and a narrow one, the square-root and the power opacity corrections (step
// factors ½ and 0.7), a maximum distance that ends cones early, both filterings, and batches of
// 1, 7, 17 and 1003 cones (lanes left empty, a group partly filled, lanes refilled). Tolerance 1e-5 relative
// to max(1, |value|) for all but 1 % of the cones: the lanes' log2 and power are polynomials a few ulps from
// log2f and powf, and a march adds ~10–40 lookups (at most 3.6e-7 today); the 1 % are cones where a
// rounding difference could move the transmittance across the march's 0.01 cut-off, one sample more or less,
// whose difference is then at most that sample's share (< 0.01 of the cone's value, the second bound; none
// today).
void expectLanesEqualTraceCone(SimdPath path) {
    // R = 32: the top levels' table holds every level; R = 128: the descent goes on below it.
    for (const auto& [resolution, anisotropic] :
         {std::pair{32, true}, std::pair{32, false}, std::pair{128, true}}) {
        const Octree o = test::litShellOctree(resolution, anisotropic);
        const TopNodes top = topNodes(o);
        for (const float tanHalf : {std::tan(0.5236f), 0.1f}) {
            for (const float stepFactor : {0.5f, 0.7f}) {
                for (const float maxDistance : {0.0f, 12.0f}) {
                    SCOPED_TRACE(testing::Message() << simdPathName(path) << " R " << resolution
                                                    << (anisotropic ? " aniso" : " iso") << " tan " << tanHalf
                                                    << " step " << stepFactor << " max " << maxDistance);
                    ConeOptions co;
                    co.anisotropic = anisotropic;
                    co.stepFactor = stepFactor;
                    co.maxDistance = maxDistance;
                    co.aoFalloff = 0.05f;
                    for (const size_t count : {size_t(1), size_t(7), size_t(17), size_t(1003)}) {
                        const std::vector<ConeQuery> q = randomQueries(o, count, count + 5);
                        std::vector<ConeResult> lanes(count);
                        traceCones(o, top, q, tanHalf, co, lanes, path);
                        size_t off = 0, lit = 0;
                        for (size_t i = 0; i < count; ++i) {
                            const ConeResult want =
                                    traceCone(o, q[i].origin, q[i].dir, tanHalf, co, &q[i].surface);
                            const float d = largestDifference(lanes[i], want);
                            ASSERT_LE(d, 0.01f) << "cone " << i;
                            ASSERT_LE(std::abs(int(lanes[i].samples) - int(want.samples)), 1) << "cone " << i;
                            off += d > 1e-5f;
                            lit += want.radiance.x > 0.0f;
                        }
                        if (count > 100) {
                            EXPECT_GT(lit, count / 4) << "too few cones see light to compare";
                        }
                        EXPECT_LE(off, count / 100) << "cones beyond 1e-5, of " << count;
                    }
                }
            }
        }
    }
}

TEST(ConeBatch, Avx2LanesEqualTraceConeWithinRounding) {
    if (detectedSimdPath() < SimdPath::kAvx2) GTEST_SKIP() << "this CPU has no AVX2";
    expectLanesEqualTraceCone(SimdPath::kAvx2);
}

TEST(ConeBatch, Avx512LanesEqualTraceConeWithinRounding) {
    if (detectedSimdPath() < SimdPath::kAvx512) GTEST_SKIP() << "this CPU has no AVX-512";
    expectLanesEqualTraceCone(SimdPath::kAvx512);
}

// topNodes: each entry is the node a descent from the root finds for that cell of its level's grid
// (kNull where the descent meets empty space first).
TEST(ConeBatch, TopNodesAreTheDescentsNodes) {
    const Octree o = test::litShellOctree(64, true);
    const TopNodes top = topNodes(o);
    ASSERT_EQ(top.depth, std::min(TopNodes::kMaxDepth, o.leafLevel));
    size_t start = 0, present = 0;
    for (int k = 0; k <= top.depth; ++k) {
        const int side = 1 << k;
        for (int z = 0; z < side; ++z)
            for (int y = 0; y < side; ++y)
                for (int x = 0; x < side; ++x) {
                    uint32_t n = 0;
                    for (int l = 0; l < k && n != svo::kNull; ++l) {
                        const int bit = k - 1 - l;
                        n = o.nodes[n].children == svo::kNull
                                    ? svo::kNull
                                    : o.nodes[n].children +
                                              svo::childIndex((x >> bit) & 1, (y >> bit) & 1, (z >> bit) & 1);
                    }
                    ASSERT_EQ(top.nodes[start + size_t(x + side * (y + side * z))], n)
                            << k << ": " << x << " " << y << " " << z;
                    present += n != svo::kNull;
                }
        start += size_t(side) * size_t(side) * size_t(side);
    }
    EXPECT_EQ(start, top.nodes.size());
    EXPECT_GT(present, 1000u);
    EXPECT_LT(present, top.nodes.size());  // some empty space on some level
}

// An empty batch does nothing; the scalar path is traceCone itself, bit for bit.
TEST(ConeBatch, ScalarPathIsTraceCone) {
    const Octree o = test::litShellOctree(16, true);
    ConeOptions co;
    co.anisotropic = true;
    const TopNodes top = topNodes(o);
    traceCones(o, top, {}, 0.5f, co, {}, SimdPath::kScalar);
    traceCones(o, top, {}, 0.5f, co, {}, detectedSimdPath());
    const std::vector<ConeQuery> q = randomQueries(o, 50, 3);
    std::vector<ConeResult> got(q.size());
    traceCones(o, top, q, 0.5f, co, got, SimdPath::kScalar);
    for (size_t i = 0; i < q.size(); ++i) {
        const ConeResult want = traceCone(o, q[i].origin, q[i].dir, 0.5f, co, &q[i].surface);
        EXPECT_EQ(got[i].radiance, want.radiance);
        EXPECT_EQ(got[i].opacity, want.opacity);
        EXPECT_EQ(got[i].samples, want.samples);
    }
}

}  // namespace
}  // namespace vct
