// Tests of the voxelizer (src/vct/voxelize, paper §4.1): Morton codes, the voxel region, the
// exact overlap and clipped-area functions against an independent brute force, coverage and the
// half-open rule, merging of fragments, alpha masks, material evaluation and determinism.
//
// Most tests use a grid with origin 0 and size R, so that h = 1 and voxel coordinates are world
// coordinates exactly ((w − 0) · 1 is exact in float).
#include "vct/voxelize/voxelize.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>

#include "support/test_scenes.h"

namespace vct {
namespace {

using Triangle = std::array<vec3, 3>;

VoxelGrid unitGrid(int resolution) {
    VoxelGrid grid;
    grid.origin = vec3(0.0f);
    grid.size = float(resolution);
    grid.resolution = resolution;
    return grid;
}

/// One mesh of the given triangles, all with material `material` (default: albedo 0.8).
Scene sceneOf(const std::vector<Triangle>& triangles, const Material& material = Material{}) {
    Scene scene;
    scene.materials.push_back(material);
    Mesh mesh;
    mesh.name = "test";
    for (const Triangle& t : triangles) {
        for (const vec3& p : t) {
            mesh.indices.push_back(uint32_t(mesh.positions.size()));
            mesh.positions.push_back(p);
        }
        mesh.materialIds.push_back(0);
    }
    scene.meshes.push_back(std::move(mesh));
    return scene;
}

const VoxelCell* findCell(const Voxelization& v, ivec3 cell) {
    const uint32_t code = mortonEncode(uint32_t(cell.x), uint32_t(cell.y), uint32_t(cell.z));
    const auto it = std::lower_bound(v.cells.begin(), v.cells.end(), code,
                                     [](const VoxelCell& c, uint32_t m) { return c.morton < m; });
    return it != v.cells.end() && it->morton == code ? &*it : nullptr;
}

std::string str(vec3 v) {
    return fmt::format("({}, {}, {})", v.x, v.y, v.z);
}
std::string str(ivec3 v) {
    return fmt::format("({}, {}, {})", v.x, v.y, v.z);
}
std::string str(const Triangle& t) {
    return str(t[0]) + " " + str(t[1]) + " " + str(t[2]);
}

double triangleArea(const Triangle& t) {
    const glm::dvec3 a(t[0]), b(t[1]), c(t[2]);
    return 0.5 * glm::length(glm::cross(b - a, c - a));
}

// ---- the independent reference -----------------------------------------------------------------
// Sutherland–Hodgman in long double against the 6 planes of the closed cell, written in the
// textbook form (emit the inside vertex, then the crossing) with the area by Newell's formula;
// it shares no code with the implementation.

using LPoint = std::array<long double, 3>;

std::vector<LPoint> referenceClip(const Triangle& t, ivec3 cell) {
    std::vector<LPoint> poly;
    for (const vec3& p : t) poly.push_back({p.x, p.y, p.z});
    for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side < 2; ++side) {
            // Keep s·(p[axis] − bound) ≤ 0: s = −1 keeps p ≥ min face, s = +1 keeps p ≤ max face.
            const long double bound = (long double)cell[axis] + side;
            const long double s = side ? 1.0L : -1.0L;
            std::vector<LPoint> out;
            for (size_t i = 0; i < poly.size(); ++i) {
                const LPoint& a = poly[i];
                const LPoint& b = poly[(i + 1) % poly.size()];
                const long double da = s * (a[size_t(axis)] - bound);
                const long double db = s * (b[size_t(axis)] - bound);
                if (da <= 0) out.push_back(a);
                if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
                    const long double u = da / (da - db);
                    out.push_back(
                            {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2])});
                }
            }
            poly = std::move(out);
            if (poly.empty()) return poly;
        }
    }
    return poly;
}

