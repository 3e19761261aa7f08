// Surface voxelization of the scene into the R³ grid: paper §4.1 (Crassin et al. 2011) and its
// detailed version, OpenGL Insights ch. 22 (Crassin & Green). The GPU version rasterizes each
// triangle along its dominant axis with conservative rasterization and writes one fragment per
// covered voxel; here every (triangle, cell) pair is decided exactly instead: triangle/box
// overlap by the separating-axis theorem (Akenine-Möller 2001) with half-open cells, and the
// fragment's coverage is the area of the triangle clipped to the cell (Sutherland–Hodgman).
// Fragments of one cell are merged (area-weighted means, premultiplied by opacity) into the
// VoxelCell that the octree (§4.1) is built from.
//
// Parallelism and determinism: the grid is cut into bricks of 32³ cells, and an aligned brick is
// a contiguous range of Morton codes. Triangles are binned to the bricks they touch; each brick
// is then voxelized by one task that visits its triangles in scene order and sums into a dense
// brick-local accumulator. So every cell's sums are taken in triangle order whatever the thread
// schedule, the bricks come out in Morton order without a global sort, and no per-fragment data
// is ever stored.
#include "vct/voxelize/voxelize.h"

#include "vct/core/memory.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "vct/core/check.h"

namespace vct {
namespace {

using glm::dvec3;

constexpr int kMinResolution = 16;
constexpr int kMaxResolution = 1024;
// Bricks of 32³ cells: a brick's accumulator (40 bytes a cell) is 1.3 MB, about one core's L2, and
// a Sponza-sized scene still splits into thousands of tasks at R = 512.
constexpr int kBrickLog2 = 5;
// Bricks are tested against triangles with this much slack (voxel units) so that rounding in the
// separating-axis test can never drop a brick that a triangle touches; a spare brick costs a few
// clips, a missing one would lose coverage.
constexpr double kBrickSlack = 1e-3;

// A triangle clipped by the 6 planes of a box has at most 9 vertices (each plane adds at most one
// to a convex polygon). Rounding can make a nearly degenerate polygon very slightly non-convex, so
// there is room for more, and clipHalfSpace never writes past the end.
constexpr int kMaxPolygonVertices = 16;

std::string show(vec3 v) {
    return fmt::format("({}, {}, {})", v.x, v.y, v.z);
}

// ---- Morton codes ------------------------------------------------------------------------------

/// The inverse of mortonSpreadBits: gathers bits 0, 3, 6, …, 27 into the low 10 bits.
uint32_t compactBits(uint32_t x) {
    x &= 0x09249249u;
    x = (x | (x >> 2)) & 0x030c30c3u;
    x = (x | (x >> 4)) & 0x0300f00fu;
    x = (x | (x >> 8)) & 0x030000ffu;
    x = (x | (x >> 16)) & 0x000003ffu;
    return x;
}

// ---- separating axes ---------------------------------------------------------------------------

/// An axis with fewer than two non-zero components is a box face normal (or zero). Those are
/// left to the face tests, which compare the float coordinates exactly; doing them again in
/// rounded arithmetic could separate a triangle lying in a face plane from its own layer.
bool isFaceOrZeroAxis(const dvec3& a) {
    return int(a.x != 0.0) + int(a.y != 0.0) + int(a.z != 0.0) < 2;
}

/// The triangle side of the separating-axis test (Akenine-Möller 2001), set up once per triangle:
/// the triangle's bounds (the 3 box-normal axes) and its projection intervals on the triangle
/// normal and the 9 edge × box-edge axes. Computed in double from the float vertices, so edge
/// vectors are exact and the projections carry only rounding far below a cell.
class TriangleBoxTest {
  public:
    explicit TriangleBoxTest(const vec3 tri[3]) {
        finite_ = isFinite(tri[0]) && isFinite(tri[1]) && isFinite(tri[2]);
        min_ = dvec3(glm::min(tri[0], glm::min(tri[1], tri[2])));
        max_ = dvec3(glm::max(tri[0], glm::max(tri[1], tri[2])));
        if (!finite_) return;
        const dvec3 v[3] = {dvec3(tri[0]), dvec3(tri[1]), dvec3(tri[2])};
        const dvec3 e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
        // A degenerate triangle (segment, point) has a zero normal and zero edges; those axes are
        // skipped, and the remaining ones are still a complete set for a segment or a point.
        addAxis(glm::cross(e[0], e[1]), v);
        for (const dvec3& edge : e) {
            addAxis(dvec3(0.0, edge.z, -edge.y), v);  // edge × X
            addAxis(dvec3(-edge.z, 0.0, edge.x), v);  // edge × Y
            addAxis(dvec3(edge.y, -edge.x, 0.0), v);  // edge × Z
        }
    }

    /// Against the half-open cell [c, c+1)³: on the box normals a triangle is separated when it
    /// ends before the cell's min face or starts at or after its max face; on the other axes only
    /// when strictly apart (touching there is a contact along an edge or at a point).
    bool overlapsCell(ivec3 cell) const {
        if (!finite_) return false;
        for (int a = 0; a < 3; ++a) {
            if (max_[a] < double(cell[a]) || min_[a] >= double(cell[a]) + 1.0) return false;
        }
        return !separatedOnOtherAxes(dvec3(cell) + 0.5, dvec3(0.5));
    }

