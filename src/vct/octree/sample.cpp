#include "vct/octree/sample.h"

#include <algorithm>
#include <bit>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "vct/core/check.h"

namespace vct {
namespace {

using svo::kNull;

// The node at `level` containing p, or kNull where the descent meets empty space.
uint32_t descend(const Octree& o, vec3 p, int level, vec3& nodeMin, float& nodeSize) {
    const float r = float(o.grid.resolution);
    if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) return kNull;
    uint32_t n = 0;
    nodeMin = vec3(0.0f);
    nodeSize = r;
    for (int l = 0; l < level; ++l) {
        const svo::Node& node = o.nodes[n];
        if (node.children == kNull) return kNull;
        nodeSize *= 0.5f;
        const vec3 mid = nodeMin + nodeSize;
        // Half-open halves, except that the region's max face belongs to the last node.
        const uint32_t cx = p.x >= mid.x, cy = p.y >= mid.y, cz = p.z >= mid.z;
        nodeMin += vec3(float(cx), float(cy), float(cz)) * nodeSize;
        n = node.children + svo::childIndex(cx, cy, cz);
    }
    return o.nodes[n].brick == kNull ? kNull : n;
}

struct Corner {
    uint32_t offset[8];
    float weight[8];
};

// Where p falls in a node's brick: the sample (0 or 1 per axis) at the low corner of its cell of
// the 3×3×3 lattice, and the fraction of the way to the next.
struct BrickCell {
    ivec3 i0;
    vec3 f;
};

// `scale` = 2 / the node's size: a power of two, so that the sample position is exact.
inline BrickCell brickCell(vec3 p, vec3 nodeMin, float scale) {
    const vec3 s = glm::clamp((p - nodeMin) * scale, vec3(0.0f), vec3(2.0f));
    const ivec3 i0 = glm::min(ivec3(glm::floor(s)), ivec3(1));
    return BrickCell{i0, s - vec3(i0)};
}

// A fractional level's two integer levels: l0 and l0 + 1 with weights 1 − t and t (t = 0: l0
// alone, also on the leaf level). Clamped to [0, leafLevel]; a non-finite level is 0.
struct LevelPair {
    int l0;
    float t;
};

inline LevelPair levelPair(const Octree& o, float level) {
    const float l = std::isfinite(level) ? std::clamp(level, 0.0f, float(o.leafLevel)) : 0.0f;
    const int l0 = int(std::floor(l));
    const float t = l - float(l0);
    return LevelPair{l0, t > 0.0f && l0 < o.leafLevel ? t : 0.0f};
}

inline Corner trilinear(vec3 p, vec3 nodeMin, float nodeSize) {
    const auto [i0, f] = brickCell(p, nodeMin, 2.0f / nodeSize);
    Corner c;
    for (uint32_t k = 0; k < 8; ++k) {
        const uint32_t dx = k & 1, dy = (k >> 1) & 1, dz = k >> 2;
        c.offset[k] = svo::brickSampleOffset(uint32_t(i0.x) + dx, uint32_t(i0.y) + dy, uint32_t(i0.z) + dz);
        c.weight[k] = (dx ? f.x : 1.0f - f.x) * (dy ? f.y : 1.0f - f.y) * (dz ? f.z : 1.0f - f.z);
    }
    return c;
}

VoxelSample sampleLevel(const Octree& o, vec3 p, int level, const vec3* dir) {
    vec3 nodeMin;
    float nodeSize;
    const uint32_t n = descend(o, p, level, nodeMin, nodeSize);
    VoxelSample out;
    if (n == kNull) return out;
    const uint32_t brick = o.nodes[n].brick;
    const Corner c = trilinear(p, nodeMin, nodeSize);
    const BrickPool& b = o.bricks;
    const bool color = b.hasColor();  // else the colour stays zero (OctreeOptions::color)
    for (int k = 0; k < 8; ++k) {
        const size_t s = svo::brickSampleIndex(brick, c.offset[k]);
        const float w = c.weight[k];
        out.opacity += w * b.surface[s].opacity;
        if (color) out.color += w * vec3(b.color[s]);
        out.normal += w * vec3(b.surface[s].normal);
        out.emission += w * vec3(b.light[s].emission);
        out.radiance += w * vec3(b.light[s].radiance);
        out.lightDir += w * vec3(b.surface[s].lightDir);
    }
    out.isoOpacity = out.opacity;
    if (dir && o.anisotropic && level < o.leafLevel) {
        // Replace the composited attributes with the directional blend.
        const vec3 d2 = *dir * *dir;
        const uint32_t faces[3] = {dir->x >= 0.0f ? svo::kPosX : svo::kNegX,
                                   dir->y >= 0.0f ? svo::kPosY : svo::kNegY,
                                   dir->z >= 0.0f ? svo::kPosZ : svo::kNegZ};
        const DirectionalPool& d = o.directional;
        out.opacity = 0.0f;
        if (color) out.color = vec3(0.0f);
        out.emission = out.radiance = vec3(0.0f);
        for (int axis = 0; axis < 3; ++axis) {
            if (d2[axis] == 0.0f) continue;
            for (int k = 0; k < 8; ++k) {
                const size_t s = svo::directionalIndex(brick, faces[axis], c.offset[k]);
                const float w = c.weight[k] * d2[axis];
                out.opacity += w * d.opacityRadiance[s].opacity;
                if (color) out.color += w * vec3(d.color[s]);
                out.emission += w * vec3(d.emission[s]);
                out.radiance += w * vec3(d.opacityRadiance[s].radiance);
            }
        }
    }
    return out;
}

// Between two levels, for both sample kinds (ConeSample has no colour).
template <typename Sample>
Sample lerp(const Sample& a, const Sample& b, float t) {
    Sample r;
    r.opacity = a.opacity + (b.opacity - a.opacity) * t;
    r.isoOpacity = a.isoOpacity + (b.isoOpacity - a.isoOpacity) * t;
    if constexpr (requires { r.color; }) r.color = glm::mix(a.color, b.color, t);
    r.normal = glm::mix(a.normal, b.normal, t);
    r.emission = glm::mix(a.emission, b.emission, t);
    r.radiance = glm::mix(a.radiance, b.radiance, t);
    r.lightDir = glm::mix(a.lightDir, b.lightDir, t);
    return r;
}

VoxelSample sampleAt(const Octree& o, vec3 p, float level, const vec3* dir) {
    const auto [l0, t] = levelPair(o, level);
    const VoxelSample a = sampleLevel(o, p, l0, dir);
    if (t == 0.0f) return a;
    return lerp(a, sampleLevel(o, p, l0 + 1, dir), t);
}

// --- ConeSampler --------------------------------------------------------------------------------

// The three faces a direction looks at, and the squared components that blend them.
struct FaceBlend {
    uint32_t face[3];
    vec3 d2;
};

FaceBlend faceBlend(vec3 dir) {
    return FaceBlend{{dir.x >= 0.0f ? svo::kPosX : svo::kNegX, dir.y >= 0.0f ? svo::kPosY : svo::kNegY,
                      dir.z >= 0.0f ? svo::kPosZ : svo::kNegZ},
                     dir * dir};
}

// The scalar path: sampleLevel's sums, in its order, for the fields a cone reads.
ConeSample coneBrickScalar(const Octree& o, uint32_t brick, const Corner& c, const FaceBlend* blend) {
    const BrickPool& b = o.bricks;
    ConeSample out;
    for (int k = 0; k < 8; ++k) {
        const size_t s = svo::brickSampleIndex(brick, c.offset[k]);
        const float w = c.weight[k];
        out.opacity += w * b.surface[s].opacity;
        out.normal += w * vec3(b.surface[s].normal);
        if (!blend) {
            if (o.emissive) out.emission += w * vec3(b.light[s].emission);
            out.radiance += w * vec3(b.light[s].radiance);
        }
        out.lightDir += w * vec3(b.surface[s].lightDir);
    }
    out.isoOpacity = out.opacity;
    if (!blend) return out;
    const DirectionalPool& d = o.directional;
    out.opacity = 0.0f;
    for (int axis = 0; axis < 3; ++axis) {
        if (blend->d2[axis] == 0.0f) continue;
        for (int k = 0; k < 8; ++k) {
            const size_t s = svo::directionalIndex(brick, blend->face[axis], c.offset[k]);
            const float w = c.weight[k] * blend->d2[axis];
            out.opacity += w * d.opacityRadiance[s].opacity;
            if (o.emissive) out.emission += w * vec3(d.emission[s]);
            out.radiance += w * vec3(d.opacityRadiance[s].radiance);
        }
    }
    return out;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define VCT_AVX2 __attribute__((target("avx2,fma,f16c")))

// The 8 corners are 4 rows (dy, dz) of 2 x-neighbours, the rows at sample offsets 0, 3, 9 and 12
// from the low corner. A lookup's weight factors: per row the (y, z) weight times the level's
// share, and per x-neighbour 1 − f.x and f.x, which are applied after the rows are summed (a
// corner's weight is never formed: Σ_r w_r (a x0_r + b x1_r) = a Σ_r w_r x0_r + b Σ_r w_r x1_r).
// A 16-byte record (8 halves) widens to one register; a row of 8-byte records (OpacityRadiance)
// is one 16-byte load, the x0 record in lanes 0..3 and the x1 one in 4..7, weighted by
// (a ×4, b ×4); a row of Half3 (directional emission) is 6 consecutive halves, read with one
// masked load (the mask keeps the load inside the row, so it never reads past a pool's end),
// weighted by (a ×3, b ×3, 0, 0). Rows are summed in two pairs: one chain of 8 dependent FMAs
// would be the lookup's latency.
constexpr uint32_t kRowOffset[4] = {svo::brickSampleOffset(0, 0, 0), svo::brickSampleOffset(0, 1, 0),
                                    svo::brickSampleOffset(0, 0, 1), svo::brickSampleOffset(0, 1, 1)};

struct RowWeights {
    __m256 row[4];  // each row's (y, z) weight × share in all lanes
    float a, b;     // the x0 and x1 weights
};

// 8 halves: a 16-byte record, or two consecutive 8-byte records (a row's x0 and x1).
template <typename Record>
VCT_AVX2 inline __m256 widenRecord(const Record* r) {
    static_assert(sizeof(Record) == 16 || sizeof(Record) == 8);
    return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r)));
}