long double newellArea(const std::vector<LPoint>& poly) {
    long double n[3] = {0, 0, 0};
    for (size_t i = 0; i < poly.size(); ++i) {
        const LPoint& a = poly[i];
        const LPoint& b = poly[(i + 1) % poly.size()];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    return 0.5L * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

enum class Contact {
    None,       // the closed cell and the triangle do not meet
    Touching,   // they meet along an edge or at a point: zero clipped area
    OnMaxFace,  // positive area, all in a max-face plane of the cell: the neighbour's
    Fragment,
};

/// The reference fragment rule: positive clipped area (≥ kMinFragmentArea, the documented zero
/// threshold), and the clipped polygon not lying entirely in one of the cell's max-face planes
/// (such a triangle belongs to the neighbour across that face: half-open cells).
Contact referenceContact(const Triangle& t, ivec3 cell, long double* area) {
    for (int a = 0; a < 3; ++a) {
        // A quick exact reject: the triangle's closed bounds miss the closed cell.
        const float mn = std::min(t[0][a], std::min(t[1][a], t[2][a]));
        const float mx = std::max(t[0][a], std::max(t[1][a], t[2][a]));
        if (mx < float(cell[a]) || mn > float(cell[a] + 1)) return Contact::None;
    }
    const std::vector<LPoint> poly = referenceClip(t, cell);
    if (poly.empty()) return Contact::None;
    *area = poly.size() < 3 ? 0.0L : newellArea(poly);
    if (!(*area >= (long double)kMinFragmentArea)) return Contact::Touching;
    for (int a = 0; a < 3; ++a) {
        const long double face = (long double)cell[a] + 1;
        if (std::all_of(poly.begin(), poly.end(), [&](const LPoint& p) { return p[size_t(a)] == face; }))
            return Contact::OnMaxFace;
    }
    return Contact::Fragment;
}

/// A few thousand triangles of every awkward kind, from a fixed seed: general ones of sizes from
/// 0.05 to 8 cells, ones snapped to half and whole cells (contacts along cell faces, edges and
/// corners), axis-aligned ones on integer planes and between them, an edge on a cell edge line,
/// thin slivers, and degenerate ones (points, segments, repeated vertices). Some reach outside
/// the grid [0, r]³.
std::vector<Triangle> awkwardTriangles(int count, float r, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    std::uniform_real_distribution<float> where(-1.0f, r + 1.0f);
    const float sizes[] = {0.05f, 0.3f, 1.0f, 3.0f, 8.0f};
    auto point = [&] { return vec3(where(rng), where(rng), where(rng)); };
    auto around = [&](vec3 c, float s) { return c + s * vec3(unit(rng), unit(rng), unit(rng)); };
    auto snap = [](vec3 p, float step) { return glm::round(p / step) * step; };
    std::vector<Triangle> out;
    for (int i = 0; i < count; ++i) {
        const float s = sizes[rng() % 5];
        const vec3 c = point();
        Triangle t = {around(c, s), around(c, s), around(c, s)};
        switch (i % 9) {
            case 0:
                break;
            case 1:
                for (vec3& p : t) p = snap(p, 0.5f);
                break;
            case 2:
                for (vec3& p : t) p = snap(p, 1.0f);
                break;
            case 3: {  // in an integer plane: on cell faces
                const int axis = int(rng() % 3);
                const float k = std::round(c[axis]);
                for (vec3& p : t) p[axis] = k;
                if (rng() % 2)
                    for (vec3& p : t) p = snap(p, 0.5f);
                break;
            }
            case 4: {  // axis-aligned between integer planes
                const int axis = int(rng() % 3);
                for (vec3& p : t) p[axis] = c[axis];
                break;
            }
            case 5: {  // an edge on a cell edge line
                const int axis = int(rng() % 3);
                const vec3 line = glm::round(c);
                t[0] = line;
                t[1] = line;
                t[0][axis] = std::round(c[axis] - s);
                t[1][axis] = std::round(c[axis] + s) + 1.0f;
                if (rng() % 2) t[2] = snap(t[2], 0.5f);
                break;
            }
            case 6: {  // a sliver: the third vertex just off the first edge
                const float along = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
                const float off = (rng() % 2) ? 1e-3f : 1e-5f;
                t[2] = glm::mix(t[0], t[1], along) +
                       off * glm::normalize(vec3(unit(rng), unit(rng), unit(rng)));
                break;
            }
            case 7: {  // degenerate; snapped so that the midpoint below is exact
                for (vec3& p : t) p = snap(p, 0.125f);
                switch (rng() % 3) {
                    case 0:
                        t[1] = t[2] = t[0];
                        break;
                    case 1:
                        t[2] = 0.5f * (t[0] + t[1]);
                        break;
                    default:
                        t[2] = t[1];
                        break;
                }
                break;
            }
            default: {  // inside the grid, snapped to quarter cells: many exact contacts
                for (vec3& p : t) p = snap(glm::clamp(p, vec3(0.0f), vec3(r)), 0.25f);
                break;
            }
        }
        out.push_back(t);
    }
    return out;
}

struct Mismatch {
    int count = 0;
    std::string first;
    void add(const std::string& what) {
        if (count++ < 8) first += what + "\n";
    }
};

/// voxelize() of each triangle alone, triangleOverlapsCell ∧ clippedArea > 0, and the reference
/// must give the same cells; voxelize's cell area must be the reference area, its opacity
/// min(1, area).
void compareWithReference(const std::vector<Triangle>& triangles, int r) {
    const VoxelGrid grid = unitGrid(r);
    Mismatch mismatch;
    std::map<Contact, size_t> contacts;
    for (const Triangle& t : triangles) {
        std::map<uint32_t, long double> reference;
        for (int z = 0; z < r; ++z) {
            for (int y = 0; y < r; ++y) {
                for (int x = 0; x < r; ++x) {
                    long double area = 0;
                    const Contact contact = referenceContact(t, ivec3(x, y, z), &area);
                    ++contacts[contact];
                    if (contact == Contact::Fragment)
                        reference[mortonEncode(uint32_t(x), uint32_t(y), uint32_t(z))] = area;
                }
            }
        }

        const Voxelization v = voxelize(sceneOf({t}), grid);
        EXPECT_EQ(v.fragments, v.cells.size()) << str(t);  // one triangle: one fragment per cell
        std::map<uint32_t, VoxelCell> got;
        for (const VoxelCell& c : v.cells) got[c.morton] = c;
        for (const auto& [code, area] : reference) {
            const auto it = got.find(code);
            if (it == got.end()) {
                mismatch.add(fmt::format("missing cell {} (area {}) of {}", str(mortonDecode(code)),
                                         double(area), str(t)));
                continue;
            }
            // Tolerance: the cell's area is the double area rounded to float (≤ 6e-8 relative, areas
            // ≤ √3), against a long double area; 1e-6 is far above both and far below any error.
            const VoxelCell& c = it->second;
            if (std::abs(double(c.area) - double(area)) > 1e-6 || c.opacity != std::min(1.0f, c.area)) {
                mismatch.add(fmt::format("cell {}: opacity {}, area {} vs area {} of {}",
                                         str(mortonDecode(code)), c.opacity, c.area, double(area), str(t)));
            }
        }
        for (const auto& [code, c] : got) {
            if (!reference.count(code))
                mismatch.add(fmt::format("extra cell {} (area {}) of {}", str(mortonDecode(code)), c.area,
                                         str(t)));
        }

        // The exposed predicates, over the triangle's bounds and one cell around (outside them the
        // reference found nothing either: its bounds reject is exact).
        const vec3 mn = glm::min(t[0], glm::min(t[1], t[2])), mx = glm::max(t[0], glm::max(t[1], t[2]));
        const ivec3 lo = glm::max(ivec3(glm::floor(mn)) - 1, ivec3(0));
        const ivec3 hi = glm::min(ivec3(glm::floor(mx)) + 1, ivec3(r - 1));
        for (int z = lo.z; z <= hi.z; ++z) {
            for (int y = lo.y; y <= hi.y; ++y) {
                for (int x = lo.x; x <= hi.x; ++x) {
                    const ivec3 cell(x, y, z);
                    const bool fragment =
                            triangleOverlapsCell(t.data(), cell) && clippedArea(t.data(), cell) > 0.0f;
                    const bool expected =
                            reference.count(mortonEncode(uint32_t(x), uint32_t(y), uint32_t(z))) > 0;
                    if (fragment != expected)
                        mismatch.add(fmt::format("predicates {} vs reference {} at {} for {}", fragment,
                                                 expected, str(cell), str(t)));
                }
            }
        }
    }
    EXPECT_EQ(mismatch.count, 0) << mismatch.first;
    // The comparison means something only if the triangles really produce fragments and the
    // awkward cases (zero-area contacts, triangles on max faces) really occur.
    EXPECT_GT(contacts[Contact::Fragment], triangles.size()) << triangles.size() << " triangles";
    EXPECT_GT(contacts[Contact::Touching], triangles.size() / 10) << triangles.size() << " triangles";
    EXPECT_GT(contacts[Contact::OnMaxFace], triangles.size() / 100) << triangles.size() << " triangles";
}

// ---- Morton codes ------------------------------------------------------------------------------

uint32_t loopMorton(uint32_t x, uint32_t y, uint32_t z) {
    uint32_t code = 0;
    for (uint32_t i = 0; i < 10; ++i) {
        code |= ((x >> i) & 1u) << (3 * i);
        code |= ((y >> i) & 1u) << (3 * i + 1);
        code |= ((z >> i) & 1u) << (3 * i + 2);
    }
    return code;
}

TEST(Morton, BitLayout) {
    EXPECT_EQ(mortonEncode(1, 0, 0), 1u);
    EXPECT_EQ(mortonEncode(0, 1, 0), 2u);
    EXPECT_EQ(mortonEncode(0, 0, 1), 4u);
    EXPECT_EQ(mortonEncode(2, 0, 0), 8u);
    EXPECT_EQ(mortonEncode(1023, 1023, 1023), (1u << 30) - 1);
    EXPECT_EQ(mortonEncode(1024, 2048, 4096), 0u);  // only the low 10 bits count
    EXPECT_EQ(mortonDecode((1u << 30) - 1), ivec3(1023));
}

TEST(Morton, MatchesBitLoopAndRoundTrips) {
    std::mt19937 rng(7);
    for (uint32_t x = 0; x < 1024; ++x) {
        const uint32_t y = rng() % 1024, z = rng() % 1024;
        for (const auto& [a, b, c] : {std::array{x, y, z}, std::array{y, x, z}, std::array{z, y, x}}) {
            const uint32_t code = mortonEncode(a, b, c);
            ASSERT_EQ(code, loopMorton(a, b, c)) << a << " " << b << " " << c;
            ASSERT_EQ(mortonDecode(code), ivec3(int(a), int(b), int(c)));
        }
    }
}

// ---- the region --------------------------------------------------------------------------------

TEST(MakeVoxelGrid, RejectsResolutionsThatAreNotPowersOfTwoIn16To1024) {
    const Scene scene = sceneOf({{vec3(0), vec3(1, 0, 0), vec3(0, 1, 0)}});
    for (const int r : {0, 3, 8, 300, 2048, -16}) {
        const Result<VoxelGrid> grid = makeVoxelGrid(scene, r);
        ASSERT_FALSE(grid.ok()) << r;
        EXPECT_EQ(grid.error().message,
                  fmt::format("voxel resolution {} is not a power of two in 16..1024", r));
    }
    for (const int r : {16, 32, 512, 1024}) EXPECT_TRUE(makeVoxelGrid(scene, r).ok()) << r;
}

TEST(MakeVoxelGrid, FittedRegionIsACubeAroundTheBoundsWithTheMargin) {
    const Scene scene = sceneOf({{vec3(-1, 0, 2), vec3(3, 1, 2), vec3(0, 0.5f, 2.5f)}});
    const Result<VoxelGrid> grid = makeVoxelGrid(scene, 64);
    ASSERT_TRUE(grid.ok()) << grid.error().message;
    // Bounds (−1,0,2)..(3,1,2.5): largest extent 4, so the edge is 4·(1 + 2/64) = 4.125 about the
    // centre (1, 0.5, 2.25). Tolerance 1e-6: float rounding of values of size ≈ 4.
    EXPECT_NEAR(grid->size, 4.125f, 1e-6f);
    EXPECT_EQ(grid->resolution, 64);
    const vec3 centre = grid->origin + 0.5f * grid->size;
    EXPECT_NEAR(centre.x, 1.0f, 1e-6f);
    EXPECT_NEAR(centre.y, 0.5f, 1e-6f);
    EXPECT_NEAR(centre.z, 2.25f, 1e-6f);
    // The bounds are inside with (at least) the margin on the largest axis.
    const float margin = 4.0f * kVoxelRegionMargin;
    EXPECT_LE(grid->origin.x, -1.0f - margin * 0.999f);
    EXPECT_GE(grid->origin.x + grid->size, 3.0f + margin * 0.999f);
    for (int a = 1; a < 3; ++a) {
        EXPECT_LT(grid->origin[a], a == 1 ? 0.0f : 2.0f);
        EXPECT_GT(grid->origin[a] + grid->size, a == 1 ? 1.0f : 2.5f);
    }
    EXPECT_NEAR(grid->cellSize(), 4.125f / 64.0f, 1e-7f);
}

TEST(MakeVoxelGrid, FlatSceneGetsACubeButAPointOrNothingIsAnError) {
    Scene flat;
    flat.materials.emplace_back();
    test::addQuad(flat, vec3(0, 1, 0), vec3(0, 1, 2), vec3(2, 1, 2), vec3(2, 1, 0), 0);
    const Result<VoxelGrid> grid = makeVoxelGrid(flat, 16);
    ASSERT_TRUE(grid.ok()) << grid.error().message;
    EXPECT_NEAR(grid->size, 2.0f * (1.0f + 2.0f * kVoxelRegionMargin), 1e-6f);
    EXPECT_NEAR(grid->origin.y + 0.5f * grid->size, 1.0f, 1e-6f);  // centred on the plane

    const Result<VoxelGrid> point =
            makeVoxelGrid(sceneOf({{vec3(1, 2, 3), vec3(1, 2, 3), vec3(1, 2, 3)}}), 16);
    ASSERT_FALSE(point.ok());
    EXPECT_NE(point.error().message.find("single point"), std::string::npos) << point.error().message;

    const Result<VoxelGrid> empty = makeVoxelGrid(Scene{}, 16);
    ASSERT_FALSE(empty.ok());
    EXPECT_EQ(empty.error().message, "the scene has no geometry to voxelize");

    const float inf = std::numeric_limits<float>::infinity();
    const Result<VoxelGrid> infinite =
            makeVoxelGrid(sceneOf({{vec3(0), vec3(inf, 0, 0), vec3(0, 1, 0)}}), 16);
    ASSERT_FALSE(infinite.ok());
    EXPECT_NE(infinite.error().message.find("not finite"), std::string::npos) << infinite.error().message;
}

TEST(MakeVoxelGrid, VoxelRegionIsHonouredAndMadeCubic) {
    Scene scene = sceneOf({{vec3(-50), vec3(50, -50, -50), vec3(-50, 50, -50)}});
    scene.render.voxelRegion = Bounds{vec3(0, 0, 0), vec3(2, 4, 1)};
    const Result<VoxelGrid> grid = makeVoxelGrid(scene, 32);
    ASSERT_TRUE(grid.ok()) << grid.error().message;
    // Largest extent 4 (y), about the centre (1, 2, 0.5), no margin: all exact in float.
    EXPECT_EQ(grid->size, 4.0f);
    EXPECT_EQ(grid->origin, vec3(-1.0f, 0.0f, -1.5f));
    EXPECT_EQ(grid->cellSize(), 0.125f);

    const float nan = std::numeric_limits<float>::quiet_NaN();
    const std::vector<std::pair<Bounds, std::string>> bad = {
            {Bounds{vec3(0), vec3(1, -1, 1)}, "is empty: max -1 is not greater than min 0 on axis y"},
            {Bounds{vec3(0), vec3(0, 1, 1)}, "is empty: max 0 is not greater than min 0 on axis x"},
            {Bounds{vec3(0), vec3(1, 1, nan)}, "is not finite"},
    };
    for (const auto& [region, expected] : bad) {
        scene.render.voxelRegion = region;
        const Result<VoxelGrid> g = makeVoxelGrid(scene, 32);
        ASSERT_FALSE(g.ok()) << expected;
        EXPECT_NE(g.error().message.find(expected), std::string::npos) << g.error().message;
        EXPECT_EQ(g.error().message.rfind("voxel region (", 0), 0u) << g.error().message;
    }
}

// ---- the exact predicates ----------------------------------------------------------------------

TEST(TriangleOverlapsCell, HalfOpenFacesAndDegenerateTriangles) {
    // In the plane x = 5: in cells x = 5, not x = 4 (the max face of cell 4 is open).
    const Triangle onFace = {vec3(5, 2.2f, 2.2f), vec3(5, 2.8f, 2.3f), vec3(5, 2.5f, 2.9f)};
    EXPECT_TRUE(triangleOverlapsCell(onFace.data(), ivec3(5, 2, 2)));
    EXPECT_FALSE(triangleOverlapsCell(onFace.data(), ivec3(4, 2, 2)));
    EXPECT_FALSE(triangleOverlapsCell(onFace.data(), ivec3(5, 3, 2)));
    // Strictly apart along the triangle normal (plane x + y + z = 1 misses cell (1,1,1)).
    const Triangle diagonal = {vec3(1, 0, 0), vec3(0, 1, 0), vec3(0, 0, 1)};
    EXPECT_TRUE(triangleOverlapsCell(diagonal.data(), ivec3(0, 0, 0)));
    EXPECT_FALSE(triangleOverlapsCell(diagonal.data(), ivec3(1, 1, 1)));
    // Separated by an edge × box-edge axis only: in the plane z = 0.5, the bounds overlap cell 0
    // in [0.8, 1]², but the edge on x + y = 2.4 passes beyond the cell's corner (x + y ≤ 2).
    const Triangle beyond = {vec3(0.8f, 1.6f, 0.5f), vec3(1.6f, 0.8f, 0.5f), vec3(3, 3, 0.5f)};
    EXPECT_FALSE(triangleOverlapsCell(beyond.data(), ivec3(0, 0, 0)));
    EXPECT_TRUE(triangleOverlapsCell(beyond.data(), ivec3(1, 1, 0)));

    // Degenerate: a point at the min corner is in the cell, at the max corner it is not; a
    // segment through the cell overlaps it. No NaN from the zero normal; no area either.
    const Triangle minCorner = {vec3(3, 3, 3), vec3(3, 3, 3), vec3(3, 3, 3)};
    EXPECT_TRUE(triangleOverlapsCell(minCorner.data(), ivec3(3, 3, 3)));
    EXPECT_FALSE(triangleOverlapsCell(minCorner.data(), ivec3(2, 2, 2)));
    const Triangle segment = {vec3(0.5f, 0.5f, 0.5f), vec3(4.5f, 0.5f, 4.5f), vec3(2.5f, 0.5f, 2.5f)};
    EXPECT_TRUE(triangleOverlapsCell(segment.data(), ivec3(2, 0, 2)));
    EXPECT_FALSE(triangleOverlapsCell(segment.data(), ivec3(2, 0, 4)));
    EXPECT_EQ(clippedArea(segment.data(), ivec3(2, 0, 2)), 0.0f);
    EXPECT_EQ(clippedArea(minCorner.data(), ivec3(3, 3, 3)), 0.0f);

    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Triangle broken = {vec3(nan, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)};
    EXPECT_FALSE(triangleOverlapsCell(broken.data(), ivec3(0)));
    EXPECT_EQ(clippedArea(broken.data(), ivec3(0)), 0.0f);
}

TEST(ClippedArea, InsideCoveringAndSummed) {
    // Inside the cell: the whole area. Tolerance 1e-6 relative: the double result rounded to float.
    const Triangle inside = {vec3(5.2f, 5.3f, 5.1f), vec3(5.8f, 5.4f, 5.6f), vec3(5.5f, 5.9f, 5.3f)};
    EXPECT_NEAR(clippedArea(inside.data(), ivec3(5)), triangleArea(inside), 1e-6 * triangleArea(inside));
    EXPECT_EQ(clippedArea(inside.data(), ivec3(4, 5, 5)), 0.0f);

    // A big triangle in the plane z = 5.5 covers the cross-section: exactly 1 (the clipped square's
    // corners are set exactly on the planes, so even the rounding is zero).
    const Triangle flat = {vec3(-10, -10, 5.5f), vec3(30, -10, 5.5f), vec3(-10, 30, 5.5f)};
    EXPECT_EQ(clippedArea(flat.data(), ivec3(5)), 1.0f);
    // On the face plane z = 5 the closed cells on both sides see the full square (clippedArea is
    // the closed-cell area; the half-open rule is triangleOverlapsCell's).
    const Triangle onFace = {vec3(-10, -10, 5), vec3(30, -10, 5), vec3(-10, 30, 5)};
    EXPECT_EQ(clippedArea(onFace.data(), ivec3(5)), 1.0f);
    EXPECT_EQ(clippedArea(onFace.data(), ivec3(5, 5, 4)), 1.0f);
    // In the diagonal plane x = y the cross-section is a 1 × √2 rectangle. Tolerance 1e-6: float.
    const Triangle diagonal = {vec3(-10, -10, -10), vec3(40, 40, -10), vec3(-10, -10, 60)};
    EXPECT_NEAR(clippedArea(diagonal.data(), ivec3(5)), std::sqrt(2.0f), 1e-6f);

    // Summed over all cells, the pieces make up the triangle. Tolerance 1e-4 relative: each piece
    // is rounded to float (6e-8 relative) and summed in float over up to a few hundred cells.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> where(0.0f, 16.0f);
    for (int i = 0; i < 50; ++i) {
        const Triangle t = {vec3(where(rng), where(rng), where(rng)),
                            vec3(where(rng), where(rng), where(rng)),
                            vec3(where(rng), where(rng), where(rng))};
        float sum = 0.0f;
        for (int z = 0; z < 16; ++z)
            for (int y = 0; y < 16; ++y)
                for (int x = 0; x < 16; ++x) sum += clippedArea(t.data(), ivec3(x, y, z));
        EXPECT_NEAR(sum, triangleArea(t), 1e-4 * triangleArea(t)) << str(t);
    }
}

TEST(Voxelize, MatchesBruteForceOnAwkwardTriangles) {
    // R = 16 is one brick; every cell of the grid is checked by the reference.
    compareWithReference(awkwardTriangles(3000, 16.0f, 12345), 16);
}

TEST(Voxelize, MatchesBruteForceAcrossBricks) {
    // R = 64 has 2³ bricks of 32³: triangles around the brick boundaries at 32 must be split
    // between bricks without losing or doubling a cell.
    std::vector<Triangle> triangles = awkwardTriangles(240, 24.0f, 777);
    for (Triangle& t : triangles)
        for (vec3& p : t) p += vec3(20.0f);  // the grid's centre, 32, is inside their range
    compareWithReference(triangles, 64);
}

// ---- coverage and the half-open rule -----------------------------------------------------------

Scene quadAtZ(float z, float lo = 0.0f, float hi = 16.0f, const Material& material = Material{}) {
    Scene scene;
    scene.materials.push_back(material);
    test::addQuad(scene, vec3(lo, lo, z), vec3(hi, lo, z), vec3(hi, hi, z), vec3(lo, hi, z), 0);
    return scene;
}

TEST(Voxelize, PlaneThroughCellInteriorsFillsOneLayer) {
    const Voxelization v = voxelize(quadAtZ(5.5f), unitGrid(16));
    ASSERT_EQ(v.cells.size(), 256u);
    // Off the diagonal a cell has one fragment; the 16 cells on the quad's diagonal have two
    // halves. (The diagonal touches the cells beside it only at corners: no fragment there.)
    EXPECT_EQ(v.fragments, 256u + 16u);
    for (const VoxelCell& c : v.cells) {
        EXPECT_EQ(mortonDecode(c.morton).z, 5);
        // Tolerance 1e-6: the two halves of a diagonal cell are each rounded to float.
        EXPECT_NEAR(c.opacity, 1.0f, 1e-6f);
        EXPECT_NEAR(c.normal.z, c.opacity, 1e-6f);  // counter-clockwise seen from +z
    }
    EXPECT_TRUE(std::is_sorted(v.cells.begin(), v.cells.end(),
                               [](const VoxelCell& a, const VoxelCell& b) { return a.morton < b.morton; }));
}

TEST(Voxelize, PlaneOnACellFaceBelongsToTheUpperLayerOnly) {
    for (const int k : {0, 5, 15}) {
        const Voxelization v = voxelize(quadAtZ(float(k)), unitGrid(16));
        ASSERT_EQ(v.cells.size(), 256u) << k;
        for (const VoxelCell& c : v.cells) EXPECT_EQ(mortonDecode(c.morton).z, k);
    }
    // On the grid's max face z = R the plane belongs to layer R, which is outside: no cells.
    EXPECT_TRUE(voxelize(quadAtZ(16.0f), unitGrid(16)).cells.empty());
    // The same along x, through the bounding-box rule (min = max = 7 keeps cell 7).
    Scene wall;
    wall.materials.emplace_back();
    test::addQuad(wall, vec3(7, 0, 0), vec3(7, 16, 0), vec3(7, 16, 16), vec3(7, 0, 16), 0);
    const Voxelization w = voxelize(wall, unitGrid(16));
    ASSERT_EQ(w.cells.size(), 256u);
    for (const VoxelCell& c : w.cells) EXPECT_EQ(mortonDecode(c.morton).x, 7);
}

TEST(Voxelize, TriangleEndingOnAnIntegerPlaneStopsBeforeIt) {
    // max x = 5 exactly and the triangle is not flat in x: cell x = 5 holds only the vertex.
    const Triangle t = {vec3(2.5f, 2.5f, 2.5f), vec3(5, 2.6f, 2.7f), vec3(2.6f, 3.5f, 2.9f)};
    const Voxelization v = voxelize(sceneOf({t}), unitGrid(16));
    ASSERT_FALSE(v.cells.empty());
    for (const VoxelCell& c : v.cells) EXPECT_LT(mortonDecode(c.morton).x, 5);
    // And starting exactly on one: the cell below holds nothing.
    const Triangle u = {vec3(5, 2.5f, 2.5f), vec3(7.5f, 2.6f, 2.7f), vec3(7.4f, 3.5f, 2.9f)};
    for (const VoxelCell& c : voxelize(sceneOf({u}), unitGrid(16)).cells)
        EXPECT_GE(mortonDecode(c.morton).x, 5);
}

TEST(Voxelize, SmallTriangleGivesItsAreaOverHSquared) {
    // A real grid: 2 m over 16 cells, h = 0.125 m. A triangle of 0.001 m² inside one cell.
    Scene scene =
            sceneOf({{vec3(0.30f, 0.31f, 0.32f), vec3(0.35f, 0.31f, 0.32f), vec3(0.30f, 0.35f, 0.32f)}});
    scene.meshes[0].worldFromObject = glm::translate(mat4(1.0f), vec3(-0.01f, 0.0f, 0.0f));
    VoxelGrid grid;
    grid.origin = vec3(-1.0f);
    grid.size = 2.0f;
    grid.resolution = 16;
    const Voxelization v = voxelize(scene, grid);
    ASSERT_EQ(v.cells.size(), 1u);
    EXPECT_EQ(v.fragments, 1u);
    // (0.29..0.34 − (−1)) / 0.125 = cell 10; y 0.31 → 10; z 0.32 → 10.
    EXPECT_EQ(mortonDecode(v.cells[0].morton), ivec3(10, 10, 10));
    // Area 0.5·0.05·0.04 = 0.001 m² → 0.064 of a cell face. Tolerance 1e-4 relative: the vertices
    // are floats near 1 (decimal 0.31 etc. are not exact), rounded again by the voxel transform.
    EXPECT_NEAR(v.cells[0].opacity, 0.064f, 0.064f * 1e-4f);
}

TEST(Voxelize, CellsOutsideTheGridAreDropped) {
    // The hypotenuse x + y = 0 touches the grid only at the origin's edge line: nothing inside.
    const Triangle t = {vec3(-5, -5, 3.5f), vec3(5, -5, 3.5f), vec3(-5, 5, 3.5f)};
    EXPECT_TRUE(voxelize(sceneOf({t}), unitGrid(16)).cells.empty());
    // Here the part inside is x, y ≥ 0, x + y ≤ 4: 6 whole cells and 4 halves on the hypotenuse.
    const Triangle u = {vec3(-5, -5, 3.5f), vec3(9, -5, 3.5f), vec3(-5, 9, 3.5f)};
    const Voxelization w = voxelize(sceneOf({u}), unitGrid(16));
    EXPECT_EQ(w.cells.size(), 10u);
    float sum = 0.0f;
    for (const VoxelCell& c : w.cells) sum += c.opacity;
    EXPECT_NEAR(sum, 8.0f, 1e-5f);  // area 4²/2; tolerance: 10 float pieces
}

TEST(Voxelize, MeshTransformIsApplied) {
    const Triangle object = {vec3(0, 0, 0), vec3(2, 0, 0.5f), vec3(0, 2, 1)};
    Scene moved = sceneOf({object});
    moved.meshes[0].worldFromObject =
            glm::translate(mat4(1.0f), vec3(3, 4, 5)) * glm::scale(mat4(1.0f), vec3(2.0f));
    const Triangle world = {vec3(3, 4, 5), vec3(7, 4, 6), vec3(3, 8, 7)};
    const Voxelization a = voxelize(moved, unitGrid(16));
    const Voxelization b = voxelize(sceneOf({world}), unitGrid(16));
    ASSERT_EQ(a.cells.size(), b.cells.size());
    ASSERT_FALSE(a.cells.empty());
    for (size_t i = 0; i < a.cells.size(); ++i) {
        EXPECT_EQ(a.cells[i].morton, b.cells[i].morton);
        EXPECT_EQ(a.cells[i].opacity, b.cells[i].opacity);  // powers of two and integers: exact
    }
}

TEST(Voxelize, DegenerateTrianglesProduceNothing) {
    const std::vector<Triangle> degenerate = {
            {vec3(3.5f), vec3(3.5f), vec3(3.5f)},                                      // a point
            {vec3(1.5f, 2.5f, 3.5f), vec3(9.5f, 2.5f, 3.5f), vec3(5.5f, 2.5f, 3.5f)},  // a segment
            {vec3(1.5f, 2.5f, 3.5f), vec3(9.5f, 7.5f, 3.5f), vec3(9.5f, 7.5f, 3.5f)},  // repeated vertex
    };
    const Voxelization v = voxelize(sceneOf(degenerate), unitGrid(16));
    EXPECT_TRUE(v.cells.empty());
    EXPECT_EQ(v.fragments, 0u);
}

// ---- merging -----------------------------------------------------------------------------------

/// One scene holding the triangles, triangle i with material i.
Scene sceneWithMaterials(const std::vector<Triangle>& triangles, const std::vector<Material>& materials) {
    Scene scene = sceneOf(triangles);
    scene.materials = materials;
    for (size_t i = 0; i < triangles.size(); ++i) scene.meshes[0].materialIds[i] = uint32_t(i);
    return scene;
}

void expectNear(vec3 actual, vec3 expected, float tolerance, const std::string& what) {
    EXPECT_NEAR(actual.x, expected.x, tolerance) << what;
    EXPECT_NEAR(actual.y, expected.y, tolerance) << what;
    EXPECT_NEAR(actual.z, expected.z, tolerance) << what;
}

TEST(Voxelize, FragmentsOfOneCellAreAreaWeightedAndPremultiplied) {
    // Two triangles inside cell (5,5,5), parallel (normal +z), areas 0.18 and 0.08.
    const Triangle a = {vec3(5.1f, 5.1f, 5.5f), vec3(5.7f, 5.1f, 5.5f), vec3(5.1f, 5.7f, 5.5f)};
    const Triangle b = {vec3(5.2f, 5.8f, 5.6f), vec3(5.6f, 5.8f, 5.6f), vec3(5.2f, 6.0f, 5.6f)};
    const float areaA = float(triangleArea(a)), areaB = float(triangleArea(b));
    const vec3 red(1, 0, 0), green(0, 1, 0);
    const Material ma{.albedo = red, .emission = vec3(2, 0, 0)};
    const Material mb{.albedo = green};
    const Voxelization v = voxelize(sceneWithMaterials({a, b}, {ma, mb}), unitGrid(16));
    ASSERT_EQ(v.cells.size(), 1u);
    EXPECT_EQ(v.fragments, 2u);
    const VoxelCell& c = v.cells[0];
    // Tolerance 1e-5: areas of decimal (inexact) float vertices, and float sums of two terms.
    EXPECT_NEAR(c.opacity, areaA + areaB, 1e-5f);
    EXPECT_EQ(c.area, c.opacity);  // not saturated
    // opacity × (Σ a·albedo / Σ a) = Σ a·albedo while the opacity is not saturated.
    expectNear(c.color, areaA * red + areaB * green, 1e-5f, "color");
    expectNear(c.normal, vec3(0, 0, areaA + areaB), 1e-5f, "normal");
    expectNear(c.emission, areaA * vec3(2, 0, 0), 1e-5f, "emission");
}

TEST(Voxelize, SaturatedCellKeepsTheMeanAndAUnitNormal) {
    // Three planes through cell (5,5,5), each covering its cross-section: Σ a = 3 → opacity 1, and
    // the colour is the plain mean. Exact up to float rounding of a sum of 3 terms (1e-6).
    std::vector<Triangle> planes;
    std::vector<Material> materials;
    const float albedos[] = {0.2f, 0.4f, 0.9f};
    for (int i = 0; i < 3; ++i) {
        const float z = 5.25f + 0.25f * float(i);
        planes.push_back({vec3(-10, -10, z), vec3(30, -10, z), vec3(-10, 30, z)});
        materials.push_back(Material{.albedo = vec3(albedos[i])});
    }
    const Voxelization v = voxelize(sceneWithMaterials(planes, materials), unitGrid(16));
    const VoxelCell* c = findCell(v, ivec3(5, 5, 5));
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->opacity, 1.0f);
    EXPECT_NEAR(c->area, 3.0f, 1e-6f);  // the unclamped sum
    expectNear(c->color, vec3(0.5f), 1e-6f, "mean albedo");
    expectNear(c->normal, vec3(0, 0, 1), 1e-6f, "normal");
}

TEST(Voxelize, FoldGivesANormalShorterThanTheOpacity) {
    // Two equal triangles in one cell, one facing +z and one +x: the mean normal is (½, 0, ½),
    // of length 1/√2 (Toksvig: the spread of normals shortens the mean).
    const Triangle up = {vec3(5.2f, 5.2f, 5.5f), vec3(5.8f, 5.2f, 5.5f), vec3(5.2f, 5.8f, 5.5f)};
    const Triangle side = {vec3(5.5f, 5.2f, 5.2f), vec3(5.5f, 5.8f, 5.2f), vec3(5.5f, 5.2f, 5.8f)};
    const Voxelization v = voxelize(sceneOf({up, side}), unitGrid(16));
    ASSERT_EQ(v.cells.size(), 1u);
    const VoxelCell& c = v.cells[0];
    EXPECT_NEAR(c.opacity, 0.36f, 1e-5f);  // 2 × 0.18; tolerance as above
    expectNear(c.normal, c.opacity * vec3(0.5f, 0.0f, 0.5f), 1e-5f, "normal");
    EXPECT_LT(glm::length(c.normal), 0.75f * c.opacity);
    // Premultiplied: the colour is opacity × albedo (0.8).
    expectNear(c.color, c.opacity * vec3(0.8f), 1e-6f, "color");
}

// ---- materials ---------------------------------------------------------------------------------

Texture solidTexture(uint8_t r, uint8_t g, uint8_t b, uint8_t a, bool srgb) {
    std::vector<uint8_t> px;
    for (int i = 0; i < 4; ++i) px.insert(px.end(), {r, g, b, a});
    return makeTexture("solid", 2, 2, 4, px.data(), srgb);
}

vec3 onlyColor(const Scene& scene) {
    const Voxelization v = voxelize(scene, unitGrid(16));
    EXPECT_EQ(v.cells.size(), 256u);
    const VoxelCell* c = findCell(v, ivec3(3, 4, 5));
    return c ? c->color / c->opacity : vec3(-1.0f);
}

TEST(Voxelize, MaterialRulesOfSurfaceShading) {
    // Tolerance 1e-5 for all: one float product or bilinear mix of equal texels.
    const vec3 texel(srgbToLinear(128 / 255.0f), srgbToLinear(64 / 255.0f), srgbToLinear(32 / 255.0f));
    {
        Scene scene = quadAtZ(5.5f, 0.0f, 16.0f, Material{.albedo = vec3(0.5f), .albedoTexture = 0});
        scene.textures.push_back(solidTexture(128, 64, 32, 255, true));
        expectNear(onlyColor(scene), 0.5f * texel, 1e-5f, "albedo factor × sRGB texture");
        scene.meshes[0].colors.assign(4, vec3(0.5f, 1.0f, 0.25f));
        expectNear(onlyColor(scene), 0.5f * texel * vec3(0.5f, 1.0f, 0.25f), 1e-5f, "× vertex colour");
        scene.meshes[0].colors.clear();
        // Metallic workflow: albedo = base · (1 − metallic), metallic from the texture's blue.
        scene.materials[0].metallicWorkflow = true;
        scene.materials[0].metallic = 0.5f;
        scene.materials[0].metallicRoughnessTexture = 1;
        scene.textures.push_back(solidTexture(0, 255, 128, 255, false));
        expectNear(onlyColor(scene), 0.5f * texel * (1.0f - 0.5f * (128 / 255.0f)), 1e-5f, "metallic");
    }
    {
        Scene scene = quadAtZ(5.5f, 0.0f, 16.0f, Material{.emission = vec3(2, 3, 4), .emissionTexture = 0});
        scene.textures.push_back(solidTexture(128, 64, 32, 255, true));
        const Voxelization v = voxelize(scene, unitGrid(16));
        const VoxelCell* c = findCell(v, ivec3(3, 4, 5));
        ASSERT_NE(c, nullptr);
        expectNear(c->emission / c->opacity, vec3(2, 3, 4) * texel, 1e-5f, "emission × texture");
    }
}

TEST(Voxelize, TexturesAreSampledAtTheCellFootprint) {
    // A 64² checker of single red and green texels over a 16-cell quad: 4 texels per cell, so the
    // mip level is log2(4) = 2, where every texel is the mean of a 4×4 block: half red, half green.
    // Sampled at level 0 instead, each cell would be pure red or pure green.
    std::vector<uint8_t> px;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const bool red = (x + y) % 2 == 0;
            px.insert(px.end(), {uint8_t(red ? 255 : 0), uint8_t(red ? 0 : 255), 0, 255});
        }
    Scene scene = quadAtZ(5.5f, 0.0f, 16.0f, Material{.albedo = vec3(1.0f), .albedoTexture = 0});
    scene.textures.push_back(makeTexture("checker", 64, 64, 4, px.data(), true));
    const Voxelization v = voxelize(scene, unitGrid(16));
    ASSERT_EQ(v.cells.size(), 256u);
    for (const VoxelCell& c : v.cells) {
        // Tolerance 0.01: the mip levels are stored as 8-bit sRGB (0.5 linear → 188 → 0.5029).
        expectNear(c.color / c.opacity, vec3(0.5f, 0.5f, 0.0f), 0.01f, str(mortonDecode(c.morton)));
    }
}