    /// Against the closed box [lo, hi]: used to bin triangles to bricks.
    bool overlapsBox(const dvec3& lo, const dvec3& hi) const {
        if (!finite_) return false;
        for (int a = 0; a < 3; ++a) {
            if (max_[a] < lo[a] || min_[a] > hi[a]) return false;
        }
        return !separatedOnOtherAxes(0.5 * (lo + hi), 0.5 * (hi - lo));
    }

  private:
    struct Axis {
        dvec3 direction;
        double lo, hi;  // the triangle's projection
    };

    void addAxis(const dvec3& a, const dvec3 v[3]) {
        if (isFaceOrZeroAxis(a)) return;
        const double p0 = glm::dot(a, v[0]), p1 = glm::dot(a, v[1]), p2 = glm::dot(a, v[2]);
        // All three projections even where two are equal in exact arithmetic: with rounding the
        // interval only gets wider, so the test errs towards overlap.
        axes_[size_t(count_++)] = Axis{a, std::min(p0, std::min(p1, p2)), std::max(p0, std::max(p1, p2))};
    }

    bool separatedOnOtherAxes(const dvec3& centre, const dvec3& half) const {
        for (int i = 0; i < count_; ++i) {
            const Axis& axis = axes_[size_t(i)];
            const double s = glm::dot(axis.direction, centre);
            const double r = glm::dot(glm::abs(axis.direction), half);
            if (axis.lo > s + r || axis.hi < s - r) return true;
        }
        return false;
    }

    bool finite_ = false;
    dvec3 min_{0.0}, max_{0.0};
    std::array<Axis, 10> axes_{};
    int count_ = 0;
};

// ---- clipping (Sutherland–Hodgman) -------------------------------------------------------------

struct Polygon {
    std::array<dvec3, kMaxPolygonVertices> v;
    int n = 0;
};

/// Where the edge pq crosses the plane p[axis] = w. Interpolated from the endpoint with the smaller
/// coordinate on the axis, so that the neighbouring cell, which keeps the other side of the same
/// plane, gets the very same point; the coordinate on the axis is set exactly.
dvec3 crossing(const dvec3& p, const dvec3& q, int axis, double w) {
    const dvec3& a = p[axis] < q[axis] ? p : q;
    const dvec3& b = p[axis] < q[axis] ? q : p;
    const double t = (w - a[axis]) / (b[axis] - a[axis]);
    dvec3 r = a + t * (b - a);
    r[axis] = w;
    return r;
}

/// The part of `in` in the closed half-space p[axis] ≤ w (keepBelow) or p[axis] ≥ w. A vertex on
/// the plane is kept as it is, and no crossing is made for it, so that contacts stay exact.
void clipHalfSpace(const Polygon& in, int axis, double w, bool keepBelow, Polygon& out) {
    out.n = 0;
    if (in.n == 0) return;
    const auto side = [&](const dvec3& p) {  // −1 inside, 0 on the plane, +1 outside
        const double d = keepBelow ? p[axis] - w : w - p[axis];
        return int(d > 0.0) - int(d < 0.0);
    };
    const dvec3* prev = &in.v[size_t(in.n - 1)];
    int prevSide = side(*prev);
    for (int i = 0; i < in.n && out.n < kMaxPolygonVertices; ++i) {
        const dvec3& cur = in.v[size_t(i)];
        const int curSide = side(cur);
        if (prevSide * curSide < 0) out.v[size_t(out.n++)] = crossing(*prev, cur, axis, w);
        if (curSide <= 0 && out.n < kMaxPolygonVertices) out.v[size_t(out.n++)] = cur;
        prev = &cur;
        prevSide = curSide;
    }
}

/// The part of `in` in the closed slab lo ≤ p[axis] ≤ lo + 1.
void clipSlab(const Polygon& in, int axis, double lo, Polygon& out) {
    Polygon below;
    clipHalfSpace(in, axis, lo, false, below);
    clipHalfSpace(below, axis, lo + 1.0, true, out);
}

/// Area of a convex planar polygon (a fan from vertex 0); 0 below kMinFragmentArea.
double polygonArea(const Polygon& p) {
    if (p.n < 3) return 0.0;
    dvec3 total(0.0);
    for (int i = 1; i + 1 < p.n; ++i) {
        total += glm::cross(p.v[size_t(i)] - p.v[0], p.v[size_t(i + 1)] - p.v[0]);
    }
    const double area = 0.5 * glm::length(total);
    return area >= kMinFragmentArea ? area : 0.0;
}

/// The projection of a triangle's plane onto the coordinate plane most nearly parallel to it:
/// areas of polygons in the plane are `scale` × their projected areas (scale = |n| / |n_d| ≤ √3),
/// which costs a 2D cross product per fan triangle instead of a 3D one.
struct PlaneProjection {
    int u = 0, v = 1;  // the two axes kept
    double scale = 1.0;