// Σ_r w_r × row r, given the four rows widened. (No lambdas in these kernels: a lambda does not
// take its function's target attribute, and without -march=x86-64-v3 its intrinsics do not
// compile.)
VCT_AVX2 inline __m256 weightedRows(const RowWeights& w, __m256 row0, __m256 row1, __m256 row2, __m256 row3) {
    const __m256 lo = _mm256_fmadd_ps(row1, w.row[1], _mm256_mul_ps(row0, w.row[0]));
    const __m256 hi = _mm256_fmadd_ps(row3, w.row[3], _mm256_mul_ps(row2, w.row[2]));
    return _mm256_add_ps(lo, hi);
}

// Σ_r w_r × row r's record at x-offset dx (16-byte records), or its pair of 8-byte records.
template <typename Record>
VCT_AVX2 inline __m256 rowSum(const Record* corner0, const RowWeights& w, uint32_t dx) {
    const Record* c = corner0 + dx;
    return weightedRows(w, widenRecord(c + kRowOffset[0]), widenRecord(c + kRowOffset[1]),
                        widenRecord(c + kRowOffset[2]), widenRecord(c + kRowOffset[3]));
}

// Σ over the 8 corners of weight × record, for 16-byte records: lane i is half i of the record.
template <typename Record>
VCT_AVX2 inline __m256 recordSum(const Record* corner0, const RowWeights& w) {
    static_assert(sizeof(Record) == 16);
    return _mm256_fmadd_ps(rowSum(corner0, w, 1), _mm256_set1_ps(w.b),
                           _mm256_mul_ps(rowSum(corner0, w, 0), _mm256_set1_ps(w.a)));
}

