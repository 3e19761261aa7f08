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

inline BrickCell brickCell(vec3 p, vec3 nodeMin, float nodeSize) {
    const vec3 s = glm::clamp((p - nodeMin) * (2.0f / nodeSize), vec3(0.0f), vec3(2.0f));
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
    const auto [i0, f] = brickCell(p, nodeMin, nodeSize);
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
    for (int k = 0; k < 8; ++k) {
        const size_t s = svo::brickSampleIndex(brick, c.offset[k]);
        const float w = c.weight[k];
        out.opacity += w * b.surface[s].opacity;
        out.color += w * vec3(b.color[s]);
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
        out.color = out.emission = out.radiance = vec3(0.0f);
        for (int axis = 0; axis < 3; ++axis) {
            if (d2[axis] == 0.0f) continue;
            for (int k = 0; k < 8; ++k) {
                const size_t s = svo::directionalIndex(brick, faces[axis], c.offset[k]);
                const float w = c.weight[k] * d2[axis];
                out.opacity += w * d.opacityRadiance[s].opacity;
                out.color += w * vec3(d.color[s]);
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

// The 8 corners are 4 rows (dy, dz) of 2 x-neighbours. A 16-byte record (8 halves) widens to one
// register, weighted by its corner's weight; a row of 8-byte records (OpacityRadiance) is one
// 16-byte load, weighted by (w_x0 ×4, w_x1 ×4); a row of Half3 (directional emission) is 6
// consecutive halves, read with one masked load (the mask keeps the load inside the row, so it
// never reads past a pool's end), weighted by (w_x0 ×3, w_x1 ×3, 0, 0).
struct Rows {
    uint32_t offset[4];  // sample offset of the row's x0 corner
    __m256 corner[8];    // each corner's weight in all lanes
    __m256 pair4[4];     // (w_x0 ×4, w_x1 ×4)
    __m256 pair3[4];     // (w_x0 ×3, w_x1 ×3, 0, 0)
};

// The rows' offsets and weights of the trilinear lookup at p in a node (trilinear()'s corners),
// every weight times `share` (a level's share of a quadrilinear sample). The weight vectors are
// products of a row's (y, z) weight with x-patterns, not lane-by-lane assembly.
VCT_AVX2 Rows rowsAt(vec3 p, vec3 nodeMin, float nodeSize, float share) {
    const auto [i0, f] = brickCell(p, nodeMin, nodeSize);
    const uint32_t origin = svo::brickSampleOffset(uint32_t(i0.x), uint32_t(i0.y), uint32_t(i0.z));
    const float a = 1.0f - f.x, b = f.x;
    const __m256 x0 = _mm256_set1_ps(a), x1 = _mm256_set1_ps(b);
    const __m256 x4 = _mm256_setr_ps(a, a, a, a, b, b, b, b);
    const __m256 x3 = _mm256_setr_ps(a, a, a, b, b, b, 0.0f, 0.0f);
    const float wy[2] = {1.0f - f.y, f.y}, wz[2] = {(1.0f - f.z) * share, f.z * share};
    Rows r;
    for (int row = 0; row < 4; ++row) {
        const uint32_t dy = uint32_t(row) & 1u, dz = uint32_t(row) >> 1;
        r.offset[row] = origin + svo::brickSampleOffset(0, dy, dz);
        const __m256 w = _mm256_set1_ps(wy[dy] * wz[dz]);
        r.corner[2 * row] = _mm256_mul_ps(w, x0);
        r.corner[2 * row + 1] = _mm256_mul_ps(w, x1);
        r.pair4[row] = _mm256_mul_ps(w, x4);
        r.pair3[row] = _mm256_mul_ps(w, x3);
    }
    return r;
}

// Σ over the 8 corners of weight × record, for 16-byte records: lane i is half i of the record.
template <typename Record>
VCT_AVX2 inline __m256 recordSum(const Record* records, size_t base, const Rows& r) {
    static_assert(sizeof(Record) == 16);
    // Four partial sums, one per row: a chain of 8 dependent FMAs was the lookup's latency.
    __m256 acc[4];
    for (int row = 0; row < 4; ++row) {
        const Record* p = records + base + r.offset[row];
        const __m256 x0 = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
        const __m256 x1 = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1)));
        acc[row] = _mm256_fmadd_ps(x1, r.corner[2 * row + 1], _mm256_mul_ps(x0, r.corner[2 * row]));
    }
    return _mm256_add_ps(_mm256_add_ps(acc[0], acc[1]), _mm256_add_ps(acc[2], acc[3]));
}

// Σ of weight × scale × OpacityRadiance over the corners, added to acc: lanes 0..3 the x0
// corners' (opacity, radiance), 4..7 the x1 corners'. Rows are summed apart and then pairwise
// (as in recordSum): one chain of 12 FMAs over a lookup's three faces was its latency.
VCT_AVX2 inline __m256 opacityRadianceSum(const svo::OpacityRadiance* records, size_t base, const Rows& r,
                                          __m256 scale, __m256 acc) {
    static_assert(sizeof(svo::OpacityRadiance) == 8);
    __m256 rowSum[4];
    for (int row = 0; row < 4; ++row) {
        const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(records + base + r.offset[row]));
        rowSum[row] = _mm256_mul_ps(_mm256_cvtph_ps(h), r.pair4[row]);
    }
    const __m256 sum =
            _mm256_add_ps(_mm256_add_ps(rowSum[0], rowSum[1]), _mm256_add_ps(rowSum[2], rowSum[3]));
    return _mm256_fmadd_ps(sum, scale, acc);
}