    explicit PlaneProjection(const dvec3& normal) {
        const dvec3 a = glm::abs(normal);
        const int d = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
        u = (d + 1) % 3;
        v = (d + 2) % 3;
        scale = glm::length(normal) / a[d];
    }
};

/// polygonArea for a polygon in the plane of `projection`, and, when the area is not 0, the
/// polygon's area centroid.
double planarPolygonArea(const Polygon& p, const PlaneProjection& projection, dvec3& centroid) {
    if (p.n < 3) return 0.0;
    const int u = projection.u, v = projection.v;
    const dvec3& a = p.v[0];
    dvec3 sum(0.0);
    double twice = 0.0;  // signed, twice the projected area
    for (int i = 1; i + 1 < p.n; ++i) {
        const dvec3& b = p.v[size_t(i)];
        const dvec3& c = p.v[size_t(i + 1)];
        const double w = (b[u] - a[u]) * (c[v] - a[v]) - (b[v] - a[v]) * (c[u] - a[u]);
        sum += w * (a + b + c);
        twice += w;
    }
    const double area = 0.5 * std::abs(twice) * projection.scale;
    if (!(area >= kMinFragmentArea)) return 0.0;
    centroid = sum / (3.0 * twice);
    return area;
}

/// The cells [lo, hi] of one axis, within [first, last], in which a closed interval [mn, mx] of a
/// triangle (or clipped polygon) can have a piece of positive area under the half-open rule:
/// floor(mn) .. floor(mx), except that cell floor(mx) is left out when mx is an integer above mn,
/// because the piece in [mx, mx + 1) is then a segment or a point. A flat interval (mn = mx = k)
/// keeps cell k: a triangle in the plane x = k belongs to layer k.
struct CellSpan {
    int lo, hi;  // inclusive; empty when lo > hi
};
CellSpan cellSpan(double mn, double mx, int first, int last) {
    const double top = std::floor(mx);
    const double lo = std::floor(mn);
    const double hi = top == mx && mx > mn ? top - 1.0 : top;
    // Clamped before the conversion so that coordinates far outside the grid cannot overflow.
    return {int(std::clamp(lo, double(first), double(last) + 1.0)),
            int(std::clamp(hi, double(first) - 1.0, double(last)))};
}

CellSpan axisSpan(const Polygon& p, int axis, int first, int last) {
    double mn = p.v[0][axis], mx = mn;
    for (int i = 1; i < p.n; ++i) {
        mn = std::min(mn, p.v[size_t(i)][axis]);
        mx = std::max(mx, p.v[size_t(i)][axis]);
    }
    return cellSpan(mn, mx, first, last);
}

// ---- materials ---------------------------------------------------------------------------------

/// True when the triangle's material is a hole everywhere (an alpha mask without a texture, or
/// without UVs, whose factor is below the cutoff): it produces no fragments.
bool isConstantHole(const Material& mat, const Mesh& mesh) {
    return mat.alphaMask && (mat.alphaTexture < 0 || mesh.uvs.empty()) && mat.alphaFactor < mat.alphaCutoff;
}

/// A triangle's material at points of the triangle, with the rules of makeSurfacePoint
/// (render/surface.cpp): albedo factor × albedo texture × vertex colour, the metallic workflow's
/// albedo = base·(1 − metallic), emission factor × emission texture (only when the factor is not
/// zero), and for alpha masks the rule of RayScene::isHole (alpha = factor × texture channel, a
/// hole below the cutoff). Textures are sampled at the mip level whose texel footprint is nearest
/// to one cell: the level of detail is computed as in surface.cpp from the triangle's texels per
/// unit area (a cell's footprint on the surface is its edge h, without the viewing-angle term of a
/// camera ray) and rounded, so that one bilinear lookup is made instead of two (trilinear): the
/// texture lookups are a large part of the voxelizer's time.
class TriangleShader {
  public:
    /// `q`: the triangle's vertices in voxel coordinates relative to some origin, the one of the
    /// points that are passed in later.
    TriangleShader(const Scene& scene, const Mesh& mesh, uint32_t triangle, const dvec3 q[3])
        : scene_(scene),
          mesh_(mesh),
          mat_(material(scene, mesh, triangle)),
          idx_(&mesh.indices[3 * size_t(triangle)]) {
        q0_ = q[0];
        e1_ = q[1] - q[0];
        e2_ = q[2] - q[0];
        n_ = glm::cross(e1_, e2_);
        const double n2 = glm::dot(n_, n_);
        invN2_ = n2 > 0.0 ? 1.0 / n2 : 0.0;
        hasUv_ = !mesh.uvs.empty();
        if (hasUv_) {
            t0_ = mesh.uvs[idx_[0]];
            t1_ = mesh.uvs[idx_[1]];
            t2_ = mesh.uvs[idx_[2]];
            const vec2 duv1 = t1_ - t0_, duv2 = t2_ - t0_;
            const double uvArea2 = std::abs(double(duv1.x) * duv2.y - double(duv2.x) * duv1.y);
            const double area2 = std::sqrt(n2);  // in voxel units: the footprint is 1
            // log2(footprint · sqrt(uv area / area)) as in surface.cpp; −100 = the finest level.
            lodBias_ = uvArea2 > 0.0 && area2 > 0.0 ? float(0.5 * std::log2(uvArea2 / area2)) : -100.0f;
        }
        emissive_ = maxComponent(mat_.emission) > 0.0f;
    }

