// Paper §5.2's cone march (cone_trace.cpp) for many cones at once: a SIMD lane per cone, eight
// with AVX2 and sixteen with AVX-512 (the march itself is cone_lanes.inl). The scalar path, and
// compilers other than GCC and Clang, trace one cone at a time.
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

}  // namespace

// The march in lanes, once per instruction set: cone_lanes.inl over each set's operations `V`,
// each in a target region (GCC's target pragma, Clang's attribute pragma), so that the AVX-512
// code is only ever run where the CPU has it.
#if defined(__x86_64__) && defined(__GNUC__)
#define VCT_CONE_LANES 1

#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,fma,f16c"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,fma,f16c")
#endif
namespace lanes8 {
namespace {

// AVX2: eight lanes; a mask is a float vector whose lanes are all ones or all zeros.
struct V {
    static constexpr int kLanes = 8;
    using F = __m256;
    using I = __m256i;
    using M = __m256;
    static F splat(float v) { return _mm256_set1_ps(v); }
    static I splatI(int v) { return _mm256_set1_epi32(v); }
    static F load(const float* p) { return _mm256_load_ps(p); }
    static I loadI(const int32_t* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }
    static void store(float* p, F v) { _mm256_store_ps(p, v); }
    static void storeI(int32_t* p, I v) { _mm256_store_si256(reinterpret_cast<__m256i*>(p), v); }
    static F fmadd(F a, F b, F c) { return _mm256_fmadd_ps(a, b, c); }
    static F fnmadd(F a, F b, F c) { return _mm256_fnmadd_ps(a, b, c); }
    static F min(F a, F b) { return _mm256_min_ps(a, b); }
    static F max(F a, F b) { return _mm256_max_ps(a, b); }
    static F floor(F a) { return _mm256_floor_ps(a); }
    static F roundNearest(F a) { return _mm256_round_ps(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
    static F sqrt(F a) { return _mm256_sqrt_ps(a); }
    static F abs(F a) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a); }
    static M lt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
    static M le(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
    static M gt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
    static M ge(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_GE_OQ); }
    static M eq(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_EQ_OQ); }
    static M mand(M a, M b) { return _mm256_and_ps(a, b); }
    static M mor(M a, M b) { return _mm256_or_ps(a, b); }
    static M mandnot(M a, M b) { return _mm256_andnot_ps(a, b); }  // ¬a ∧ b
    static M mnot(M a) { return _mm256_xor_ps(a, _mm256_castsi256_ps(_mm256_set1_epi32(-1))); }
    static bool any(M a) { return !_mm256_testz_ps(a, a); }
    static unsigned bits(M a) { return unsigned(_mm256_movemask_ps(a)); }
    static F select(M m, F a, F b) { return _mm256_blendv_ps(b, a, m); }  // m ? a : b
    static F keep(M m, F a) { return _mm256_and_ps(a, m); }               // m ? a : 0
    static I toInt(F a) { return _mm256_cvtps_epi32(a); }
    static I truncInt(F a) { return _mm256_cvttps_epi32(a); }
    static F toFloat(I a) { return _mm256_cvtepi32_ps(a); }
    static I bitsOf(F a) { return _mm256_castps_si256(a); }
    static F floatBits(I a) { return _mm256_castsi256_ps(a); }
    static I addI(I a, I b) { return _mm256_add_epi32(a, b); }
    static I subI(I a, I b) { return _mm256_sub_epi32(a, b); }
    static I minI(I a, I b) { return _mm256_min_epi32(a, b); }
    static I andI(I a, I b) { return _mm256_and_si256(a, b); }
    static I orI(I a, I b) { return _mm256_or_si256(a, b); }
    static I slli(I a, int n) { return _mm256_slli_epi32(a, n); }
    static I srli(I a, int n) { return _mm256_srli_epi32(a, n); }
    static I sllv(I a, I n) { return _mm256_sllv_epi32(a, n); }
    static I srlv(I a, I n) { return _mm256_srlv_epi32(a, n); }
    static M eqI(I a, I b) { return _mm256_castsi256_ps(_mm256_cmpeq_epi32(a, b)); }
    static M gtI(I a, I b) { return _mm256_castsi256_ps(_mm256_cmpgt_epi32(a, b)); }
    static I selectI(M m, I a, I b) { return _mm256_blendv_epi8(b, a, _mm256_castps_si256(m)); }
    static M maskOf(I a) { return _mm256_castsi256_ps(a); }  // a's lanes are −1 or 0
    static I intOf(M m) { return _mm256_castps_si256(m); }   // −1 or 0
    // base[index] where m, −1 elsewhere.
    static I gather(const int* base, I index, M m) {
        return _mm256_mask_i32gather_epi32(_mm256_set1_epi32(-1), base, index, _mm256_castps_si256(m), 4);
    }
    // table[index], index ∈ [0, 8).
    static I lookup8(const int32_t* table, I index) {
        return _mm256_permutevar8x32_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(table)),
                                           index);
    }
};

#include "vct/cone/cone_lanes.inl"

}  // namespace
}  // namespace lanes8
#if defined(__clang__)
#pragma clang attribute pop
#pragma clang attribute push(__attribute__((target("avx512f,avx512vl,avx512dq,avx512bw,avx2,fma,f16c"))), \
                             apply_to = function)
