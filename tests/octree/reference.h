// Dense references for the octree tests: hand-built voxelizations, and the whole corner-lattice
// mip pyramid (isotropic and directional) computed densely from the definitions in octree.h and
// filter/mipmap.h, with no octree involved. The tests compare the sparse octree against these.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "vct/octree/octree.h"

namespace vct::test {

/// A cell at integer coordinates c with plain (not premultiplied) values; the cell stores them
/// premultiplied by opacity, as voxelize() does.
VoxelCell makeCell(ivec3 c, float opacity, vec3 albedo, vec3 normal = vec3(0.0f, 0.0f, 1.0f),
                   vec3 emission = vec3(0.0f));

/// The cells sorted by Morton key (no duplicates allowed) as a Voxelization of the R³ grid on the
/// unit cube.
Voxelization makeVoxelization(int resolution, std::vector<VoxelCell> cells);

/// buildOctree with the given filtering and every attribute (OctreeOptions::color); a
/// failed build fails the calling test.
Octree buildTestOctree(const Voxelization& v, bool anisotropic = true);

/// Every attribute of both brick pools and of both directional pools is equal (exact): for builds
/// and filters that must give the same bits.
void expectSamePools(const Octree& a, const Octree& b);

/// Each of the R³ cells present with probability `density` (fixed seed), random opacity, albedo,
/// unit normal and (for some) emission; plus the 8 corner cells of the region, so that the
/// region's borders are always exercised.
std::vector<VoxelCell> randomCells(int resolution, uint64_t seed, float density);

/// A surface-like set: the cells of a spherical shell (radius 0.3 R, about 1.5 cells thick) plus
/// a few scattered cells, so that many nodes on every level are empty and many are not.
Voxelization shellScene(int resolution, uint64_t seed);

/// The shell scene's octree (every attribute filtered) with random light (radiance, light
/// direction) and emission in every cell, so that every attribute the cone sampler reads is
/// nonzero somewhere on every level.
Octree litShellOctree(int resolution, bool anisotropic);

/// The cells x ∈ [x0, x1), all y and z, of the R³ grid, with the given plain values.
std::vector<VoxelCell> slabCells(int resolution, int x0, int x1, float opacity, vec3 albedo,
                                 vec3 normal = vec3(1.0f, 0.0f, 0.0f), vec3 emission = vec3(0.0f));

/// Integer coordinates of node `node` at its level (decoded from its Morton key).
ivec3 nodeCoords(const Octree& octree, uint32_t node);

/// The level of node `node` (from levelStart).
int nodeLevel(const Octree& octree, uint32_t node);

struct Attributes {
    float opacity = 0.0f;
    vec3 color{0.0f}, normal{0.0f}, emission{0.0f}, radiance{0.0f}, lightDir{0.0f};
};

struct Directional {
    float opacity = 0.0f;
    vec3 color{0.0f}, emission{0.0f}, radiance{0.0f};
};

/// A dense corner lattice of (n + 1)³ samples, indices [0, n] per axis, zero outside.
template <typename T>
struct Lattice {
    int n = 0;
    std::vector<T> values;

    explicit Lattice(int size = 0)
        : n(size), values(size_t(size + 1) * size_t(size + 1) * size_t(size + 1)) {}
    bool inside(ivec3 g) const {
        return g.x >= 0 && g.y >= 0 && g.z >= 0 && g.x <= n && g.y <= n && g.z <= n;
    }
    size_t index(ivec3 g) const {
        return size_t(g.x) + size_t(n + 1) * (size_t(g.y) + size_t(n + 1) * size_t(g.z));
    }
    T& at(ivec3 g) { return values[index(g)]; }
    const T& at(ivec3 g) const { return values[index(g)]; }
    T get(ivec3 g) const { return inside(g) ? at(g) : T{}; }
};

/// The dense mip pyramid: level L is a lattice of (2^(L+1) + 1)³ samples with spacing R / 2^(L+1)
/// cells. Leaf level: each corner is the mean of its 8 adjacent cells (empty = 0). Inner levels:
/// the 3×3×3 tent of the level below at 2K + d. Directional values (inner levels, 6 faces): three
/// layers of the level below, each a 2D tent across, thickness ½, 1, ½, α' = 1 − (1 − α)^t,
/// composited front to back; from the leaf level's isotropic values or the level below's
/// directional ones.
struct DensePyramid {
    int leafLevel = 0;
    std::vector<Lattice<Attributes>> iso;                            // [level]
    std::vector<std::array<Lattice<Directional>, svo::kFaces>> dir;  // [level], inner levels only
};

/// `light` (optional, indexed like voxels.cells) gives the cells' radiance and light direction.
DensePyramid buildDensePyramid(const Voxelization& voxels, const std::vector<CellLight>* light = nullptr);

/// Sample spacing of `level` in cells: R / 2^(level+1).
float spacing(int resolution, int level);

/// The stored values of sample `offset` of `brick`.
Attributes brickSample(const Octree& octree, uint32_t brick, uint32_t offset);
Directional directionalSample(const Octree& octree, uint32_t brick, uint32_t face, uint32_t offset);

/// A brick of `level` holding sample g of the level's corner lattice, and the sample's offset in
/// it (any of the up to 8 nodes sharing the sample); false where no node holding it has a brick.
bool findBrickSample(const Octree& octree, int level, ivec3 g, uint32_t& brick, uint32_t& offset);

/// Trilinear interpolation of a lattice of sample spacing h at voxel position p ∈ [0, R]³.
Attributes trilinear(const Lattice<Attributes>& lattice, float h, vec3 p);

/// a + (b − a)·t, attribute by attribute.
Attributes mix(const Attributes& a, const Attributes& b, float t);

/// Largest absolute difference over all attributes, each relative to max(1, |reference|).
float maxRelativeDifference(const Attributes& value, const Attributes& reference);
float maxRelativeDifference(const Directional& value, const Directional& reference);

/// What maxRelativeDifference allows between a stored value of `level` and the dense pyramid. The
/// pools store halves (core/half.h): one rounding moves a value by at most half an ulp, 2⁻¹¹ of
/// max(1, |v|). A level's values are weighted sums (weights adding up to 1) of the level below's
/// stored values, rounded again: from the leaves up, one rounding per level — plus 1e-5 for the
/// float sums and powers against the reference's double ones.
float storedTolerance(int leafLevel, int level);

/// True if every attribute is zero.
bool isZero(const Attributes& a);

/// Calls f(node, brick, offset, global) for every sample of every brick of `level`, where global
/// is the sample's index in the level's corner lattice (2·node coordinates + sample coordinates).
template <typename F>
void forEachBrickSample(const Octree& octree, int level, F&& f) {
    for (uint32_t n = octree.levelStart[size_t(level)]; n < octree.levelStart[size_t(level) + 1]; ++n) {
        const uint32_t brick = octree.nodes[n].brick;
        if (brick == svo::kNull) continue;
        const ivec3 c = nodeCoords(octree, n);
        for (uint32_t z = 0; z < 3; ++z)
            for (uint32_t y = 0; y < 3; ++y)
                for (uint32_t x = 0; x < 3; ++x)
                    f(n, brick, svo::brickSampleOffset(x, y, z), 2 * c + ivec3(int(x), int(y), int(z)));
    }
}

}  // namespace vct::test