// ---- alpha masks -------------------------------------------------------------------------------

TEST(Voxelize, FullyMaskedQuadGivesNoCells) {
    Material hole;
    hole.alphaMask = true;
    hole.alphaFactor = 0.0f;  // no texture: a hole everywhere
    EXPECT_TRUE(voxelize(quadAtZ(5.5f, 0.0f, 16.0f, hole), unitGrid(16)).cells.empty());

    Material textured;
    textured.alphaMask = true;
    textured.alphaTexture = 0;
    Scene scene = quadAtZ(5.5f, 0.0f, 16.0f, textured);
    scene.textures.push_back(solidTexture(255, 255, 255, 0, true));
    const Voxelization v = voxelize(scene, unitGrid(16));
    EXPECT_TRUE(v.cells.empty());
    EXPECT_EQ(v.fragments, 0u);

    scene.textures[0] = solidTexture(255, 255, 255, 255, true);  // opaque: every cell
    EXPECT_EQ(voxelize(scene, unitGrid(16)).cells.size(), 256u);
}

TEST(Voxelize, HalfMaskedCheckerGivesHalfTheOpacity) {
    // A 4×4 checker of alpha 255/0 over the 16-cell quad: each square is 4×4 cells, aligned with
    // them. Bilinear filtering puts alpha = 0.5 (the cutoff) exactly on the squares' edges, and
    // every alpha sample point lies strictly inside a cell, so each cell is kept whole or dropped
    // whole: the total is exactly half of 256, up to float rounding of the diagonal halves (1e-4).
    std::vector<uint8_t> px;
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) px.insert(px.end(), {200, 200, 200, uint8_t((x + y) % 2 ? 0 : 255)});
    Material leaf;
    leaf.alphaMask = true;
    leaf.alphaTexture = 0;
    Scene scene = quadAtZ(5.5f, 0.0f, 16.0f, leaf);
    scene.textures.push_back(makeTexture("checker", 4, 4, 4, px.data(), true));
    const Voxelization v = voxelize(scene, unitGrid(16));
    float total = 0.0f;
    for (const VoxelCell& c : v.cells) {
        total += c.opacity;
        const ivec3 cell = mortonDecode(c.morton);
        // uv (0,0) is the quad's corner (0,0): texel (x/4, y/4) with alpha 255 when x/4 + y/4 is even.
        EXPECT_EQ((cell.x / 4 + cell.y / 4) % 2, 0) << str(cell);
        EXPECT_NEAR(c.opacity, 1.0f, 1e-6f) << str(cell);
    }
    EXPECT_EQ(v.cells.size(), 128u);
    EXPECT_NEAR(total, 128.0f, 1e-4f);
}