// A row of two Half3 (6 halves), read with a masked load that stays inside the row.
VCT_AVX2 inline __m256 widenHalf3Row(const Half3* row) {
    return _mm256_cvtph_ps(
            _mm_maskload_epi32(reinterpret_cast<const int*>(row), _mm_setr_epi32(-1, -1, -1, 0)));
}

VCT_AVX2 inline __m256 half3RowSum(const Half3* corner0, const RowWeights& w) {
    return weightedRows(w, widenHalf3Row(corner0 + kRowOffset[0]), widenHalf3Row(corner0 + kRowOffset[1]),
                        widenHalf3Row(corner0 + kRowOffset[2]), widenHalf3Row(corner0 + kRowOffset[3]));
}

VCT_AVX2 inline vec3 fold3(__m256 acc) {
    // lanes 0..2 hold the x0 corners' sums, 3..5 the x1 corners'
    const __m256 shifted = _mm256_permutevar8x32_ps(acc, _mm256_setr_epi32(3, 4, 5, 7, 7, 7, 7, 7));
    const __m128 s = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_castps256_ps128(shifted));
    alignas(16) float f[4];
    _mm_store_ps(f, s);
    return vec3(f[0], f[1], f[2]);
}

// The sums over a sample's levels (one or two) of their shares of the brick lookups: the
// quadrilinear blend costs no second result and no lerp. The isotropic records (surface) count
// on every level; the opacity, radiance and emission come from the light record on a plain level
// and from the three faces on a directional one.
// (Zeroed by its user: default member initialisers would make a constructor without the AVX
// target.)
struct ConeSums {
    __m256 surface, plainSurface, light, opacityRadiance, emission;
};