VCT_AVX2 inline __m256 half3Sum(const Half3* attr, size_t base, const Rows& r, __m256 scale, __m256 acc) {
    const __m128i mask = _mm_setr_epi32(-1, -1, -1, 0);
    __m256 rowSum[4];
    for (int row = 0; row < 4; ++row) {
        const __m128i h = _mm_maskload_epi32(reinterpret_cast<const int*>(attr + base + r.offset[row]), mask);
        rowSum[row] = _mm256_mul_ps(_mm256_cvtph_ps(h), r.pair3[row]);
    }
    const __m256 sum =
            _mm256_add_ps(_mm256_add_ps(rowSum[0], rowSum[1]), _mm256_add_ps(rowSum[2], rowSum[3]));
    return _mm256_fmadd_ps(sum, scale, acc);
}

VCT_AVX2 inline vec3 fold3(__m256 acc) {
    // lanes 0..2 hold the x0 corners' sums, 3..5 the x1 corners'
    const __m256 shifted = _mm256_permutevar8x32_ps(acc, _mm256_setr_epi32(3, 4, 5, 7, 7, 7, 7, 7));
    const __m128 s = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_castps256_ps128(shifted));
    alignas(16) float f[4];
    _mm_store_ps(f, s);
    return vec3(f[0], f[1], f[2]);
}

// One level's brick lookup of a (quadrilinear) cone sample.
struct LevelLookup {
    uint32_t brick;
    bool directional;  // an anisotropic inner level looked at along a direction
    Rows rows;         // weights times the level's share
};