TEST(Voxelize, AlphaCoverageCountsFourSamples) {
    // A mask edge through the middle of a column of cells: a 2-texel texture (alpha 255, 0) over
    // a quad 15 cells wide, so bilinear alpha falls through the cutoff 0.5 at u = 0.5, x = 7.5.
    // Cells x ≤ 6 are kept whole, x ≥ 8 dropped (alpha < 0.5 up to the wrap-around at x = 15).
    // In column 7 a square's 4 samples are its centre (x = 7.5, alpha exactly 0.5: kept) and the
    // midpoints towards 3 of its corners, on both sides of the edge: 2 or 3 of 4 pass.
    const std::vector<uint8_t> px = {255, 255, 255, 255, 255, 255, 255, 0};
    Material leaf;
    leaf.alphaMask = true;
    leaf.alphaTexture = 0;
    Scene scene;
    scene.materials.push_back(leaf);
    test::addQuad(scene, vec3(0, 0, 5.5f), vec3(15, 0, 5.5f), vec3(15, 16, 5.5f), vec3(0, 16, 5.5f), 0);
    scene.textures.push_back(makeTexture("edge", 2, 1, 4, px.data(), false));
    const Voxelization v = voxelize(scene, unitGrid(16));
    int column7 = 0;
    for (const VoxelCell& c : v.cells) {
        const ivec3 cell = mortonDecode(c.morton);
        EXPECT_LE(cell.x, 7) << str(cell);
        // Tolerance 1e-5: cells on the quad's diagonal are the float sum of two pieces.
        if (cell.x <= 6) {
            EXPECT_NEAR(c.opacity, 1.0f, 1e-5f) << str(cell);
        }
        // The quad's diagonal crosses column 7 at y ≈ 7.5..8.5; below it the cells are squares.
        if (cell.x == 7 && cell.y <= 5) {
            ++column7;
            EXPECT_TRUE(c.opacity == 0.5f || c.opacity == 0.75f) << str(cell) << " " << c.opacity;
        }
    }
    EXPECT_EQ(column7, 6);
}