#else
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("avx512f,avx512vl,avx512dq,avx512bw,avx2,fma,f16c")
// GCC 12's AVX-512 intrinsics start many results from _mm512_undefined_*() (a self-initialised
// variable), which its uninitialised-use analysis reports once they are inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
namespace lanes16 {
namespace {

// AVX-512: sixteen lanes; a mask is a mask register's 16 bits.
struct V {
    static constexpr int kLanes = 16;
    using F = __m512;
    using I = __m512i;
    using M = __mmask16;
    static F splat(float v) { return _mm512_set1_ps(v); }
    static I splatI(int v) { return _mm512_set1_epi32(v); }
    static F load(const float* p) { return _mm512_load_ps(p); }
    static I loadI(const int32_t* p) { return _mm512_load_si512(p); }
    static void store(float* p, F v) { _mm512_store_ps(p, v); }
    static void storeI(int32_t* p, I v) { _mm512_store_si512(p, v); }
    static F fmadd(F a, F b, F c) { return _mm512_fmadd_ps(a, b, c); }
    static F fnmadd(F a, F b, F c) { return _mm512_fnmadd_ps(a, b, c); }
    static F min(F a, F b) { return _mm512_min_ps(a, b); }
    static F max(F a, F b) { return _mm512_max_ps(a, b); }
    static F floor(F a) { return _mm512_roundscale_ps(a, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC); }
    static F roundNearest(F a) {
        return _mm512_roundscale_ps(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    }
    static F sqrt(F a) { return _mm512_sqrt_ps(a); }
    static F abs(F a) { return _mm512_abs_ps(a); }
    static M lt(F a, F b) { return _mm512_cmp_ps_mask(a, b, _CMP_LT_OQ); }
    static M le(F a, F b) { return _mm512_cmp_ps_mask(a, b, _CMP_LE_OQ); }
    static M gt(F a, F b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
    static M ge(F a, F b) { return _mm512_cmp_ps_mask(a, b, _CMP_GE_OQ); }
    static M eq(F a, F b) { return _mm512_cmp_ps_mask(a, b, _CMP_EQ_OQ); }
    static M mand(M a, M b) { return M(a & b); }
    static M mor(M a, M b) { return M(a | b); }
    static M mandnot(M a, M b) { return M(~a & b); }  // ¬a ∧ b
    static M mnot(M a) { return M(~a); }
    static bool any(M a) { return a != 0; }
    static unsigned bits(M a) { return unsigned(a); }
    static F select(M m, F a, F b) { return _mm512_mask_blend_ps(m, b, a); }  // m ? a : b
    static F keep(M m, F a) { return _mm512_maskz_mov_ps(m, a); }             // m ? a : 0
    static I toInt(F a) { return _mm512_cvtps_epi32(a); }
    static I truncInt(F a) { return _mm512_cvttps_epi32(a); }
    static F toFloat(I a) { return _mm512_cvtepi32_ps(a); }
    static I bitsOf(F a) { return _mm512_castps_si512(a); }
    static F floatBits(I a) { return _mm512_castsi512_ps(a); }
    static I addI(I a, I b) { return _mm512_add_epi32(a, b); }
    static I subI(I a, I b) { return _mm512_sub_epi32(a, b); }
    static I minI(I a, I b) { return _mm512_min_epi32(a, b); }
    static I andI(I a, I b) { return _mm512_and_si512(a, b); }
    static I orI(I a, I b) { return _mm512_or_si512(a, b); }
    static I slli(I a, int n) { return _mm512_slli_epi32(a, unsigned(n)); }
    static I srli(I a, int n) { return _mm512_srli_epi32(a, unsigned(n)); }
    static I sllv(I a, I n) { return _mm512_sllv_epi32(a, n); }
    static I srlv(I a, I n) { return _mm512_srlv_epi32(a, n); }
    static M eqI(I a, I b) { return _mm512_cmpeq_epi32_mask(a, b); }
    static M gtI(I a, I b) { return _mm512_cmpgt_epi32_mask(a, b); }
    static I selectI(M m, I a, I b) { return _mm512_mask_blend_epi32(m, b, a); }
    static M maskOf(I a) { return _mm512_movepi32_mask(a); }  // a's lanes are −1 or 0
    static I intOf(M m) { return _mm512_movm_epi32(m); }      // −1 or 0
    // base[index] where m, −1 elsewhere.
    static I gather(const int* base, I index, M m) {
        return _mm512_mask_i32gather_epi32(_mm512_set1_epi32(-1), m, index, base, 4);
    }
    // table[index], index ∈ [0, 8).
    static I lookup8(const int32_t* table, I index) {
        return _mm512_permutexvar_epi32(
                index, _mm512_zextsi256_si512(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(table))));
    }
};

#include "vct/cone/cone_lanes.inl"

}  // namespace
}  // namespace lanes16
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC diagnostic pop
#pragma GCC pop_options
#endif
#endif

namespace {}  // namespace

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
#if defined(VCT_CONE_LANES)
    if (path != SimdPath::kScalar && !queries.empty()) {
        VCT_CHECK_EQ(top.depth, std::min(TopNodes::kMaxDepth, octree.leafLevel));
        VCT_CHECK(!top.nodes.empty());  // an octree without nodes has no cones to trace
        if (path == SimdPath::kAvx512)
            lanes16::traceConesLanes(octree, top, queries, tanHalfAngle, options, results);
        else
            lanes8::traceConesLanes(octree, top, queries, tanHalfAngle, options, results);
        return;
    }
#endif
    traceConesScalar(octree, queries, tanHalfAngle, options, results);
}

}  // namespace vct