// One level's share of a lookup at brick cell `cell` of `brick`.
VCT_AVX2 inline void addLevel(const Octree& o, uint32_t brick, bool directional, const BrickCell& cell,
                              float share, const FaceBlend& blend, ConeSums& sums) {
    const vec3 f = cell.f;
    const float wz0 = (1.0f - f.z) * share, wz1 = f.z * share;
    RowWeights w;
    w.row[0] = _mm256_set1_ps((1.0f - f.y) * wz0);
    w.row[1] = _mm256_set1_ps(f.y * wz0);
    w.row[2] = _mm256_set1_ps((1.0f - f.y) * wz1);
    w.row[3] = _mm256_set1_ps(f.y * wz1);
    w.a = 1.0f - f.x;
    w.b = f.x;
    const uint32_t origin =
            svo::brickSampleOffset(uint32_t(cell.i0.x), uint32_t(cell.i0.y), uint32_t(cell.i0.z));
    const size_t base = svo::brickSampleIndex(brick, origin);
    const __m256 surface = recordSum(o.bricks.surface.data() + base, w);  // opacity, normal, light direction
    sums.surface = _mm256_add_ps(sums.surface, surface);
    if (!directional) {
        sums.plainSurface = _mm256_add_ps(sums.plainSurface, surface);
        sums.light =
                _mm256_add_ps(sums.light, recordSum(o.bricks.light.data() + base, w));  // radiance, emission
        return;
    }
    const __m256 xPair4 = _mm256_set_m128(_mm_set1_ps(w.b), _mm_set1_ps(w.a));
    const DirectionalPool& d = o.directional;
    for (int axis = 0; axis < 3; ++axis) {
        const float weight = blend.d2[axis];
        if (weight == 0.0f) continue;
        const size_t faceBase = svo::directionalIndex(brick, blend.face[axis], origin);
        sums.opacityRadiance =
                _mm256_fmadd_ps(rowSum(d.opacityRadiance.data() + faceBase, w, 0),
                                _mm256_mul_ps(xPair4, _mm256_set1_ps(weight)), sums.opacityRadiance);
        if (o.emissive) {
            const __m256 xPair3 = _mm256_setr_ps(w.a, w.a, w.a, w.b, w.b, w.b, 0.0f, 0.0f);
            sums.emission = _mm256_fmadd_ps(half3RowSum(d.emission.data() + faceBase, w),
                                            _mm256_mul_ps(xPair3, _mm256_set1_ps(weight)), sums.emission);
        }
    }
}

