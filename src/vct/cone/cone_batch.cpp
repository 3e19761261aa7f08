// Paper §5.2's cone march (cone_trace.cpp) for many cones at once: a SIMD lane per cone.
//
// Why lanes per cone: a lookup's time had been a few hundred instructions in one chain from the
// sample's position (docs/PERFORMANCE.md), and most of them — the position, the clearance above
// the surface, log2 of the spacing, the opacity correction's power, the lit-side test, the
// compositing and the octree descent — are the same for every cone: eight cones take them in one
// instruction stream. Only the brick sums stay per lane, in ConeSampler's AVX2 kernel
// (coneSampleFromBricks), which already packs a record's halves into a register; most lookups
// (60 % on Crytek Sponza) find no brick and skip them.
#include "vct/cone/cone_batch.h"

#include <algorithm>
#include <cmath>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "vct/cone/march.h"
#include "vct/core/check.h"
#include "vct/octree/sample.h"

namespace vct {
namespace {

// Where level k's grid starts in TopNodes::nodes: the 8^j cells of the levels j < k, (8^k − 1) / 7.
constexpr uint32_t topLevelStart(int k) {
    return ((uint32_t(1) << (3 * k)) - 1) / 7;
}

void traceConesScalar(const Octree& o, std::span<const ConeQuery> queries, float tanHalfAngle,
                      const ConeOptions& options, std::span<ConeResult> results) {
    for (size_t i = 0; i < queries.size(); ++i)
        results[i] =
                traceCone(o, queries[i].origin, queries[i].dir, tanHalfAngle, options, &queries[i].surface);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define VCT_AVX2 __attribute__((target("avx2,fma,f16c")))

constexpr int kLanes = 8;

// The eight lanes' marches, one array per quantity so that a quantity of all lanes is one load.
struct alignas(32) LaneState {
    float ox[kLanes], oy[kLanes], oz[kLanes];  // origin
    float dx[kLanes], dy[kLanes], dz[kLanes];  // direction
    float sx[kLanes], sy[kLanes], sz[kLanes];  // the surface's point
    float nx[kLanes], ny[kLanes], nz[kLanes];  // and normal
    float t[kLanes], t0[kLanes], transmittance[kLanes];
    float radianceR[kLanes], radianceG[kLanes], radianceB[kLanes];
    float emissionR[kLanes], emissionG[kLanes], emissionB[kLanes];
    float occlusion[kLanes];
    int32_t last[kLanes];   // −1 (all bits) after the sample on the region's border
    int32_t query[kLanes];  // the cone a lane marches; −1: none (the batch is used up)
    uint32_t samples[kLanes];
};

// One lookup per lane (ConeSample's fields), and where it was taken.
struct alignas(32) LaneSamples {
    float px[kLanes], py[kLanes], pz[kLanes];
    float opacity[kLanes], isoOpacity[kLanes];
    float normalX[kLanes], normalY[kLanes], normalZ[kLanes];
    float lightX[kLanes], lightY[kLanes], lightZ[kLanes];
    float radianceR[kLanes], radianceG[kLanes], radianceB[kLanes];
    float emissionR[kLanes], emissionG[kLanes], emissionB[kLanes];
};

// Gives `lane` the next cone of the batch that takes a sample (a cone whose jittered start lies
// beyond the maximum distance takes none: its result is empty, as traceCone's), or none.
void startLane(LaneState& s, int lane, std::span<const ConeQuery> queries, size_t& next, float maxDistance,
               std::span<ConeResult> results) {
    s.query[lane] = -1;
    while (next < queries.size()) {
        const size_t i = next++;
        const ConeQuery& q = queries[i];
        const float t0 = coneStartJitter(q.origin);
        if (!(t0 < maxDistance)) {
            results[i] = ConeResult{};
            continue;
        }
        s.ox[lane] = q.origin.x, s.oy[lane] = q.origin.y, s.oz[lane] = q.origin.z;
        s.dx[lane] = q.dir.x, s.dy[lane] = q.dir.y, s.dz[lane] = q.dir.z;
        s.sx[lane] = q.surface.point.x, s.sy[lane] = q.surface.point.y, s.sz[lane] = q.surface.point.z;
        s.nx[lane] = q.surface.normal.x, s.ny[lane] = q.surface.normal.y, s.nz[lane] = q.surface.normal.z;
        s.t[lane] = s.t0[lane] = t0;
        s.transmittance[lane] = 1.0f;
        s.radianceR[lane] = s.radianceG[lane] = s.radianceB[lane] = 0.0f;
        s.emissionR[lane] = s.emissionG[lane] = s.emissionB[lane] = 0.0f;
        s.occlusion[lane] = 0.0f;
        s.last[lane] = 0;
        s.samples[lane] = 0;
        s.query[lane] = int32_t(i);
        return;
    }
}

void finishLane(const LaneState& s, int lane, std::span<ConeResult> results) {
    ConeResult& r = results[size_t(s.query[lane])];
    r.radiance = vec3(s.radianceR[lane], s.radianceG[lane], s.radianceB[lane]);
    r.emission = vec3(s.emissionR[lane], s.emissionG[lane], s.emissionB[lane]);
    r.opacity = 1.0f - s.transmittance[lane];
    r.occlusion = s.occlusion[lane];
    r.samples = s.samples[lane];
}

VCT_AVX2 inline __m256 splat(float v) {
    return _mm256_set1_ps(v);
}

// log2 of positive normal floats (the spacings, ≥ 1 cell; 1 − α ≥ 2⁻²⁴): the exponent plus
// 2·atanh(s)/ln 2 of the mantissa m ∈ [√½, √2), s = (m − 1)/(m + 1), |s| ≤ 0.172, to s¹¹ (the
// next term is below 10⁻¹¹). Exact for powers of two — whole spacings give whole levels, as
// log2f does — and within a few ulps of log2f elsewhere.
VCT_AVX2 inline __m256 log2Ps(__m256 x) {
    const __m256i bits = _mm256_castps_si256(x);
    __m256i exponent = _mm256_sub_epi32(_mm256_srli_epi32(bits, 23), _mm256_set1_epi32(127));
    __m256 m = _mm256_castsi256_ps(_mm256_or_si256(_mm256_and_si256(bits, _mm256_set1_epi32(0x007FFFFF)),
                                                   _mm256_set1_epi32(0x3F800000)));
    const __m256 high = _mm256_cmp_ps(m, splat(1.41421356f), _CMP_GT_OQ);
    m = _mm256_blendv_ps(m, _mm256_mul_ps(m, splat(0.5f)), high);
    exponent = _mm256_sub_epi32(exponent, _mm256_castps_si256(high));  // high = −1: one more
    const __m256 s = _mm256_div_ps(_mm256_sub_ps(m, splat(1.0f)), _mm256_add_ps(m, splat(1.0f)));
    const __m256 s2 = _mm256_mul_ps(s, s);
    __m256 p = _mm256_fmadd_ps(s2, splat(1.0f / 11.0f), splat(1.0f / 9.0f));
    p = _mm256_fmadd_ps(s2, p, splat(1.0f / 7.0f));
    p = _mm256_fmadd_ps(s2, p, splat(1.0f / 5.0f));
    p = _mm256_fmadd_ps(s2, p, splat(1.0f / 3.0f));
    p = _mm256_fmadd_ps(s2, p, splat(1.0f));
    const __m256 log2m = _mm256_mul_ps(_mm256_mul_ps(s, p), splat(2.0f / 0.693147180559945f));
    return _mm256_add_ps(_mm256_cvtepi32_ps(exponent), log2m);
}

// 2^z for z ≤ 0: 2^round(z) by the exponent bits times 2^f, f ∈ [−½, ½], by its Taylor series to
// f⁷ (the next term is below 2·10⁻⁹); z below −126 is taken as −126 (a result under 2⁻¹²⁶, where
// powf's is as good as zero for the opacity it corrects).
VCT_AVX2 inline __m256 exp2Ps(__m256 z) {
    z = _mm256_max_ps(z, splat(-126.0f));
    const __m256 n = _mm256_round_ps(z, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m256 f = _mm256_mul_ps(_mm256_sub_ps(z, n), splat(0.693147180559945f));  // × ln 2: e^f
    __m256 p = _mm256_fmadd_ps(f, splat(1.0f / 5040.0f), splat(1.0f / 720.0f));
    p = _mm256_fmadd_ps(f, p, splat(1.0f / 120.0f));
    p = _mm256_fmadd_ps(f, p, splat(1.0f / 24.0f));
    p = _mm256_fmadd_ps(f, p, splat(1.0f / 6.0f));
    p = _mm256_fmadd_ps(f, p, splat(0.5f));
    p = _mm256_fmadd_ps(f, p, splat(1.0f));
    p = _mm256_fmadd_ps(f, p, splat(1.0f));
    const __m256i scale =
            _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
    return _mm256_mul_ps(p, _mm256_castsi256_ps(scale));
}

// litSideVisibility (cone_trace.h) of eight samples.
VCT_AVX2 inline __m256 litSideVisibilityPs(const LaneSamples& ls, __m256 dx, __m256 dy, __m256 dz) {
    const __m256 iso = _mm256_load_ps(ls.isoOpacity);
    const __m256 inv = _mm256_div_ps(splat(1.0f), iso);
    const __m256 nx = _mm256_mul_ps(_mm256_load_ps(ls.normalX), inv);
    const __m256 ny = _mm256_mul_ps(_mm256_load_ps(ls.normalY), inv);
    const __m256 nz = _mm256_mul_ps(_mm256_load_ps(ls.normalZ), inv);
    const __m256 lx = _mm256_load_ps(ls.lightX), ly = _mm256_load_ps(ls.lightY),
                 lz = _mm256_load_ps(ls.lightZ);
    const __m256 len =
            _mm256_sqrt_ps(_mm256_fmadd_ps(nz, nz, _mm256_fmadd_ps(ny, ny, _mm256_mul_ps(nx, nx))));
    const __m256 light2 = _mm256_fmadd_ps(lz, lz, _mm256_fmadd_ps(ly, ly, _mm256_mul_ps(lx, lx)));
    const __m256 nDotLight = _mm256_fmadd_ps(nz, lz, _mm256_fmadd_ps(ny, ly, _mm256_mul_ps(nx, lx)));
    const __m256 nDotDir = _mm256_fmadd_ps(nz, dz, _mm256_fmadd_ps(ny, dy, _mm256_mul_ps(nx, dx)));
    // The lit side's normal is ±n/len; the cone sees the face that points back along −dir.
    const __m256 sign = _mm256_blendv_ps(splat(1.0f), splat(-1.0f),
                                         _mm256_cmp_ps(nDotLight, _mm256_setzero_ps(), _CMP_LT_OQ));
    const __m256 facing =
            _mm256_div_ps(_mm256_mul_ps(sign, _mm256_sub_ps(_mm256_setzero_ps(), nDotDir)), len);
    const __m256 t = _mm256_min_ps(
            _mm256_max_ps(_mm256_fmadd_ps(facing, splat(2.5f), splat(0.5f)), _mm256_setzero_ps()),
            splat(1.0f));
    const __m256 v = _mm256_mul_ps(_mm256_mul_ps(t, t), _mm256_fnmadd_ps(splat(2.0f), t, splat(3.0f)));
    const __m256 seen =
            _mm256_fmadd_ps(_mm256_sub_ps(v, splat(1.0f)), _mm256_min_ps(len, splat(1.0f)), splat(1.0f));
    const __m256 sided = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(iso, _mm256_setzero_ps(), _CMP_GT_OQ),
                                                     _mm256_cmp_ps(len, splat(1e-4f), _CMP_GE_OQ)),
                                       _mm256_cmp_ps(light2, _mm256_setzero_ps(), _CMP_GT_OQ));
    return _mm256_blendv_ps(splat(1.0f), seen, sided);
}

// acc += value where mask (and-ing with the mask also clears the NaNs of the lanes it leaves out).
VCT_AVX2 inline void addMasked(float* acc, __m256 value, __m256 mask) {
    _mm256_store_ps(acc, _mm256_add_ps(_mm256_load_ps(acc), _mm256_and_ps(value, mask)));
}

// The bricks of the nodes containing each sampling lane's leaf-grid cell on its levels l0 and
// l1 (l1 = l0 + 1 where the lookup blends two levels, else l0), kNull where there is none, for the
// eight lanes at once: each lane starts at depth min(l0, top.depth) with one gather from the top
// levels' table, then descends with one gather per level (at most leafLevel − top.depth + 1).
// The gathers are a chain of dependent loads: the table cut it from up to 10 to up to 5.
// (ConeSampler instead re-uses each cone's last path; lanes taking turns in one scalar sampler
// scramble its branches' history, which made the lookups a quarter slower than the march's
// arithmetic saved.)
VCT_AVX2 inline void descendLanes(const Octree& o, const TopNodes& top, __m256i cx, __m256i cy, __m256i cz,
                                  __m256i l0, __m256i l1, __m256i blended, __m256i sampling, __m256i& brick0,
                                  __m256i& brick1) {
    const int* nodes = reinterpret_cast<const int*>(o.nodes.data());  // svo::Node: children, brick
    const __m256i none = _mm256_set1_epi32(-1), one = _mm256_set1_epi32(1);
    const __m256i log2Resolution = _mm256_set1_epi32(o.leafLevel + 1);
    static_assert(TopNodes::kMaxDepth <= 6, "levelStarts holds levels 0..7");
    brick0 = brick1 = none;
    __m256i depth = _mm256_min_epi32(l0, _mm256_set1_epi32(top.depth));
    const __m256i shift = _mm256_sub_epi32(log2Resolution, depth);
    const __m256i x = _mm256_srlv_epi32(cx, shift), y = _mm256_srlv_epi32(cy, shift),
                  z = _mm256_srlv_epi32(cz, shift);
    const __m256i levelStarts = _mm256_setr_epi32(
            int(topLevelStart(0)), int(topLevelStart(1)), int(topLevelStart(2)), int(topLevelStart(3)),
            int(topLevelStart(4)), int(topLevelStart(5)), int(topLevelStart(6)), int(topLevelStart(7)));
    const __m256i levelStart = _mm256_permutevar8x32_epi32(levelStarts, depth);
    const __m256i index =
            _mm256_add_epi32(_mm256_add_epi32(levelStart, x),
                             _mm256_add_epi32(_mm256_sllv_epi32(y, depth),
                                              _mm256_sllv_epi32(z, _mm256_add_epi32(depth, depth))));
    const __m256i n0 = _mm256_mask_i32gather_epi32(none, reinterpret_cast<const int*>(top.nodes.data()),
                                                   index, sampling, 4);
    // n is each lane's node at `depth`.
    __m256i n = n0, alive = _mm256_andnot_si256(_mm256_cmpeq_epi32(n0, none), sampling);
    for (;;) {
        const __m256i at0 = _mm256_and_si256(alive, _mm256_cmpeq_epi32(l0, depth));
        const __m256i at1 = _mm256_and_si256(_mm256_and_si256(alive, blended), _mm256_cmpeq_epi32(l1, depth));
        const __m256i at = _mm256_or_si256(at0, at1);
        if (!_mm256_testz_si256(at, at)) {
            const __m256i brick =
                    _mm256_mask_i32gather_epi32(none, nodes + 1, _mm256_slli_epi32(n, 1), at, 4);
            brick0 = _mm256_blendv_epi8(brick0, brick, at0);
            brick1 = _mm256_blendv_epi8(brick1, brick, at1);
        }
        alive = _mm256_and_si256(alive, _mm256_cmpgt_epi32(l1, depth));
        if (_mm256_testz_si256(alive, alive)) return;
        const __m256i children = _mm256_mask_i32gather_epi32(none, nodes, _mm256_slli_epi32(n, 1), alive, 4);
        alive = _mm256_andnot_si256(_mm256_cmpeq_epi32(children, none), alive);
        const __m256i bit = _mm256_sub_epi32(_mm256_sub_epi32(log2Resolution, one), depth);
        const __m256i bx = _mm256_and_si256(_mm256_srlv_epi32(cx, bit), one);
        const __m256i by = _mm256_and_si256(_mm256_srlv_epi32(cy, bit), one);
        const __m256i bz = _mm256_and_si256(_mm256_srlv_epi32(cz, bit), one);
        const __m256i child =
                _mm256_or_si256(bx, _mm256_or_si256(_mm256_slli_epi32(by, 1), _mm256_slli_epi32(bz, 2)));
        n = _mm256_blendv_epi8(n, _mm256_add_epi32(children, child), alive);
        depth = _mm256_add_epi32(depth, one);
    }
}

// A march step's first half (positions, levels, the descent) leaves in Step what its second half
// (the brick sums, the compositing, the lanes' ends) needs.
struct alignas(32) Step {
    float spacing[kLanes], step[kLanes], share[kLanes];
    int32_t sampling[kLanes], last[kLanes];  // masks
    int32_t level0[kLanes], brick0[kLanes], brick1[kLanes];
    int32_t cellX[kLanes], cellY[kLanes], cellZ[kLanes];
};

// Eight lanes. Two groups take turns: one group's descent (a chain of dependent gathers) runs while
// the other's brick sums do, so that each hides the other's latency.
struct LaneGroup {
    LaneState s{};
    LaneSamples ls{};
    Step step{};
};

struct Batch {
    const Octree& o;
    const TopNodes& top;
    std::span<const ConeQuery> queries;
    std::span<ConeResult> results;
    float tanHalfAngle;
    const ConeOptions& options;
    float maxDistance;
    size_t next = 0;  // the first query no lane has taken
};

// The first half of a step of every lane of the group with a cone; false: the group has none.
VCT_AVX2 bool marchAndDescend(const Batch& b, LaneGroup& g) {
    const Octree& o = b.o;
    LaneState& s = g.s;
    LaneSamples& ls = g.ls;
    Step& st = g.step;
    const __m256 active = _mm256_castsi256_ps(_mm256_cmpgt_epi32(
            _mm256_load_si256(reinterpret_cast<const __m256i*>(s.query)), _mm256_set1_epi32(-1)));
    if (_mm256_testz_ps(active, active)) return false;
    const __m256 zero = _mm256_setzero_ps(), one = splat(1.0f);
    const __m256 allOnes = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    const __m256 region = splat(float(o.grid.resolution)), leaf = splat(float(o.leafLevel));
    const __m256 t = _mm256_load_ps(s.t);
    const __m256 dx = _mm256_load_ps(s.dx), dy = _mm256_load_ps(s.dy), dz = _mm256_load_ps(s.dz);
    const __m256 diameter = _mm256_max_ps(one, _mm256_mul_ps(_mm256_add_ps(t, t), splat(b.tanHalfAngle)));
    __m256 px = _mm256_fmadd_ps(t, dx, _mm256_load_ps(s.ox));
    __m256 py = _mm256_fmadd_ps(t, dy, _mm256_load_ps(s.oy));
    __m256 pz = _mm256_fmadd_ps(t, dz, _mm256_load_ps(s.oz));
    const __m256 height = _mm256_fmadd_ps(
            _mm256_sub_ps(pz, _mm256_load_ps(s.sz)), _mm256_load_ps(s.nz),
            _mm256_fmadd_ps(_mm256_sub_ps(py, _mm256_load_ps(s.sy)), _mm256_load_ps(s.ny),
                            _mm256_mul_ps(_mm256_sub_ps(px, _mm256_load_ps(s.sx)), _mm256_load_ps(s.nx))));
    const __m256 spacing = _mm256_min_ps(
            _mm256_max_ps(
                    _mm256_div_ps(_mm256_sub_ps(height, splat(kConeSurfaceReach)), splat(kConeClearance)),
                    one),
            diameter);
    // Inside the region (the ordered compares are false for NaN).
    __m256 inside = _mm256_and_ps(
            _mm256_and_ps(_mm256_cmp_ps(px, zero, _CMP_GE_OQ), _mm256_cmp_ps(py, zero, _CMP_GE_OQ)),
            _mm256_cmp_ps(pz, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(px, region, _CMP_LE_OQ),
                                                               _mm256_cmp_ps(py, region, _CMP_LE_OQ)),
                                                 _mm256_cmp_ps(pz, region, _CMP_LE_OQ)));
    const __m256 outside = _mm256_andnot_ps(inside, active);
    // As traceCone: a first sample outside, or a non-finite one, ends the cone; a later one is
    // clamped onto the border and is the cone's last.
    const __m256 sum = _mm256_add_ps(_mm256_add_ps(px, py), pz);
    const __m256 finite = _mm256_cmp_ps(_mm256_andnot_ps(splat(-0.0f), sum), splat(INFINITY), _CMP_LT_OQ);
    const __m256 notFinite = _mm256_xor_ps(finite, allOnes);
    const __m256 endsMask = _mm256_and_ps(
            outside, _mm256_or_ps(_mm256_cmp_ps(t, _mm256_load_ps(s.t0), _CMP_EQ_OQ), notFinite));
    const __m256 clamped = _mm256_andnot_ps(endsMask, outside);
    px = _mm256_blendv_ps(px, _mm256_min_ps(_mm256_max_ps(px, zero), region), clamped);
    py = _mm256_blendv_ps(py, _mm256_min_ps(_mm256_max_ps(py, zero), region), clamped);
    pz = _mm256_blendv_ps(pz, _mm256_min_ps(_mm256_max_ps(pz, zero), region), clamped);
    const __m256 last = _mm256_or_ps(_mm256_load_ps(reinterpret_cast<const float*>(s.last)), clamped);
    const __m256 sampling = _mm256_andnot_ps(endsMask, active);
    const __m256 level = _mm256_max_ps(zero, _mm256_sub_ps(leaf, log2Ps(spacing)));
    const __m256 step = _mm256_mul_ps(splat(b.options.stepFactor), diameter);
    // The lookups: levelPair (sample.cpp) and the descent for all lanes, then the brick sums
    // of the lanes that found a brick.
    const __m256 clampedLevel = _mm256_min_ps(_mm256_max_ps(level, zero), leaf);  // max: NaN → 0
    const __m256 floorLevel = _mm256_floor_ps(clampedLevel);
    const __m256 blendedMask = _mm256_and_ps(_mm256_cmp_ps(clampedLevel, floorLevel, _CMP_GT_OQ),
                                             _mm256_cmp_ps(floorLevel, leaf, _CMP_LT_OQ));
    const __m256 share = _mm256_and_ps(_mm256_sub_ps(clampedLevel, floorLevel), blendedMask);
    const __m256i l0 = _mm256_cvtps_epi32(floorLevel);
    const __m256i blended = _mm256_castps_si256(blendedMask);
    const __m256i l1 = _mm256_sub_epi32(l0, blended);  // blended = −1
    const __m256i resolutionLess1 = _mm256_set1_epi32(o.grid.resolution - 1);
    const __m256i cx = _mm256_min_epi32(_mm256_cvttps_epi32(px), resolutionLess1);
    const __m256i cy = _mm256_min_epi32(_mm256_cvttps_epi32(py), resolutionLess1);
    const __m256i cz = _mm256_min_epi32(_mm256_cvttps_epi32(pz), resolutionLess1);
    __m256i brick0, brick1;
    descendLanes(o, b.top, cx, cy, cz, l0, l1, blended, _mm256_castps_si256(sampling), brick0, brick1);
    _mm256_store_si256(reinterpret_cast<__m256i*>(st.level0), l0);
    _mm256_store_si256(reinterpret_cast<__m256i*>(st.brick0), brick0);
    _mm256_store_si256(reinterpret_cast<__m256i*>(st.brick1), brick1);
    _mm256_store_si256(reinterpret_cast<__m256i*>(st.cellX), cx);
    _mm256_store_si256(reinterpret_cast<__m256i*>(st.cellY), cy);
    _mm256_store_si256(reinterpret_cast<__m256i*>(st.cellZ), cz);
    _mm256_store_ps(st.share, share);
    _mm256_store_ps(ls.px, px);
    _mm256_store_ps(ls.py, py);
    _mm256_store_ps(ls.pz, pz);
    _mm256_store_ps(ls.opacity, zero);
    _mm256_store_ps(st.spacing, spacing);
    _mm256_store_ps(st.step, step);
    _mm256_store_ps(reinterpret_cast<float*>(st.sampling), sampling);
    _mm256_store_ps(reinterpret_cast<float*>(st.last), last);
    return true;
}

// The second half: the brick sums of the lanes that found a brick, the compositing, and the next
// cone for each lane whose cone ended.
VCT_AVX2 void sumAndComposite(Batch& b, LaneGroup& g) {
    const Octree& o = b.o;
    LaneState& s = g.s;
    LaneSamples& ls = g.ls;
    const Step& st = g.step;
    const __m256 zero = _mm256_setzero_ps(), one = splat(1.0f);
    const __m256 active = _mm256_castsi256_ps(_mm256_cmpgt_epi32(
            _mm256_load_si256(reinterpret_cast<const __m256i*>(s.query)), _mm256_set1_epi32(-1)));
    const __m256 sampling = _mm256_load_ps(reinterpret_cast<const float*>(st.sampling));
    const __m256i none = _mm256_set1_epi32(-1);
    const __m256i found = _mm256_andnot_si256(
            _mm256_and_si256(
                    _mm256_cmpeq_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(st.brick0)), none),
                    _mm256_cmpeq_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(st.brick1)), none)),
            _mm256_castps_si256(sampling));
    __m256i* samples = reinterpret_cast<__m256i*>(s.samples);
    _mm256_store_si256(samples, _mm256_sub_epi32(_mm256_load_si256(samples), _mm256_castps_si256(sampling)));
    const int foundLanes = _mm256_movemask_ps(_mm256_castsi256_ps(found));
    for (int mask = foundLanes; mask; mask &= mask - 1) {
        const int lane = __builtin_ctz(unsigned(mask));
        const vec3 dir(s.dx[lane], s.dy[lane], s.dz[lane]);
        const ConeSample c = coneSampleFromBricks(
                o, vec3(ls.px[lane], ls.py[lane], ls.pz[lane]),
                ivec3(st.cellX[lane], st.cellY[lane], st.cellZ[lane]), st.level0[lane], st.share[lane],
                uint32_t(st.brick0[lane]), uint32_t(st.brick1[lane]), b.options.anisotropic ? &dir : nullptr);
        ls.opacity[lane] = c.opacity, ls.isoOpacity[lane] = c.isoOpacity;
        ls.normalX[lane] = c.normal.x, ls.normalY[lane] = c.normal.y, ls.normalZ[lane] = c.normal.z;
        ls.lightX[lane] = c.lightDir.x, ls.lightY[lane] = c.lightDir.y, ls.lightZ[lane] = c.lightDir.z;
        ls.radianceR[lane] = c.radiance.x, ls.radianceG[lane] = c.radiance.y,
        ls.radianceB[lane] = c.radiance.z;
        ls.emissionR[lane] = c.emission.x, ls.emissionG[lane] = c.emission.y,
        ls.emissionB[lane] = c.emission.z;
    }

    // Composite (traceCone's): opacity per spacing of its level, corrected for the step.
    const __m256 t = _mm256_load_ps(s.t);
    const __m256 dx = _mm256_load_ps(s.dx), dy = _mm256_load_ps(s.dy), dz = _mm256_load_ps(s.dz);
    const __m256 spacing = _mm256_load_ps(st.spacing), step = _mm256_load_ps(st.step);
    const __m256 last = _mm256_load_ps(reinterpret_cast<const float*>(st.last));
    const __m256 opacity = _mm256_load_ps(ls.opacity);
    const __m256 seen = _mm256_and_ps(sampling, _mm256_cmp_ps(opacity, splat(1e-6f), _CMP_GT_OQ));
    if (!_mm256_testz_ps(seen, seen)) {
        const __m256 clear = _mm256_sub_ps(one, _mm256_min_ps(opacity, one));  // 1 − α
        const __m256 ratio = _mm256_div_ps(step, spacing);
        const __m256 power = _mm256_and_ps(exp2Ps(_mm256_mul_ps(ratio, log2Ps(clear))),
                                           _mm256_cmp_ps(clear, zero, _CMP_GT_OQ));
        const __m256 corrected =
                _mm256_sub_ps(one, _mm256_blendv_ps(power, _mm256_sqrt_ps(clear),
                                                    _mm256_cmp_ps(ratio, splat(0.5f), _CMP_EQ_OQ)));
        const __m256 transmittance = _mm256_load_ps(s.transmittance);
        const __m256 attenuated = _mm256_mul_ps(transmittance, corrected);
        const __m256 weight = _mm256_div_ps(attenuated, opacity);  // un-premultiplies
        const __m256 lit = _mm256_mul_ps(weight, litSideVisibilityPs(ls, dx, dy, dz));
        addMasked(s.radianceR, _mm256_mul_ps(lit, _mm256_load_ps(ls.radianceR)), seen);
        addMasked(s.radianceG, _mm256_mul_ps(lit, _mm256_load_ps(ls.radianceG)), seen);
        addMasked(s.radianceB, _mm256_mul_ps(lit, _mm256_load_ps(ls.radianceB)), seen);
        addMasked(s.emissionR, _mm256_mul_ps(weight, _mm256_load_ps(ls.emissionR)), seen);
        addMasked(s.emissionG, _mm256_mul_ps(weight, _mm256_load_ps(ls.emissionG)), seen);
        addMasked(s.emissionB, _mm256_mul_ps(weight, _mm256_load_ps(ls.emissionB)), seen);
        addMasked(s.occlusion, _mm256_div_ps(attenuated, _mm256_fmadd_ps(splat(b.options.aoFalloff), t, one)),
                  seen);
        _mm256_store_ps(s.transmittance,
                        _mm256_blendv_ps(transmittance,
                                         _mm256_mul_ps(transmittance, _mm256_sub_ps(one, corrected)), seen));
    }
    const __m256 advanced = _mm256_blendv_ps(t, _mm256_add_ps(t, step), sampling);
    _mm256_store_ps(s.t, advanced);
    _mm256_store_ps(reinterpret_cast<float*>(s.last), last);
    // The loop condition of traceCone: t < maximum distance, transmittance > 0.01, not last.
    const __m256 goesOn = _mm256_andnot_ps(
            last, _mm256_and_ps(_mm256_cmp_ps(advanced, splat(b.maxDistance), _CMP_LT_OQ),
                                _mm256_cmp_ps(_mm256_load_ps(s.transmittance), splat(0.01f), _CMP_GT_OQ)));
    const __m256 done = _mm256_andnot_ps(_mm256_and_ps(goesOn, sampling), active);
    for (int mask = _mm256_movemask_ps(done); mask; mask &= mask - 1) {
        const int lane = __builtin_ctz(unsigned(mask));
        finishLane(s, lane, b.results);
        startLane(s, lane, b.queries, b.next, b.maxDistance, b.results);
    }
}