    /// Barycentrics (of vertices 1 and 2) of a point of the triangle's plane, clamped into the
    /// triangle so that rounding cannot extrapolate UVs or colours.
    vec2 barycentrics(const dvec3& p) const {
        const dvec3 d = p - q0_;
        double u = glm::dot(glm::cross(d, e2_), n_) * invN2_;
        double v = glm::dot(glm::cross(e1_, d), n_) * invN2_;
        u = std::max(u, 0.0);
        v = std::max(v, 0.0);
        if (u + v > 1.0) {
            const double s = u + v;
            u /= s;
            v /= s;
        }
        return vec2(float(u), float(v));
    }

    vec3 albedo(vec2 b) const {
        vec3 base = mat_.albedo;
        if (mat_.albedoTexture >= 0 && hasUv_) base *= vec3(sample(mat_.albedoTexture, uv(b), 0.0f));
        if (!mesh_.colors.empty()) {
            base *= (1.0f - b.x - b.y) * mesh_.colors[idx_[0]] + b.x * mesh_.colors[idx_[1]] +
                    b.y * mesh_.colors[idx_[2]];
        }
        if (mat_.metallicWorkflow) {
            float metallic = mat_.metallic;
            if (mat_.metallicRoughnessTexture >= 0 && hasUv_) {
                metallic *= sample(mat_.metallicRoughnessTexture, uv(b), 0.0f).z;
            }
            base *= 1.0f - metallic;
        }
        return base;
    }

    vec3 emission(vec2 b) const {
        if (!emissive_) return vec3(0.0f);
        vec3 e = mat_.emission;
        if (mat_.emissionTexture >= 0 && hasUv_) e *= vec3(sample(mat_.emissionTexture, uv(b), 0.0f));
        return e;
    }

    /// The fraction of the polygon that is not a hole, estimated from 4 points: the centroid and
    /// the midpoints between it and the polygon's vertices 0, ⌊n/3⌋ and ⌊2n/3⌋ (spread around the
    /// polygon). The mask is sampled one mip level finer than the other textures: each point
    /// stands for about a quarter of the cell's polygon, half a cell across, and thresholding a
    /// coarser (averaged) level would turn a fine mask into all-holes or no holes.
    float coverage(const Polygon& poly, const dvec3& centroid) const {
        if (!mat_.alphaMask) return 1.0f;
        if (mat_.alphaTexture < 0 || !hasUv_) return mat_.alphaFactor < mat_.alphaCutoff ? 0.0f : 1.0f;
        int kept = int(!isHole(centroid));
        for (int k = 0; k < 3; ++k) kept += int(!isHole(0.5 * (centroid + poly.v[size_t(k * poly.n / 3)])));
        return float(kept) * 0.25f;
    }

  private:
    static const Material& material(const Scene& scene, const Mesh& mesh, uint32_t triangle) {
        const uint32_t id = mesh.materialIds[triangle];
        VCT_CHECK_LT(id, scene.materials.size());
        return scene.materials[id];
    }

    vec2 uv(vec2 b) const { return (1.0f - b.x - b.y) * t0_ + b.x * t1_ + b.y * t2_; }

    vec4 sample(int texture, vec2 at, float lodOffset) const {
        const Texture& t = scene_.textures[size_t(texture)];
        const float lod = lodBias_ + t.halfLog2Texels;
        return t.sample(at, std::round(lod) + lodOffset);
    }

    bool isHole(const dvec3& p) const {
        const float alpha =
                mat_.alphaFactor * sample(mat_.alphaTexture, uv(barycentrics(p)), -1.0f)[mat_.alphaChannel];
        return alpha < mat_.alphaCutoff;
    }

    const Scene& scene_;
    const Mesh& mesh_;
    const Material& mat_;
    const uint32_t* idx_;
    dvec3 q0_, e1_, e2_, n_;
    double invN2_ = 0.0;
    bool hasUv_ = false;
    bool emissive_ = false;
    vec2 t0_{0.0f}, t1_{0.0f}, t2_{0.0f};
    float lodBias_ = -100.0f;
};

// ---- the voxelizer -----------------------------------------------------------------------------

/// A triangle of the scene with its vertices in voxel coordinates.
struct SceneTriangle {
    uint32_t mesh = 0;
    uint32_t local = 0;  // index within the mesh
    vec3 v[3];
};

/// Sums of one cell's fragments, each quantity × area; one cache line or two per fragment.
struct CellSums {
    float area = 0.0f;
    vec3 albedo{0.0f}, normal{0.0f}, emission{0.0f}, centroid{0.0f};
};

/// Sums of one brick's fragments, indexed by the cell's brick-local Morton code.
struct BrickAccumulator {
    std::vector<CellSums> sums;
    std::vector<uint64_t> occupied;  // one bit per cell

    explicit BrickAccumulator(size_t cells) : sums(cells), occupied((cells + 63) / 64, 0) {}
};

/// Where one thread's brick tasks put their merged cells until the total is known: chunks of
/// uninitialised, huge-page-aligned memory, so that nothing is reallocated or written twice.
class CellArena {
  public:
    CellArena() = default;
    CellArena(const CellArena&) = delete;
    CellArena& operator=(const CellArena&) = delete;
    ~CellArena() {
        for (VoxelCell* chunk : chunks_)
            ::operator delete(chunk, kChunkBytes, std::align_val_t(kHugePageBytes));
    }