VCT_AVX2 ConeSample coneSample(const ConeSums& sums) {
    alignas(32) float f[8], plain[8], l[8];
    _mm256_store_ps(f, sums.surface);
    _mm256_store_ps(plain, sums.plainSurface);
    _mm256_store_ps(l, sums.light);
    ConeSample out;
    out.isoOpacity = f[0];
    out.normal = vec3(f[1], f[2], f[3]);
    out.lightDir = vec3(f[4], f[5], f[6]);
    const __m128 faces = _mm_add_ps(_mm256_castps256_ps128(sums.opacityRadiance),
                                    _mm256_extractf128_ps(sums.opacityRadiance, 1));
    _mm_store_ps(f, faces);
    out.opacity = plain[0] + f[0];
    out.radiance = vec3(l[0], l[1], l[2]) + vec3(f[1], f[2], f[3]);
    out.emission = vec3(l[3], l[4], l[5]) + fold3(sums.emission);
    return out;
}
#undef VCT_AVX2
#endif

}  // namespace

VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level) {
    return sampleAt(octree, voxelPos, level, nullptr);
}

VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level, vec3 dir) {
    return sampleAt(octree, voxelPos, level, &dir);
}

ConeSampler::ConeSampler(const Octree& octree, SimdPath path)
    : octree_(octree), simd_(path), log2Resolution_(octree.leafLevel + 1) {
    VCT_CHECK_LT(octree.leafLevel + 1, kMaxLevels);
    path_[0] = 0;
}

// The leaf-grid cell of p (the region's max face clamped into the last cell); false outside the
// region, where a lookup is empty.
[[gnu::always_inline]] inline bool ConeSampler::leafCell(vec3 p, ivec3& cell) const {
    const int resolution = octree_.grid.resolution;
    const float r = float(resolution);
    if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) return false;
    cell = glm::min(ivec3(p), ivec3(resolution - 1));
    return true;
}

// The path of the nodes containing the leaf-grid cell `cell` down to `level`, started at the
// deepest cached node that contains it: the half-open halves of descend() are the bits of
// floor(p) (with the region's max face clamped into the last cell), and the path to a level is
// shared by two cells down to the highest bit in which their coordinates differ. Returns the depth
// it reaches (≤ level; less where a node on the way has no children, i.e. empty space);
// path_[0..depth] are then the nodes containing the cell.
int ConeSampler::pathTo(ivec3 cell, int level) {
    const Octree& o = octree_;
    const ivec3 diff = cell ^ cell_;
    const int shared = std::max(0, log2Resolution_ - int(std::bit_width(uint32_t(diff.x | diff.y | diff.z))));
    const int valid = std::min(depth_, shared);
    int l = std::min(valid, level);
    cell_ = cell;
    uint32_t n = path_[l];
    for (; l < level; ++l) {
        const svo::Node& node = o.nodes[n];
        if (node.children == kNull) break;
        const int bit = log2Resolution_ - 1 - l;
        n = node.children + svo::childIndex(uint32_t(cell.x >> bit) & 1u, uint32_t(cell.y >> bit) & 1u,
                                            uint32_t(cell.z >> bit) & 1u);
        path_[l + 1] = n;
        ++visits_;
    }
    depth_ = std::max(valid, l);
    return l;
}