// ---- determinism -------------------------------------------------------------------------------

bool bitwiseEqual(const Voxelization& a, const Voxelization& b) {
    if (a.cells.size() != b.cells.size() || a.fragments != b.fragments) return false;
    auto bits = [](vec3 v) {
        return std::array{std::bit_cast<uint32_t>(v.x), std::bit_cast<uint32_t>(v.y),
                          std::bit_cast<uint32_t>(v.z)};
    };
    for (size_t i = 0; i < a.cells.size(); ++i) {
        const VoxelCell& x = a.cells[i];
        const VoxelCell& y = b.cells[i];
        if (x.morton != y.morton ||
            std::bit_cast<uint32_t>(x.opacity) != std::bit_cast<uint32_t>(y.opacity) ||
            std::bit_cast<uint32_t>(x.area) != std::bit_cast<uint32_t>(y.area) ||
            bits(x.color) != bits(y.color) || bits(x.normal) != bits(y.normal) ||
            bits(x.emission) != bits(y.emission))
            return false;
    }
    return true;
}

TEST(Voxelize, ResultDoesNotDependOnTheThreadSchedule) {
    // Many overlapping triangles of many materials over several bricks (R = 128: 4³ bricks), so
    // that cells get fragments from many triangles in different tasks.
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> where(0.0f, 128.0f), offset(-6.0f, 6.0f), unit(0.0f, 1.0f);
    Scene scene;
    for (int m = 0; m < 8; ++m)
        scene.materials.push_back(Material{.albedo = vec3(unit(rng), unit(rng), unit(rng)),
                                           .emission = vec3(unit(rng) < 0.3f ? 1.0f : 0.0f)});
    Mesh mesh;
    for (int i = 0; i < 6000; ++i) {
        const vec3 c(where(rng), where(rng), where(rng));
        for (int k = 0; k < 3; ++k) {
            mesh.indices.push_back(uint32_t(mesh.positions.size()));
            mesh.positions.push_back(c + vec3(offset(rng), offset(rng), offset(rng)));
        }
        mesh.materialIds.push_back(uint32_t(rng() % 8));
    }
    scene.meshes.push_back(mesh);
    const VoxelGrid grid = unitGrid(128);

    const Voxelization first = voxelize(scene, grid);
    ASSERT_GT(first.cells.size(), 10000u);
    EXPECT_GT(first.fragments, first.cells.size());
    for (size_t i = 1; i < first.cells.size(); ++i)
        ASSERT_LT(first.cells[i - 1].morton, first.cells[i].morton);
    EXPECT_TRUE(bitwiseEqual(first, voxelize(scene, grid))) << "second run";
    for (const int threads : {1, 2, 3}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        EXPECT_TRUE(bitwiseEqual(first, voxelize(scene, grid))) << threads << " threads";
    }
}

}  // namespace
}  // namespace vct