VCT_AVX2 void traceConesAvx2(const Octree& o, const TopNodes& top, std::span<const ConeQuery> queries,
                             float tanHalfAngle, const ConeOptions& options, std::span<ConeResult> results) {
    Batch batch{o, top, queries, results, tanHalfAngle, options, coneMaxDistance(o, options)};
    constexpr int kGroups = 2;
    LaneGroup groups[kGroups];
    for (LaneGroup& g : groups)
        for (int lane = 0; lane < kLanes; ++lane)
            startLane(g.s, lane, queries, batch.next, batch.maxDistance, results);
    bool live[kGroups];
    for (;;) {
        bool any = false;
        for (int k = 0; k < kGroups; ++k) any |= live[k] = marchAndDescend(batch, groups[k]);
        if (!any) return;
        for (int k = 0; k < kGroups; ++k)
            if (live[k]) sumAndComposite(batch, groups[k]);
    }
}
#undef VCT_AVX2
#endif

}  // namespace

TopNodes topNodes(const Octree& o) {
    TopNodes top;
    if (o.nodes.empty()) return top;
    top.depth = std::min(TopNodes::kMaxDepth, o.leafLevel);
    top.nodes.assign(topLevelStart(top.depth + 1), svo::kNull);
    top.nodes[0] = 0;  // the root
    for (int k = 0; k < top.depth; ++k) {
        const uint32_t side = 1u << k;
        for (uint32_t z = 0; z < side; ++z)
            for (uint32_t y = 0; y < side; ++y)
                for (uint32_t x = 0; x < side; ++x) {
                    const uint32_t n = top.nodes[topLevelStart(k) + x + ((y + (z << k)) << k)];
                    if (n == svo::kNull || o.nodes[n].children == svo::kNull) continue;
                    for (uint32_t c = 0; c < uint32_t(svo::kTileNodes); ++c) {
                        const uint32_t cx = 2 * x + (c & 1), cy = 2 * y + ((c >> 1) & 1),
                                       cz = 2 * z + (c >> 2);
                        top.nodes[topLevelStart(k + 1) + cx + ((cy + (cz << (k + 1))) << (k + 1))] =
                                o.nodes[n].children + c;
                    }
                }
    }
    return top;
}

void traceCones(const Octree& octree, const TopNodes& top, std::span<const ConeQuery> queries,
                float tanHalfAngle, const ConeOptions& options, std::span<ConeResult> results,
                SimdPath path) {
    VCT_CHECK_EQ(queries.size(), results.size());
    VCT_CHECK(!options.lateralTaps);
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (path == SimdPath::kAvx2 && !queries.empty()) {
        VCT_CHECK_EQ(top.depth, std::min(TopNodes::kMaxDepth, octree.leafLevel));
        VCT_CHECK(!top.nodes.empty());  // an octree without nodes has no cones to trace
        traceConesAvx2(octree, top, queries, tanHalfAngle, options, results);
        return;
    }
#endif
    traceConesScalar(octree, queries, tanHalfAngle, options, results);
}

}  // namespace vct