// descend() of the plain lookup, on the cached path.
uint32_t ConeSampler::descend(vec3 p, int level, vec3& nodeMin, float& nodeSize) {
    const int resolution = octree_.grid.resolution;
    ivec3 cell;
    if (!leafCell(p, cell) || pathTo(cell, level) < level) return kNull;
    const uint32_t n = path_[level];
    const int shift = log2Resolution_ - level;
    nodeSize = float(resolution >> level);
    nodeMin = vec3((cell >> shift) << shift);
    return octree_.nodes[n].brick == kNull ? kNull : n;
}

ConeSample ConeSampler::sampleLevel(vec3 p, int level, const vec3* dir) {
    vec3 nodeMin;
    float nodeSize;
    const uint32_t n = descend(p, level, nodeMin, nodeSize);
    if (n == kNull) return ConeSample{};
    const Corner c = trilinear(p, nodeMin, nodeSize);
    FaceBlend blend;
    const bool directional = dir && octree_.anisotropic && level < octree_.leafLevel;
    if (directional) blend = faceBlend(*dir);
    return coneBrickScalar(octree_, octree_.nodes[n].brick, c, directional ? &blend : nullptr);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("avx2,fma,f16c"))) ConeSample coneSampleFromBricks(const Octree& o, vec3 p, ivec3 cell,
                                                                         int l0, float t, uint32_t brick0,
                                                                         uint32_t brick1, const vec3* dir) {
    if (brick0 == kNull && brick1 == kNull) return ConeSample{};
    const int log2Resolution = o.leafLevel + 1;
    FaceBlend blend{};
    if (dir) blend = faceBlend(*dir);
    const __m256 zero = _mm256_setzero_ps();
    ConeSums sums{zero, zero, zero, zero, zero};
    const uint32_t bricks[2] = {brick0, brick1};
    for (int k = 0; k < 2; ++k) {
        if (bricks[k] == kNull) continue;
        const int at = l0 + k;
        const int shift = log2Resolution - at;
        // 2 / the node's size, exact: a power of two.
        const float scale = std::bit_cast<float>(uint32_t(127 + 1 - shift) << 23);
        const float share = t > 0.0f ? (k == 0 ? 1.0f - t : t) : 1.0f;
        addLevel(o, bricks[k], dir && o.anisotropic && at < o.leafLevel,
                 brickCell(p, vec3((cell >> shift) << shift), scale), share, blend, sums);
    }
    return coneSample(sums);
}

ConeSample ConeSampler::sampleAvx2(vec3 p, int l0, float t, const vec3* dir) {
    const Octree& o = octree_;
    ivec3 cell;
    if (!leafCell(p, cell)) return ConeSample{};
    const bool blended = t > 0.0f;
    // One descent to the finer level: the coarser level's node is on its path.
    const int reached = pathTo(cell, l0 + int(blended));
    const uint32_t brick0 = reached >= l0 ? o.nodes[path_[l0]].brick : kNull;
    const uint32_t brick1 = blended && reached > l0 ? o.nodes[path_[l0 + 1]].brick : kNull;
    return coneSampleFromBricks(o, p, cell, l0, t, brick0, brick1, dir);
}
#endif

ConeSample ConeSampler::sample(vec3 voxelPos, float level, const vec3* dir) {
    const auto [l0, t] = levelPair(octree_, level);
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (simd_ >= SimdPath::kAvx2) return sampleAvx2(voxelPos, l0, t, dir);
#endif
    const ConeSample a = sampleLevel(voxelPos, l0, dir);
    if (t == 0.0f) return a;
    return lerp(a, sampleLevel(voxelPos, l0 + 1, dir), t);
}

}  // namespace vct