    /// Room for `count` cells (at most a brick's worth), contiguous; a new chunk's bytes are added
    /// to `total`.
    VoxelCell* allocate(size_t count, std::atomic<uint64_t>& total) {
        VCT_CHECK_LE(count, kChunkCells);
        if (chunks_.empty() || used_ + count > kChunkCells) {
            total += kChunkBytes;
            void* memory = ::operator new(kChunkBytes, std::align_val_t(kHugePageBytes));
            adviseHugePages(memory, kChunkBytes);
            chunks_.push_back(static_cast<VoxelCell*>(memory));
            used_ = 0;
        }
        VoxelCell* out = chunks_.back() + used_;
        used_ += count;
        return out;
    }

  private:
    // 4 MB: more than a full brick (32³ cells of 60 bytes, 1.9 MB). Whole huge pages: the bytes of
    // a whole number of cells (4 bytes short of 4 MB) would leave the second huge page unadvised,
    // first touched in 4 KB pages, and those page faults would be most of the voxelization's.
    static constexpr size_t kChunkBytes = 2 * kHugePageBytes;
    static constexpr size_t kChunkCells = kChunkBytes / sizeof(VoxelCell);
    std::vector<VoxelCell*> chunks_;
    size_t used_ = 0;
};

class Voxelizer {
  public:
    Voxelizer(const Scene& scene, const VoxelGrid& grid, uint64_t maxBytes, MeshSet meshes)
        : scene_(scene), grid_(grid), maxBytes_(maxBytes) {
        selected_.resize(scene.meshes.size());
        for (size_t m = 0; m < scene.meshes.size(); ++m)
            selected_[m] = meshes == MeshSet::All || (meshes == MeshSet::Dynamic) == scene.meshes[m].dynamic;
        brickLog2_ = std::min(kBrickLog2, std::countr_zero(unsigned(grid.resolution)));
        brickSide_ = 1 << brickLog2_;
        firstTriangle_.push_back(0);
        for (const Mesh& mesh : scene.meshes)
            firstTriangle_.push_back(firstTriangle_.back() + mesh.triangleCount());
        // Triangle indices are packed into 32 bits of the binning keys.
        VCT_CHECK_LE(firstTriangle_.back(), uint64_t(std::numeric_limits<uint32_t>::max()));
        voxelPositions_.resize(scene.meshes.size());
        tbb::parallel_for(size_t(0), scene.meshes.size(), [&](size_t m) {
            if (!selected_[m]) return;
            const Mesh& mesh = scene.meshes[m];
            std::vector<vec3>& out = voxelPositions_[m];
            out.resize(mesh.positions.size());
            tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 4096), [&](const auto& r) {
                for (size_t i = r.begin(); i < r.end(); ++i) {
                    // The same world position as Scene::worldBounds computes.
                    out[i] = grid.voxelFromWorld(vec3(mesh.worldFromObject * vec4(mesh.positions[i], 1.0f)));
                }
            });
        });
    }

    Result<Voxelization> run() {
        Voxelization result;
        result.grid = grid_;
        const std::vector<uint64_t> keys = binTriangles();
        // The memory limit: the binning keys, the cells in the threads' arenas, then the result
        // (a copy of the cells); checked as the arenas grow, so that the pass stops at the limit.
        std::atomic<uint64_t> bytes{keys.size() * sizeof(uint64_t)};
        auto over = [&](uint64_t need) { return maxBytes_ > 0 && need > maxBytes_; };
        if (over(bytes)) return limitError(bytes);

        struct Brick {
            uint32_t morton;
            size_t begin, end;  // its range of keys
        };
        std::vector<Brick> bricks;
        for (size_t i = 0; i < keys.size();) {
            const auto morton = uint32_t(keys[i] >> 32);
            size_t j = i + 1;
            while (j < keys.size() && uint32_t(keys[j] >> 32) == morton) ++j;
            bricks.push_back(Brick{morton, i, j});
            i = j;
        }

        const size_t brickCells = size_t(1) << (3 * brickLog2_);
        tbb::enumerable_thread_specific<BrickAccumulator> accumulators(
                [&] { return BrickAccumulator(brickCells); });
        tbb::enumerable_thread_specific<CellArena> arenas;
        struct Output {
            VoxelCell* cells = nullptr;
            size_t count = 0;
        };
        std::vector<Output> outputs(bricks.size());
        std::atomic<uint64_t> fragments{0};
        tbb::parallel_for(tbb::blocked_range<size_t>(0, bricks.size(), 1), [&](const auto& r) {
            BrickAccumulator& acc = accumulators.local();
            CellArena& arena = arenas.local();
            for (size_t b = r.begin(); b < r.end(); ++b) {
                if (over(bytes)) return;  // the error below; the rest is not worth computing
                const Brick& brick = bricks[b];
                uint64_t count = 0;
                for (size_t k = brick.begin; k < brick.end; ++k) {
                    count += voxelizeInBrick(triangle(uint32_t(keys[k])), brick.morton, acc);
                }
                outputs[b].count = occupiedCount(acc);
                outputs[b].cells = arena.allocate(outputs[b].count, bytes);
                emit(brick.morton, acc, outputs[b].cells);
                fragments += count;
            }
        });
        result.fragments = fragments;

        if (over(bytes)) return limitError(bytes);
        std::vector<size_t> offsets(bricks.size() + 1, 0);
        for (size_t b = 0; b < bricks.size(); ++b) offsets[b + 1] = offsets[b] + outputs[b].count;
        if (over(bytes + offsets.back() * sizeof(VoxelCell)))
            return limitError(bytes + offsets.back() * sizeof(VoxelCell));
        result.cells.reserve(offsets.back());
        adviseHugePages(result.cells.data(), offsets.back() * sizeof(VoxelCell));
        result.cells.resize(offsets.back());
        tbb::parallel_for(size_t(0), bricks.size(), [&](size_t b) {
            std::copy_n(outputs[b].cells, outputs[b].count,
                        result.cells.begin() + std::ptrdiff_t(offsets[b]));
        });
        return result;
    }

