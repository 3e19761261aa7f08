// Conservative surface voxelization (paper §4.1; OpenGL Insights ch. 22): every triangle is
// turned into fragments of the cells of the R³ grid that it overlaps — exact triangle/box overlap
// by the separating-axis theorem (Akenine-Möller 2001), with half-open cells [k·h, (k+1)·h) so
// that a triangle lying on a cell face belongs to one side only. A fragment's coverage is the
// triangle's area inside the cell (the triangle clipped to the box); fragments of one cell are
// merged into one VoxelCell. Alpha-masked texels are excluded.
//
// Space: the voxel region is a cube in world space; voxel coordinates v = (world − origin) / h
// with h = size / R, so cell (i, j, k) spans [i, i+1)×[j, j+1)×[k, k+1) in voxel coordinates.
#pragma once

#include <cstdint>
#include <vector>

#include "vct/core/math.h"
#include "vct/core/result.h"
#include "vct/scene/scene.h"

namespace vct {

struct VoxelGrid {
    vec3 origin{0.0f};   // world position of the region's min corner (m)
    float size = 1.0f;   // edge length of the cubic region (m)
    int resolution = 0;  // R: cells per axis, a power of two in 16..1024

    float cellSize() const { return size / float(resolution); }
    vec3 voxelFromWorld(vec3 world) const { return (world - origin) * (float(resolution) / size); }
    vec3 worldFromVoxel(vec3 voxel) const { return origin + voxel * (size / float(resolution)); }
};

/// The margin added around the scene bounds when the region is fitted: the cube's edge is the
/// largest extent × (1 + 2·kVoxelRegionMargin), centred on the bounds.
inline constexpr float kVoxelRegionMargin = 1.0f / 64.0f;

/// The voxel region for the scene: scene.render.voxelRegion if given (made cubic about its centre
/// by its largest extent), else the fitted cube. Errors: R not a power of two in 16..1024, empty or
/// non-finite bounds.
Result<VoxelGrid> makeVoxelGrid(const Scene& scene, int resolution);

/// Spreads the low 10 bits of x to bits 0, 3, 6, …, 27 ("Part1By2", by halving shifts).
inline uint32_t mortonSpreadBits(uint32_t x) {
    x &= 0x000003ffu;
    x = (x | (x << 16)) & 0x030000ffu;
    x = (x | (x << 8)) & 0x0300f00fu;
    x = (x | (x << 4)) & 0x030c30c3u;
    x = (x | (x << 2)) & 0x09249249u;
    return x;
}
/// Interleaves the low 10 bits of x, y, z: bit 3i is x's bit i, 3i+1 y's, 3i+2 z's. Inline: a
/// photon's landing looks up its cell's code (as a call, a large part of the landing's time).
inline uint32_t mortonEncode(uint32_t x, uint32_t y, uint32_t z) {
    return mortonSpreadBits(x) | (mortonSpreadBits(y) << 1) | (mortonSpreadBits(z) << 2);
}
ivec3 mortonDecode(uint32_t code);

/// One cell of the R³ grid that some surface overlaps: its merged fragments. Colour-like values are
/// premultiplied by opacity, so that empty space counts as zero when filtered.
struct VoxelCell {
    uint32_t morton = 0;   // cell coordinates, Morton-interleaved
    float opacity = 0.0f;  // min(1, Σ fragment area / h²)
    float area = 0.0f;     // Σ fragment area / h², not clamped (light injection averages over it)
    vec3 color{0.0f};      // opacity × area-weighted mean albedo
    vec3 normal{0.0f};     // opacity × area-weighted mean unit normal (not renormalized: Toksvig)
    vec3 emission{0.0f};   // opacity × area-weighted mean emission, W/(m²·sr)
    // Area-weighted mean position of the cell's surface, cell-local in [0, 1]³. The leaf bricks
    // put the cell there (a trilinear splat onto its 8 corners), so that a surface moving through
    // a cell moves its voxel values continuously instead of jumping at the cell's faces.
    vec3 centroid{0.5f};
};

struct Voxelization {
    VoxelGrid grid;
    std::vector<VoxelCell> cells;  // sorted by morton, one per overlapped cell
    uint64_t fragments = 0;        // (triangle, cell) pairs with positive coverage
};

/// Which meshes a voxelization takes: all, the static ones (voxelized once for a sequence) or the
/// dynamic ones (Mesh::dynamic: voxelized every frame, octree/dynamic.h).
enum class MeshSet { All, Static, Dynamic };

/// Multi-threaded (triangles are binned to bricks of 32³ cells, which are voxelized in parallel,
/// each summing its fragments in triangle order); the result does not depend on the thread
/// schedule.
Voxelization voxelize(const Scene& scene, const VoxelGrid& grid);

/// The same within a memory limit (bytes; 0 = none): the binning keys, the cells as they are
/// produced and the result together; the pass stops and errors (with the resolution, what it
/// would need at least and the limit) as soon as they would exceed it.
Result<Voxelization> voxelize(const Scene& scene, const VoxelGrid& grid, uint64_t maxBytes,
                              MeshSet meshes = MeshSet::All);

/// The cells of two voxelizations of one grid as one (voxelize/merge.cpp): a cell in both gets
/// their summed area and the area-weighted means of its attributes, as if its fragments had been
/// voxelized together (equal up to float rounding: the sums are taken in another order). Cells in
/// one only are copied bit for bit.
Voxelization mergeVoxelizations(const Voxelization& a, const Voxelization& b);
/// The same into `out`, re-using its memory (a frame loop merges into last frame's buffer: no new
/// pages to fault in).
void mergeVoxelizations(const Voxelization& a, const Voxelization& b, Voxelization& out);

/// The exact overlap test, exposed for tests: triangle (voxel coordinates) against the half-open
/// unit cell at integer coordinates `cell`.
bool triangleOverlapsCell(const vec3 tri[3], ivec3 cell);

/// Area (in voxel units², i.e. × h² for m²) of the triangle clipped to the closed unit cell.
/// Areas below kMinFragmentArea are returned as 0.
float clippedArea(const vec3 tri[3], ivec3 cell);

/// Clipped areas (voxel units²) below this are zero. A triangle that touches a cell only along an
/// edge or at a point has a clipped polygon of zero area, but the intersection points computed in
/// double precision leave rounding noise of about 1e-13 (coordinates up to 1024); the threshold is
/// far above that noise and far below any coverage that matters (2^-30 of a cell face).
/// A fragment is a (triangle, cell) pair with triangleOverlapsCell and clippedArea > 0.
inline constexpr double kMinFragmentArea = 0x1p-30;

}  // namespace vct
