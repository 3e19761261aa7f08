// The inner levels (filter/mipmap.h): isotropic tent filtering and the anisotropic directional
// values, against the dense pyramid of reference.h and against values derived by hand (see
// docs/octree.md, "Anisotropic values").
#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>

#include <gtest/gtest.h>

#include "octree/reference.h"
#include "vct/core/rng.h"
#include "vct/filter/mipmap.h"

namespace vct {
namespace {

using svo::kNull;
using test::Attributes;
using test::Directional;

struct Case {
    int resolution;
    uint64_t seed;
    float density;
};
constexpr Case kCases[] = {{16, 11, 0.05f}, {16, 12, 0.3f}, {32, 13, 0.02f}, {32, 14, 0.1f}};

std::string caseName(const Case& c) {
    return "R=" + std::to_string(c.resolution) + " seed=" + std::to_string(c.seed);
}

// Every stored inner sample (isotropic and all 6 directional values) equals the dense pyramid at
// its global lattice index, within test::storedTolerance: one half rounding per level from the
// leaves up (the pools store halves), relative to max(1, |value|).
TEST(OctreeFilter, InnerBricksEqualTheDensePyramid) {
    for (const Case& tc : kCases) {
        SCOPED_TRACE(caseName(tc));
        const Voxelization v =
                test::makeVoxelization(tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
        const Octree o = test::buildTestOctree(v);
        const test::DensePyramid dense = test::buildDensePyramid(v);
        for (int level = 0; level < o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            size_t nonzero = 0;
            const float tol = test::storedTolerance(o.leafLevel, level);
            test::forEachBrickSample(o, level, [&](uint32_t node, uint32_t brick, uint32_t offset, ivec3 g) {
                const Attributes got = test::brickSample(o, brick, offset);
                ASSERT_LE(test::maxRelativeDifference(got, dense.iso[size_t(level)].at(g)), tol)
                        << "node " << node << " offset " << offset;
                nonzero += got.opacity > 0.0f;
                for (uint32_t f = 0; f < svo::kFaces; ++f)
                    ASSERT_LE(test::maxRelativeDifference(test::directionalSample(o, brick, f, offset),
                                                          dense.dir[size_t(level)][f].at(g)),
                              tol)
                            << "node " << node << " offset " << offset << " face " << f;
            });
            EXPECT_GT(nonzero, 0u);
        }
    }
}

// Light injection: writeLeafRadiance fills the leaves' radiance and light direction with the
// same box filter, and filtering again carries them (and the directional radiance) up the
// levels. Same reference and tolerance as above. With every cell lit, and with a few lit cells
// among dark ones, as a light leaves most of a scene: the write leaves out the tiles whose cells
// and shell are dark (their bricks hold zeros), which must be those and only those (it fails
// when a tile's own cells are not all read: checked with a leaf's cell run cut to one cell).
TEST(OctreeFilter, InjectedRadianceFollowsTheSameFilters) {
    for (const float litFraction : {1.0f, 0.003f}) {
        SCOPED_TRACE("lit fraction " + std::to_string(litFraction));
        // A few lit cells, apart, among dense ones: leaves of several cells, most tiles dark.
        const Voxelization v =
                test::makeVoxelization(32, test::randomCells(32, 15, litFraction < 1.0f ? 0.4f : 0.05f));
        Octree o = test::buildTestOctree(v);
        Rng rng(15, 4);
        std::vector<CellLight> light(v.cells.size());
        for (size_t i = 0; i < light.size(); ++i) {
            const float a = v.cells[i].opacity;
            light[i].radiance = a * 3.0f * vec3(rng.next(), rng.next(), rng.next());
            light[i].lightDir =
                    a * glm::normalize(vec3(rng.next() - 0.5f, rng.next() - 0.5f, rng.next() + 0.1f));
            if (rng.next() >= litFraction) light[i] = CellLight{};
        }
        writeLeafRadiance(o, v, light);
        filterOctree(o);
        const test::DensePyramid dense = test::buildDensePyramid(v, &light);
        for (int level = 0; level <= o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            const float tol = test::storedTolerance(o.leafLevel, level);
            size_t lit = 0;
            test::forEachBrickSample(o, level, [&](uint32_t node, uint32_t brick, uint32_t offset, ivec3 g) {
                const Attributes got = test::brickSample(o, brick, offset);
                ASSERT_LE(test::maxRelativeDifference(got, dense.iso[size_t(level)].at(g)), tol)
                        << "node " << node << " offset " << offset;
                lit += got.radiance != vec3(0.0f);
                if (level == o.leafLevel) return;
                for (uint32_t f = 0; f < svo::kFaces; ++f)
                    ASSERT_LE(test::maxRelativeDifference(test::directionalSample(o, brick, f, offset),
                                                          dense.dir[size_t(level)][f].at(g)),
                              tol)
                            << "node " << node << " offset " << offset << " face " << f;
            });
            EXPECT_GT(lit, 0u);
        }
    }
}

// What the bricks leave out is zero. The dense pyramid's sample g of level L is nonzero only if
// some node of level L whose closed box contains g holds data: by induction, a leaf corner is
// the mean of the cells around it, and each such cell lies in a leaf containing the corner; an
// inner sample is the tent of the child lattice within one child spacing of it, and a nonzero
// child sample there lies in a child with data whose parent (with data) contains the sample.
// So every nonzero sample is stored in some brick, brickless nodes' interior samples (1,1,1) are
// exactly zero, while their face, edge and corner samples can be nonzero (shared with a
// neighbour that has a brick). Exact comparison: zero is the sum of zeros.
TEST(OctreeFilter, DenseSamplesHeldByNoBrickAreZero) {
    for (const Case& tc : kCases) {
        SCOPED_TRACE(caseName(tc));
        const Voxelization v =
                test::makeVoxelization(tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
        const Octree o = test::buildTestOctree(v);
        const test::DensePyramid dense = test::buildDensePyramid(v);
        for (int level = 0; level <= o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            const test::Lattice<Attributes>& lattice = dense.iso[size_t(level)];
            size_t unheld = 0, brickless = 0;
            for (int z = 0; z <= lattice.n; ++z)
                for (int y = 0; y <= lattice.n; ++y)
                    for (int x = 0; x <= lattice.n; ++x) {
                        const ivec3 g(x, y, z);
                        uint32_t brick, offset;
                        if (test::findBrickSample(o, level, g, brick, offset)) continue;
                        ++unheld;
                        ASSERT_TRUE(test::isZero(lattice.at(g))) << g.x << "," << g.y << "," << g.z;
                        if (level == o.leafLevel) continue;
                        for (uint32_t f = 0; f < svo::kFaces; ++f) {
                            ASSERT_EQ(dense.dir[size_t(level)][f].at(g).opacity, 0.0f);
                        }
                    }
            // The centre sample of every brickless node (existing or not) is zero.
            const int n = 1 << level;
            for (int z = 0; z < n; ++z)
                for (int y = 0; y < n; ++y)
                    for (int x = 0; x < n; ++x) {
                        const uint32_t node = o.findNode(level, ivec3(x, y, z));
                        if (node != kNull && o.nodes[node].brick != kNull) continue;
                        ++brickless;
                        ASSERT_TRUE(test::isZero(lattice.at(2 * ivec3(x, y, z) + 1)));
                    }
            // The sparse cases have empty space on the fine levels (the dense ones need not).
            if (level == o.leafLevel && tc.density <= 0.05f) {
                EXPECT_GT(unheld, 0u);
                EXPECT_GT(brickless, 0u);
            }
        }
    }
}

// A solid block of cells of opacity 1 and one colour: every sample whose filter support lies in
// the block equals the constant. The support of a level-L sample at cell position X (spacing h)
// is the cells [X − h, X + h) per axis: a leaf corner reads the cells [X − 1, X + 1), and each
// level adds its child spacing h/2 on both sides, 1 + 1 + 2 + … + h/2 = h. The constant is the
// stored one, rounded to half (core/half.h) once on the leaves; above, the weights are dyadic and
// sum to exactly 1, so the weighted sums of equal halves are exact and round back to the same
// half. Tolerance 1e-6 relative.
TEST(OctreeFilter, SolidBlockInteriorIsTheConstantAtEveryLevel) {
    const vec3 albedo(0.2f, 0.5f, 0.8f), normal(0.0f, 1.0f, 0.0f), emission(1.5f, 0.25f, 0.0f);
    struct Block {
        int resolution, lo, hi;
    };
    for (const Block blk : {Block{16, 0, 16}, Block{16, 4, 12}, Block{32, 2, 30}}) {
        SCOPED_TRACE("R=" + std::to_string(blk.resolution) + " block [" + std::to_string(blk.lo) + ", " +
                     std::to_string(blk.hi) + ")");
        std::vector<VoxelCell> cells;
        for (int z = blk.lo; z < blk.hi; ++z)
            for (int y = blk.lo; y < blk.hi; ++y)
                for (int x = blk.lo; x < blk.hi; ++x)
                    cells.push_back(test::makeCell(ivec3(x, y, z), 1.0f, albedo, normal, emission));
        const Voxelization v = test::makeVoxelization(blk.resolution, std::move(cells));
        const Octree o = test::buildTestOctree(v);
        const vec3 storedAlbedo = Half3(albedo), storedEmission = Half3(emission);
        const Attributes want{1.0f, storedAlbedo, normal, storedEmission, vec3(0.0f), vec3(0.0f)};
        const Directional wantDir{1.0f, storedAlbedo, storedEmission, vec3(0.0f)};
        for (int level = 0; level <= o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            const int h = int(test::spacing(blk.resolution, level));
            size_t interior = 0;
            test::forEachBrickSample(o, level, [&](uint32_t, uint32_t brick, uint32_t offset, ivec3 g) {
                const ivec3 x = g * h;
                if (glm::any(glm::lessThan(x - h, ivec3(blk.lo))) ||
                    glm::any(glm::greaterThan(x + h, ivec3(blk.hi))))
                    return;
                ++interior;
                ASSERT_LE(test::maxRelativeDifference(test::brickSample(o, brick, offset), want), 1e-6f);
                if (level == o.leafLevel) return;
                for (uint32_t f = 0; f < svo::kFaces; ++f)
                    ASSERT_LE(test::maxRelativeDifference(test::directionalSample(o, brick, f, offset),
                                                          wantDir),
                              1e-6f)
                            << "face " << f;
            });
            // Every level has interior samples, except the root for the smaller blocks.
            if (level > 0 || blk.hi - blk.lo == blk.resolution) {
                EXPECT_GT(interior, 0u);
            }
        }
    }
}

// The tent conserves the total. With V_L the level-L lattice (zero outside [0, 2^(L+1)]³) and
// V_L[K] = Σ_d w(d) V_{L+1}[2K + d], each fine sample g receives total weight 1/2 per axis from
// the coarse samples (g even: only K = g/2, weight 1/2; g odd: K = (g ± 1)/2, 1/4 each), and
// every such K lies in the coarse lattice, so Σ_K V_L[K] = (1/8) Σ_g V_{L+1}[g] with no border
// term; as h_L = 2 h_{L+1}, Σ V_L · h_L³ is the same on every level. It equals Σ over the cells
// (cell volume 1), since each cell gives 1/8 of its value to each of its 8 corners. This sum ×
// h³ is the integral of the trilinear (hat-function) reconstruction of the zero-extended lattice.
// The sums here run over the unique global samples stored in the bricks (all the nonzero ones,
// see DenseSamplesHeldByNoBrickAreZero). Tolerance relative, test::storedTolerance: every stored
// value (all are ≥ 0) is within one half rounding per level of its exact value, so their sum is.
TEST(OctreeFilter, TentConservesTheTotalOfPremultipliedValues) {
    for (const Case& tc : kCases) {
        SCOPED_TRACE(caseName(tc));
        const Voxelization v =
                test::makeVoxelization(tc.resolution, test::randomCells(tc.resolution, tc.seed, tc.density));
        const Octree o = test::buildTestOctree(v);
        double cellOpacity = 0.0;
        glm::dvec3 cellColor(0.0), cellEmission(0.0);
        for (const VoxelCell& c : v.cells) {
            cellOpacity += c.opacity;
            cellColor += glm::dvec3(c.color);
            cellEmission += glm::dvec3(c.emission);
        }
        for (int level = 0; level <= o.leafLevel; ++level) {
            SCOPED_TRACE("level " + std::to_string(level));
            const double h = test::spacing(tc.resolution, level), volume = h * h * h;
            const int n = 2 << level;
            std::unordered_set<uint64_t> seen;
            double opacity = 0.0;
            glm::dvec3 color(0.0), emission(0.0);
            test::forEachBrickSample(o, level, [&](uint32_t, uint32_t brick, uint32_t offset, ivec3 g) {
                if (!seen.insert(uint64_t(g.x) +
                                 uint64_t(n + 1) * (uint64_t(g.y) + uint64_t(n + 1) * uint64_t(g.z)))
                             .second)
                    return;
                const Attributes a = test::brickSample(o, brick, offset);
                opacity += a.opacity * volume;
                color += glm::dvec3(a.color) * volume;
                emission += glm::dvec3(a.emission) * volume;
            });
            const double tol = test::storedTolerance(o.leafLevel, level);
            EXPECT_NEAR(opacity, cellOpacity, tol * cellOpacity);
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(color[c], cellColor[c], tol * cellColor[c]);
                EXPECT_NEAR(emission[c], cellEmission[c], tol * cellEmission[c] + 1e-9);
            }
        }
    }
}

// The stored values of level-L lattice sample g (which must be held by some brick).
struct Stored {
    Attributes iso;
    Directional dir[svo::kFaces];
};
Stored stored(const Octree& o, int level, ivec3 g) {
    uint32_t brick = kNull, offset = 0;
    EXPECT_TRUE(test::findBrickSample(o, level, g, brick, offset)) << g.x << "," << g.y << "," << g.z;
    Stored s;
    if (brick == kNull) return s;
    s.iso = test::brickSample(o, brick, offset);
    for (uint32_t f = 0; f < svo::kFaces; ++f) s.dir[f] = test::directionalSample(o, brick, f, offset);
    return s;
}

// The values derived in docs/octree.md ("Anisotropic values"). Tolerance 2⁻¹⁰: the values (all
// below 2) are stored as halves, rounded on level 2 and again on level 1 from level 2's stored
// values, each rounding within half an ulp, 2⁻¹¹ (the leaves' ½ and 1 are exact).
constexpr float kTol = 1.0f / 1024.0f;

void expectDir(const Directional& got, float opacity, vec3 color, const char* what) {
    EXPECT_NEAR(got.opacity, opacity, kTol) << what;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got.color[c], color[c], kTol) << what << " colour " << c;
    EXPECT_EQ(got.emission, vec3(0.0f)) << what;
}

// Two opaque one-cell layers, x = 8 red and x = 9 green, filling y and z, at R = 16. Leaf corners
// (spacing 1): x = 8: α ½, colour (½,0,0); x = 9: α 1, colour (½,½,0); x = 10: α ½, colour
// (0,½,0); all other x: 0. First inner level (level 2, spacing 2), samples away from the y/z
// borders: at x = 8 the layers are the corners 7, 8, 9; at x = 10 the corners 9, 10, 11.
TEST(OctreeAnisotropic, TwoColouredOpaqueLayers) {
    std::vector<VoxelCell> cells = test::slabCells(16, 8, 9, 1.0f, vec3(1, 0, 0));
    for (const VoxelCell& c : test::slabCells(16, 9, 10, 1.0f, vec3(0, 1, 0))) cells.push_back(c);
    const Octree o = test::buildTestOctree(test::makeVoxelization(16, std::move(cells)));
    ASSERT_EQ(o.leafLevel, 3);
    for (int ky = 1; ky <= 7; ++ky)
        for (int kz = 1; kz <= 7; ++kz) {
            SCOPED_TRACE("ky=" + std::to_string(ky) + " kz=" + std::to_string(kz));
            // x = 8. +X: the corner-8 layer (thickness 1) takes ½ of red and leaves ½, the opaque
            // corner-9 layer takes the rest: (¾, ¼, 0), opacity 1. −X: the opaque corner-9 layer
            // comes first and hides everything: (½, ½, 0). Across (±Y, ±Z): each layer is the
            // x-tent ¼·0 + ½·layer8 + ¼·layer9: α ½, colour (⅜, ⅛, 0); three such layers of
            // thickness ½, 1, ½ give 1 − (½)^½·½·(½)^½ = ¾, and the colour follows: ¾/½ × (⅜, ⅛, 0).
            // Isotropic: the 3D tent = the x-tent.
            const Stored a = stored(o, 2, ivec3(4, ky, kz));
            expectDir(a.dir[svo::kPosX], 1.0f, vec3(0.75f, 0.25f, 0.0f), "x=8 +X");
            expectDir(a.dir[svo::kNegX], 1.0f, vec3(0.5f, 0.5f, 0.0f), "x=8 -X");
            for (uint32_t f : {svo::kNegY, svo::kPosY, svo::kNegZ, svo::kPosZ})
                expectDir(a.dir[f], 0.75f, vec3(0.5625f, 0.1875f, 0.0f), "x=8 across");
            EXPECT_NEAR(a.iso.opacity, 0.5f, kTol);
            EXPECT_NEAR(a.iso.color.x, 0.375f, kTol);
            EXPECT_NEAR(a.iso.color.y, 0.125f, kTol);
            EXPECT_NEAR(a.iso.normal.x, 0.5f, kTol);  // opacity × the normal (1, 0, 0)

            // x = 10, the mirror image: +X sees the opaque corner 9 first, −X half of green first.
            const Stored b = stored(o, 2, ivec3(5, ky, kz));
            expectDir(b.dir[svo::kPosX], 1.0f, vec3(0.5f, 0.5f, 0.0f), "x=10 +X");
            expectDir(b.dir[svo::kNegX], 1.0f, vec3(0.25f, 0.75f, 0.0f), "x=10 -X");
            for (uint32_t f : {svo::kNegY, svo::kPosY, svo::kNegZ, svo::kPosZ})
                expectDir(b.dir[f], 0.75f, vec3(0.1875f, 0.5625f, 0.0f), "x=10 across");
            EXPECT_NEAR(b.iso.opacity, 0.5f, kTol);
            EXPECT_NEAR(b.iso.color.x, 0.125f, kTol);
            EXPECT_NEAR(b.iso.color.y, 0.375f, kTol);

            // x = 6 and x = 12: the layers (corners 5–7, 11–13) are empty.
            for (const int kx : {3, 6}) {
                uint32_t brick, offset;
                if (!test::findBrickSample(o, 2, ivec3(kx, ky, kz), brick, offset)) continue;
                EXPECT_TRUE(test::isZero(test::brickSample(o, brick, offset)));
                for (uint32_t f = 0; f < svo::kFaces; ++f)
                    expectDir(test::directionalSample(o, brick, f, offset), 0.0f, vec3(0.0f), "empty");
            }
        }
}

// A thick slab, x ∈ [4, 12), of opacity ½ and albedo c, filling y and z, at R = 16. Leaf corners:
// x = 4 and 12: α ¼ (half the cells around them); x = 5 … 11: α ½; outside 0. The albedo is one
// colour, so every colour is opacity × c.
TEST(OctreeAnisotropic, ThickHalfOpaqueSlab) {
    const vec3 c(0.8f, 0.6f, 0.4f);
    const Octree o = test::buildTestOctree(test::makeVoxelization(16, test::slabCells(16, 4, 12, 0.5f, c)));
    const float sqrtHalf = std::sqrt(0.5f);
    const auto all = [&](const Stored& s, float opacity, const char* what) {
        for (uint32_t f = 0; f < svo::kFaces; ++f) expectDir(s.dir[f], opacity, opacity * c, what);
    };
    const auto along = [&](const Stored& s, float alongX, float across, const char* what) {
        expectDir(s.dir[svo::kNegX], alongX, alongX * c, what);
        expectDir(s.dir[svo::kPosX], alongX, alongX * c, what);
        for (uint32_t f : {svo::kNegY, svo::kPosY, svo::kNegZ, svo::kPosZ})
            expectDir(s.dir[f], across, across * c, what);
    };
    for (int ky = 1; ky <= 7; ++ky)
        for (int kz = 1; kz <= 7; ++kz) {
            SCOPED_TRACE("level 2, ky=" + std::to_string(ky) + " kz=" + std::to_string(kz));
            // Level 2, x = 8: three layers of α ½, thickness ½, 1, ½: 1 − (½)^½·½·(½)^½ = ¾ in
            // every direction — the opacity of 2 cells of a medium of ½ per cell, 1 − ½².
            const Stored inside = stored(o, 2, ivec3(4, ky, kz));
            all(inside, 0.75f, "x=8");
            EXPECT_NEAR(inside.iso.opacity, 0.5f, kTol);
            // Level 2, x = 4: along x the layers are the corners 3 (0), 4 (¼, thickness 1) and
            // 5 (½, thickness ½): 1 − ¾·(½)^½. Across, each layer is ¼·0 + ½·¼ + ¼·½ = ¼, three
            // of them: 1 − (¾)^½·¾·(¾)^½ = 1 − ¾². Isotropic: ¼.
            const Stored face = stored(o, 2, ivec3(2, ky, kz));
            along(face, 1.0f - 0.75f * sqrtHalf, 1.0f - 0.75f * 0.75f, "x=4");
            EXPECT_NEAR(face.iso.opacity, 0.25f, kTol);
            EXPECT_NEAR(face.iso.color.x, 0.25f * c.x, kTol);
        }
    for (int ky = 1; ky <= 3; ++ky)
        for (int kz = 1; kz <= 3; ++kz) {
            SCOPED_TRACE("level 1, ky=" + std::to_string(ky) + " kz=" + std::to_string(kz));
            // Level 1 (spacing 4) composites the level-2 directional values. x = 8: layers x = 6,
            // 8, 10 all ¾ (as x = 8 above): 1 − (¼)^½·¼·(¼)^½ = 1 − ½⁴, four cells of ½.
            const Stored inside = stored(o, 1, ivec3(2, ky, kz));
            all(inside, 0.9375f, "x=8");
            EXPECT_NEAR(inside.iso.opacity, 0.5f, kTol);
            // x = 4: along x the layers are level-2 x = 2 (0), x = 4 (1 − ¾·(½)^½, thickness 1)
            // and x = 6 (¾, thickness ½ → ½); across, each layer is the x-tent of the level-2
            // across values ¼·0 + ½·(1 − ¾²) + ¼·¾ = 0.40625, three of them: 1 − 0.59375².
            const Stored face = stored(o, 1, ivec3(1, ky, kz));
            along(face, 1.0f - 0.5f * (0.75f * sqrtHalf), 1.0f - 0.59375f * 0.59375f, "x=4");
        }
}

// Filtering again reproduces the inner levels bit for bit (exact): they depend only on the
// leaves and on the level below, never on what the inner bricks held before.
TEST(OctreeFilter, FilteringAgainGivesTheSameValues) {
    const Voxelization v = test::makeVoxelization(16, test::randomCells(16, 21, 0.2f));
    Octree o = test::buildTestOctree(v);
    const BrickPool before = o.bricks;
    const DirectionalPool dirBefore = o.directional;
    filterOctree(o);
    EXPECT_EQ(o.bricks.surface, before.surface);
    EXPECT_EQ(o.bricks.light, before.light);
    EXPECT_EQ(o.bricks.color, before.color);
    EXPECT_EQ(o.directional.opacityRadiance, dirBefore.opacityRadiance);
    EXPECT_EQ(o.directional.color, dirBefore.color);
    EXPECT_EQ(o.directional.emission, dirBefore.emission);
}

// Random light on the cells (premultiplied by their opacity), scaled by `scale`.
std::vector<CellLight> randomLight(const Voxelization& v, uint64_t seed, float scale = 1.0f) {
    Rng rng(seed, 4);
    std::vector<CellLight> light(v.cells.size());
    for (size_t i = 0; i < light.size(); ++i) {
        const float a = v.cells[i].opacity;
        light[i].radiance = a * scale * vec3(rng.next(), rng.next(), rng.next());
        light[i].lightDir = a * glm::normalize(vec3(rng.next() - 0.5f, rng.next() - 0.5f, rng.next() + 0.1f));
    }
    return light;
}

// After light injection only the light needs filtering: the light-only pass gives the same bits
// as filtering everything (the same sums in the same order; exact comparison), and leaves the
// geometry alone.
TEST(OctreeFilter, LightOnlyFilterEqualsTheFullFilter) {
    for (bool aniso : {true, false}) {
        const Voxelization v = test::makeVoxelization(32, test::randomCells(32, 31, 0.05f));
        Octree full = test::buildTestOctree(v, aniso);
        Octree light = full;
        const std::vector<CellLight> l = randomLight(v, 32);
        writeLeafRadiance(full, v, l);
        filterOctree(full);
        writeLeafRadiance(light, v, l);
        filterOctree(light, FilterAttributes::Light);
        test::expectSamePools(full, light);
    }
}

// A frame whose light changed in one corner: only the leaves whose cells' light changed are
// rewritten (writeLeafRadiance with the previous light) and only their ancestors and those
// ancestors' neighbours are re-filtered; the octree equals (exactly) one filtered from scratch,
// with far fewer nodes touched.
TEST(OctreeFilter, RefilteringTheChangedNodesEqualsFilteringEverything) {
    for (bool aniso : {true, false}) {
        SCOPED_TRACE(aniso ? "aniso" : "iso");
        const Voxelization v = test::makeVoxelization(32, test::randomCells(32, 41, 0.1f));
        Octree o = test::buildTestOctree(v, aniso);
        const std::vector<CellLight> before = randomLight(v, 42);
        writeLeafRadiance(o, v, before);
        filterOctree(o, FilterAttributes::Light);
        // The light changes in the cells with x, y, z < 8 (1/64 of the region).
        std::vector<CellLight> after = before;
        size_t changedCells = 0;
        for (size_t i = 0; i < v.cells.size(); ++i) {
            const ivec3 c = mortonDecode(v.cells[i].morton);
            if (c.x < 8 && c.y < 8 && c.z < 8) after[i].radiance *= 2.0f, ++changedCells;
        }
        ASSERT_GT(changedCells, 10u);
        std::vector<uint8_t> changed(o.nodes.size(), 0);
        writeLeafRadiance(o, v, after, &before, &changed);
        const uint32_t leaves =
                uint32_t(std::count(changed.begin() + o.levelStart[size_t(o.leafLevel)], changed.end(), 1));
        const uint32_t inner = refilterChanged(o, changed, FilterAttributes::Light);

        Octree scratch = test::buildTestOctree(v, aniso);
        writeLeafRadiance(scratch, v, after);
        filterOctree(scratch, FilterAttributes::Light);
        test::expectSamePools(o, scratch);

        uint32_t innerBricks = 0, leafBricks = 0;
        for (int level = 0; level <= o.leafLevel; ++level)
            for (uint32_t n = o.levelStart[size_t(level)]; n < o.levelStart[size_t(level) + 1]; ++n)
                if (o.nodes[n].brick != kNull) (level == o.leafLevel ? leafBricks : innerBricks) += 1;
        // The changed corner holds 1/64 of the region; with the one-leaf shell of the leaf box
        // filter and the neighbours of every ancestor, well under half of the tree is touched.
        EXPECT_LT(leaves, leafBricks / 4) << "leaves rewritten, of " << leafBricks;
        EXPECT_LT(inner, innerBricks / 2) << "inner nodes re-filtered, of " << innerBricks;
        EXPECT_GT(leaves, 0u);
        // Nothing changed: nothing to do.
        std::fill(changed.begin(), changed.end(), 0);
        writeLeafRadiance(o, v, after, &after, &changed);
        EXPECT_EQ(std::count(changed.begin(), changed.end(), 1), 0);
        EXPECT_EQ(refilterChanged(o, changed, FilterAttributes::Light), 0u);
    }
}

// BrickPool::lit's contract: a brick flagged dark holds zero light at every sample (radiance,
// light direction, and on inner bricks every face's radiance). Returns how many are so flagged.
size_t expectDarkBricksHoldZeros(const Octree& o) {
    size_t dark = 0;
    for (uint32_t brick = 0; brick < o.bricks.count; ++brick) {
        if (o.bricks.lit[brick]) continue;
        ++dark;
        for (uint32_t k = 0; k < uint32_t(svo::kBrickSamples); ++k) {
            const size_t s = svo::brickSampleIndex(brick, k);
            EXPECT_EQ(vec3(o.bricks.light[s].radiance), vec3(0.0f)) << "brick " << brick;
            EXPECT_EQ(vec3(o.bricks.surface[s].lightDir), vec3(0.0f)) << "brick " << brick;
            if (brick >= o.directional.count) continue;
            for (uint32_t f = 0; f < svo::kFaces; ++f)
                EXPECT_EQ(vec3(o.directional.opacityRadiance[svo::directionalIndex(brick, f, k)].radiance),
                          vec3(0.0f))
                        << "brick " << brick << " face " << f;
        }
    }
    return dark;
}

// A light pass leaves the bricks whose inputs are all dark as they are where they hold zeros
// already (BrickPool::lit): a light that darkens half of the cells, then lights them again, gives
// the same bits (and flags) as writing and filtering that light into a fresh octree, through the
// full pass and through the changed nodes' one; and the dark bricks hold zeros throughout.
TEST(OctreeFilter, DarkBricksKeptAsTheyAreEqualFilteringThemAnew) {
    for (bool aniso : {true, false}) {
        SCOPED_TRACE(aniso ? "aniso" : "iso");
        const Voxelization v = test::makeVoxelization(32, test::randomCells(32, 51, 0.1f));
        Octree o = test::buildTestOctree(v, aniso);
        EXPECT_EQ(expectDarkBricksHoldZeros(o), o.bricks.count);  // no light yet
        const std::vector<CellLight> lit = randomLight(v, 52);
        std::vector<CellLight> half = randomLight(v, 53);
        for (size_t i = 0; i < v.cells.size(); ++i)
            if (mortonDecode(v.cells[i].morton).x < 16) half[i] = CellLight{};
        const auto fresh = [&](const std::vector<CellLight>& light) {
            Octree scratch = test::buildTestOctree(v, aniso);
            writeLeafRadiance(scratch, v, light);
            filterOctree(scratch, FilterAttributes::Light);
            return scratch;
        };

        writeLeafRadiance(o, v, lit);
        filterOctree(o, FilterAttributes::Light);
        EXPECT_LT(expectDarkBricksHoldZeros(o), o.bricks.count / 20);  // empty bricks only
        writeLeafRadiance(o, v, half);  // lit → dark: the dark half's bricks get zeros
        filterOctree(o, FilterAttributes::Light);
        test::expectSamePools(o, fresh(half));
        // The dark half (x < 16 of 32, less the one-cell shell of the leaf filter and the
        // inner levels' reach across x = 16) holds over a third of the bricks.
        EXPECT_GT(expectDarkBricksHoldZeros(o), o.bricks.count / 3);
        writeLeafRadiance(o, v, half);  // dark → dark: kept as they are
        filterOctree(o, FilterAttributes::Light);
        test::expectSamePools(o, fresh(half));

        std::vector<uint8_t> changed(o.nodes.size(), 0);  // dark → lit, the changed nodes only
        writeLeafRadiance(o, v, lit, &half, &changed);
        refilterChanged(o, changed, FilterAttributes::Light);
        test::expectSamePools(o, fresh(lit));
        expectDarkBricksHoldZeros(o);
    }
}

}  // namespace
}  // namespace vct