  private:
    Error limitError(uint64_t need) const {
        return Error{
                fmt::format("voxelization at R = {} would need more than {:.1f} MiB, over the limit of "
                            "{:.1f} MiB (--max-memory); lower the voxel resolution",
                            grid_.resolution, double(need) / 1048576.0, double(maxBytes_) / 1048576.0)};
    }

    SceneTriangle triangle(uint32_t global) const {
        const auto it = std::upper_bound(firstTriangle_.begin(), firstTriangle_.end(), uint64_t(global));
        const auto mesh = uint32_t(it - firstTriangle_.begin() - 1);
        return triangle(mesh, uint32_t(global - firstTriangle_[mesh]));
    }

    SceneTriangle triangle(uint32_t mesh, uint32_t local) const {
        SceneTriangle t;
        t.mesh = mesh;
        t.local = local;
        const uint32_t* idx = &scene_.meshes[mesh].indices[3 * size_t(local)];
        for (int k = 0; k < 3; ++k) t.v[k] = voxelPositions_[mesh][idx[k]];
        return t;
    }

    /// Whether the triangle can produce fragments at all: finite, of non-zero area (a degenerate
    /// triangle, a segment or a point, covers no area), and not a hole everywhere.
    bool producesFragments(const SceneTriangle& t) const {
        if (!isFinite(t.v[0]) || !isFinite(t.v[1]) || !isFinite(t.v[2])) return false;
        const dvec3 n = glm::cross(dvec3(t.v[1]) - dvec3(t.v[0]), dvec3(t.v[2]) - dvec3(t.v[0]));
        if (n == dvec3(0.0)) return false;
        const Mesh& mesh = scene_.meshes[t.mesh];
        const uint32_t id = mesh.materialIds[t.local];
        VCT_CHECK_LT(id, scene_.materials.size());
        return !isConstantHole(scene_.materials[id], mesh);
    }

    /// The clamped cell box of a triangle, per axis with the half-open rule of cellSpan.
    std::array<CellSpan, 3> cellBox(const SceneTriangle& t, ivec3 first, ivec3 last) const {
        std::array<CellSpan, 3> box{};
        for (int a = 0; a < 3; ++a) {
            const double mn = std::min(t.v[0][a], std::min(t.v[1][a], t.v[2][a]));
            const double mx = std::max(t.v[0][a], std::max(t.v[1][a], t.v[2][a]));
            box[size_t(a)] = cellSpan(mn, mx, first[a], last[a]);
        }
        return box;
    }

    static bool isEmpty(const std::array<CellSpan, 3>& box) {
        return box[0].lo > box[0].hi || box[1].lo > box[1].hi || box[2].lo > box[2].hi;
    }

    /// Keys (brick Morton code << 32 | global triangle index) for every brick that a triangle's
    /// cell box reaches and that the triangle touches, sorted. The keys are unique, so the order
    /// in which the threads found them does not matter.
    std::vector<uint64_t> binTriangles() const {
        tbb::enumerable_thread_specific<std::vector<uint64_t>> found;
        tbb::parallel_for(size_t(0), scene_.meshes.size(), [&](size_t m) {
            if (!selected_[m]) return;
            const tbb::blocked_range<size_t> all(0, scene_.meshes[m].triangleCount(), 1024);
            tbb::parallel_for(all, [&](const tbb::blocked_range<size_t>& range) {
                std::vector<uint64_t>& keys = found.local();
                for (size_t local = range.begin(); local < range.end(); ++local) {
                    binTriangle(uint32_t(m), uint32_t(local), keys);
                }
            });
        });
        std::vector<uint64_t> keys;
        for (const std::vector<uint64_t>& part : found) keys.insert(keys.end(), part.begin(), part.end());
        tbb::parallel_sort(keys.begin(), keys.end());
        return keys;
    }