// The sum over a sample's levels (one or two) of their shares of the brick lookups, in one set of
// accumulators: the quadrilinear blend costs no second result and no lerp. The isotropic records
// (surface) count on every level; the opacity, radiance and emission come from the light record on
// a plain level and from the three faces on a directional one.
VCT_AVX2 ConeSample coneBricksAvx2(const Octree& o, const LevelLookup* levels, int count,
                                   const FaceBlend& blend) {
    const BrickPool& b = o.bricks;
    const DirectionalPool& d = o.directional;
    __m256 surface = _mm256_setzero_ps(), plainSurface = _mm256_setzero_ps(), light = _mm256_setzero_ps();
    __m256 opacityRadiance = _mm256_setzero_ps(), emission = _mm256_setzero_ps();
    for (int i = 0; i < count; ++i) {
        const LevelLookup& level = levels[i];
        const Rows& r = level.rows;
        const size_t base = svo::brickSampleIndex(level.brick, 0);
        const __m256 s = recordSum(b.surface.data(), base, r);  // opacity, normal, light direction
        surface = _mm256_add_ps(surface, s);
        if (!level.directional) {
            plainSurface = _mm256_add_ps(plainSurface, s);
            light = _mm256_add_ps(light, recordSum(b.light.data(), base, r));  // radiance, emission
            continue;
        }
        for (int axis = 0; axis < 3; ++axis) {
            const float w = blend.d2[axis];
            if (w == 0.0f) continue;
            const size_t faceBase = svo::directionalIndex(level.brick, blend.face[axis], 0);
            const __m256 scale = _mm256_set1_ps(w);
            opacityRadiance =
                    opacityRadianceSum(d.opacityRadiance.data(), faceBase, r, scale, opacityRadiance);
            if (o.emissive) emission = half3Sum(d.emission.data(), faceBase, r, scale, emission);
        }
    }
    alignas(32) float f[8], plain[8], l[8];
    _mm256_store_ps(f, surface);
    _mm256_store_ps(plain, plainSurface);
    _mm256_store_ps(l, light);
    ConeSample out;
    out.isoOpacity = f[0];
    out.normal = vec3(f[1], f[2], f[3]);
    out.lightDir = vec3(f[4], f[5], f[6]);
    const __m128 faces =
            _mm_add_ps(_mm256_castps256_ps128(opacityRadiance), _mm256_extractf128_ps(opacityRadiance, 1));
    _mm_store_ps(f, faces);
    out.opacity = plain[0] + f[0];
    out.radiance = vec3(l[0], l[1], l[2]) + vec3(f[1], f[2], f[3]);
    out.emission = vec3(l[3], l[4], l[5]) + fold3(emission);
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
    const float r = float(resolution);
    if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) return kNull;
    const ivec3 cell = glm::min(ivec3(p), ivec3(resolution - 1));
    if (pathTo(cell, level) < level) return kNull;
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
__attribute__((target("avx2,fma,f16c"))) ConeSample ConeSampler::sampleAvx2(vec3 p, int l0, float t,
                                                                            const vec3* dir) {
    const Octree& o = octree_;
    const int resolution = o.grid.resolution;
    const float r = float(resolution);
    if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) return ConeSample{};
    const bool blended = t > 0.0f;
    // One descent to the finer level: the coarser level's node is on its path.
    const ivec3 cell = glm::min(ivec3(p), ivec3(resolution - 1));
    const int reached = pathTo(cell, l0 + int(blended));
    LevelLookup levels[2];
    int count = 0;
    for (int at = l0; at <= std::min(reached, l0 + int(blended)); ++at) {
        const uint32_t brick = o.nodes[path_[at]].brick;
        if (brick == kNull) continue;
        const int shift = log2Resolution_ - at;
        const float share = blended ? (at == l0 ? 1.0f - t : t) : 1.0f;
        levels[count++] = LevelLookup{brick, dir && o.anisotropic && at < o.leafLevel,
                                      rowsAt(p, vec3((cell >> shift) << shift), float(resolution >> at), share)};
    }
    if (count == 0) return ConeSample{};
    FaceBlend blend{};
    if (dir) blend = faceBlend(*dir);
    return coneBricksAvx2(o, levels, count, blend);
}
#endif

ConeSample ConeSampler::sample(vec3 voxelPos, float level, const vec3* dir) {
    const auto [l0, t] = levelPair(octree_, level);
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (simd_ == SimdPath::kAvx2) return sampleAvx2(voxelPos, l0, t, dir);
#endif
    const ConeSample a = sampleLevel(voxelPos, l0, dir);
    if (t == 0.0f) return a;
    return lerp(a, sampleLevel(voxelPos, l0 + 1, dir), t);
}

}  // namespace vct