    void binTriangle(uint32_t mesh, uint32_t local, std::vector<uint64_t>& keys) const {
        const SceneTriangle t = triangle(mesh, local);
        if (!producesFragments(t)) return;
        const auto box = cellBox(t, ivec3(0), ivec3(grid_.resolution - 1));
        if (isEmpty(box)) return;
        const ivec3 lo = ivec3(box[0].lo, box[1].lo, box[2].lo) >> brickLog2_;
        const ivec3 hi = ivec3(box[0].hi, box[1].hi, box[2].hi) >> brickLog2_;
        const uint64_t global = firstTriangle_[mesh] + local;
        const TriangleBoxTest test(t.v);
        for (int z = lo.z; z <= hi.z; ++z) {
            for (int y = lo.y; y <= hi.y; ++y) {
                for (int x = lo.x; x <= hi.x; ++x) {
                    const dvec3 min = dvec3(ivec3(x, y, z) * brickSide_) - kBrickSlack;
                    const dvec3 max = min + (double(brickSide_) + 2.0 * kBrickSlack);
                    if (lo != hi && !test.overlapsBox(min, max)) continue;
                    const uint64_t brick = mortonEncode(uint32_t(x), uint32_t(y), uint32_t(z));
                    keys.push_back(brick << 32 | global);
                }
            }
        }
    }

    /// Adds the fragments of one triangle in one brick to the accumulator; returns their number.
    /// The candidate cells come from clipping: the triangle is clipped to each x slab of the cell
    /// box, the slab's polygon to each y row of its own extent, and that to each z cell, so the
    /// clipped polygon of a cell is computed once and only near-surface cells are visited.
    uint64_t voxelizeInBrick(const SceneTriangle& t, uint32_t brickMorton, BrickAccumulator& acc) const {
        const ivec3 first = mortonDecode(brickMorton) * brickSide_;
        const ivec3 last = glm::min(first + (brickSide_ - 1), ivec3(grid_.resolution - 1));
        const auto box = cellBox(t, first, last);
        if (isEmpty(box)) return 0;

        // Relative to the brick's corner: exact in double (differences of floats and integers),
        // and the slab planes are small integers.
        const dvec3 origin(first);
        const dvec3 q[3] = {dvec3(t.v[0]) - origin, dvec3(t.v[1]) - origin, dvec3(t.v[2]) - origin};
        const Mesh& mesh = scene_.meshes[t.mesh];
        const TriangleShader shader(scene_, mesh, t.local, q);
        const TriangleBoxTest test(t.v);
        // The geometric normal from the winding, as in surface.cpp (the voxel transform is a
        // uniform positive scale, so the direction is the world one).
        const dvec3 cross = glm::cross(q[1] - q[0], q[2] - q[0]);
        const vec3 normal = vec3(glm::normalize(cross));
        const PlaneProjection projection(cross);

        Polygon tri;
        tri.n = 3;
        tri.v[0] = q[0];
        tri.v[1] = q[1];
        tri.v[2] = q[2];
        Polygon slab, row, cell;
        uint64_t count = 0;
        for (int x = box[0].lo; x <= box[0].hi; ++x) {
            clipSlab(tri, 0, double(x - first.x), slab);
            if (slab.n < 3) continue;
            CellSpan ys = axisSpan(slab, 1, 0, last.y - first.y);
            ys.lo = std::max(ys.lo + first.y, box[1].lo);
            ys.hi = std::min(ys.hi + first.y, box[1].hi);
            for (int y = ys.lo; y <= ys.hi; ++y) {
                clipSlab(slab, 1, double(y - first.y), row);
                if (row.n < 3) continue;
                CellSpan zs = axisSpan(row, 2, 0, last.z - first.z);
                zs.lo = std::max(zs.lo + first.z, box[2].lo);
                zs.hi = std::min(zs.hi + first.z, box[2].hi);
                for (int z = zs.lo; z <= zs.hi; ++z) {
                    clipSlab(row, 2, double(z - first.z), cell);
                    dvec3 centroid;
                    const double area = planarPolygonArea(cell, projection, centroid);
                    if (area == 0.0 || !test.overlapsCell(ivec3(x, y, z))) continue;
                    const float a = float(area) * shader.coverage(cell, centroid);
                    if (a == 0.0f) continue;
                    const vec2 b = shader.barycentrics(centroid);
                    const auto i = size_t(mortonEncode(uint32_t(x - first.x), uint32_t(y - first.y),
                                                       uint32_t(z - first.z)));
                    CellSums& sums = acc.sums[i];
                    sums.area += a;
                    sums.albedo += a * shader.albedo(b);
                    sums.normal += a * normal;
                    sums.emission += a * shader.emission(b);
                    sums.centroid += a * vec3(centroid - dvec3(x - first.x, y - first.y, z - first.z));
                    acc.occupied[i / 64] |= uint64_t(1) << (i % 64);
                    ++count;
                }
            }
        }
        return count;
    }

    static size_t occupiedCount(const BrickAccumulator& acc) {
        size_t n = 0;
        for (const uint64_t word : acc.occupied) n += size_t(std::popcount(word));
        return n;
    }

    /// Writes the brick's merged cells to `out` in Morton order (brick-local codes are the low bits
    /// of the global ones) and clears the accumulator for the next brick.
    void emit(uint32_t brickMorton, BrickAccumulator& acc, VoxelCell* out) const {
        const uint32_t base = brickMorton << (3 * brickLog2_);
        for (size_t w = 0; w < acc.occupied.size(); ++w) {
            for (uint64_t bits = acc.occupied[w]; bits != 0; bits &= bits - 1) {
                const size_t i = w * 64 + size_t(std::countr_zero(bits));
                CellSums& sums = acc.sums[i];
                VoxelCell c;
                c.morton = base | uint32_t(i);
                c.opacity = std::min(1.0f, sums.area);
                c.area = sums.area;
                // opacity × (Σ a·x / Σ a): area-weighted means, premultiplied.
                const float scale = c.opacity / sums.area;
                c.color = sums.albedo * scale;
                c.normal = sums.normal * scale;
                c.emission = sums.emission * scale;
                c.centroid = glm::clamp(sums.centroid / sums.area, 0.0f, 1.0f);
                *out++ = c;
                sums = CellSums{};
            }
            acc.occupied[w] = 0;
        }
    }

    const Scene& scene_;
    const VoxelGrid& grid_;
    uint64_t maxBytes_ = 0;  // 0 = no limit
    int brickLog2_ = kBrickLog2;
    int brickSide_ = 1 << kBrickLog2;
    std::vector<uint64_t> firstTriangle_;  // global index of each mesh's first triangle, + total
    std::vector<std::vector<vec3>> voxelPositions_;
    std::vector<uint8_t> selected_;  // per mesh: voxelized (MeshSet)
};

}  // namespace

Result<VoxelGrid> makeVoxelGrid(const Scene& scene, int resolution) {
    if (resolution < kMinResolution || resolution > kMaxResolution ||
        !std::has_single_bit(unsigned(resolution))) {
        return Error{fmt::format("voxel resolution {} is not a power of two in {}..{}", resolution,
                                 kMinResolution, kMaxResolution)};
    }
    // In double, so that the centre and the margin do not lose the bounds' low bits.
    dvec3 lo, hi;
    double size = 0.0;
    if (const std::optional<Bounds>& region = scene.render.voxelRegion) {
        const std::string what = fmt::format("voxel region {}..{}", show(region->min), show(region->max));
        if (!isFinite(region->min) || !isFinite(region->max)) return Error{what + " is not finite"};
        for (int a = 0; a < 3; ++a) {
            if (!(region->max[a] > region->min[a])) {
                return Error{fmt::format("{} is empty: max {} is not greater than min {} on axis {}", what,
                                         region->max[a], region->min[a], "xyz"[a])};
            }
        }
        lo = dvec3(region->min);
        hi = dvec3(region->max);
        const dvec3 extent = hi - lo;
        size = std::max(extent.x, std::max(extent.y, extent.z));
    } else {
        // Over the whole animation, so that every frame of a sequence shares this grid.
        const Bounds bounds = animatedWorldBounds(scene);
        if (bounds.empty()) return Error{"the scene has no geometry to voxelize"};
        const std::string what = fmt::format("the scene bounds {}..{}", show(bounds.min), show(bounds.max));
        if (!isFinite(bounds.min) || !isFinite(bounds.max)) return Error{what + " are not finite"};
        lo = dvec3(bounds.min);
        hi = dvec3(bounds.max);
        const dvec3 extent = hi - lo;
        const double largest = std::max(extent.x, std::max(extent.y, extent.z));
        // A flat scene (a single quad) still gets a cube; a single point has no size to give it.
        if (!(largest > 0.0)) return Error{what + " are a single point: nothing to voxelize"};
        size = largest * (1.0 + 2.0 * double(kVoxelRegionMargin));
    }
    VoxelGrid grid;
    grid.resolution = resolution;
    grid.size = float(size);
    grid.origin = vec3(0.5 * (lo + hi) - 0.5 * size);
    if (!std::isfinite(grid.size) || !isFinite(grid.origin) || !(grid.cellSize() > 0.0f)) {
        return Error{fmt::format("the voxel region (edge {} m) does not fit 32-bit floats", size)};
    }
    return grid;
}

ivec3 mortonDecode(uint32_t code) {
    return ivec3(int(compactBits(code)), int(compactBits(code >> 1)), int(compactBits(code >> 2)));
}

bool triangleOverlapsCell(const vec3 tri[3], ivec3 cell) {
    return TriangleBoxTest(tri).overlapsCell(cell);
}

float clippedArea(const vec3 tri[3], ivec3 cell) {
    if (!isFinite(tri[0]) || !isFinite(tri[1]) || !isFinite(tri[2])) return 0.0f;
    const dvec3 origin(cell);
    Polygon p;
    p.n = 3;
    for (int k = 0; k < 3; ++k) p.v[size_t(k)] = dvec3(tri[k]) - origin;
    Polygon slab, row, box;
    clipSlab(p, 0, 0.0, slab);
    clipSlab(slab, 1, 0.0, row);
    clipSlab(row, 2, 0.0, box);
    return float(polygonArea(box));
}

Result<Voxelization> voxelize(const Scene& scene, const VoxelGrid& grid, uint64_t maxBytes, MeshSet meshes) {
    VCT_CHECK(grid.resolution >= kMinResolution && grid.resolution <= kMaxResolution &&
              std::has_single_bit(unsigned(grid.resolution)));
    VCT_CHECK(std::isfinite(grid.size) && grid.size > 0.0f && isFinite(grid.origin));
    return Voxelizer(scene, grid, maxBytes, meshes).run();
}

Voxelization voxelize(const Scene& scene, const VoxelGrid& grid) {
    Result<Voxelization> v = voxelize(scene, grid, 0);
    VCT_CHECK(v.ok());  // no limit, no error
    return std::move(v).value();
}

}  // namespace vct
