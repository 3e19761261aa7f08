// IEEE 754 binary16 ("half") storage for the octree's voxel attributes (octree/layout.h): the
// format of a GPU's RGBA16F textures, half the bytes of a float — half the pools' memory, and of
// their first touch, a large part of building them.
//
// Only storage: values are converted to float to be computed with. Conversion rounds to nearest
// even; values beyond the largest half (±65504, infinities included) are clamped to it rather
// than becoming infinite (a brick sample is a premultiplied radiance or colour; an infinity would
// poison every filtered level above it). 11 significant bits: a relative error of at most 2⁻¹¹ ≈ 4.9e-4 per
// stored value, and values below 6.1e-5 lose relative precision (subnormals, down to 6e-8).
// With F16C (x86-64-v3) the conversions are single instructions; elsewhere the bit manipulations
// below give the same results.
#pragma once

#include <bit>
#include <cstdint>

#if defined(__F16C__)
#include <immintrin.h>
#endif

#include "vct/core/math.h"

namespace vct {

inline constexpr float kHalfMax = 65504.0f;

/// The bits of a binary16 value.
struct Half {
    uint16_t bits = 0;
    Half() = default;
    Half(float f);           // NOLINT: storing a float rounds it, as storing into a float texture does
    operator float() const;  // NOLINT: reading converts exactly
    friend bool operator==(Half a, Half b) = default;
};
static_assert(sizeof(Half) == 2);

/// Three halves, the storage of a vec3 attribute (6 bytes, no padding).
struct Half3 {
    Half c[3];
    Half3() = default;
    Half3(vec3 v) : c{Half(v.x), Half(v.y), Half(v.z)} {}                          // NOLINT: as Half(float)
    operator vec3() const { return vec3(float(c[0]), float(c[1]), float(c[2])); }  // NOLINT
    friend bool operator==(const Half3& a, const Half3& b) = default;
};
static_assert(sizeof(Half3) == 6);

namespace detail {
// Round to nearest even, for |f| ≤ kHalfMax or NaN (the caller clamps).
constexpr uint16_t halfBitsPortable(float f) {
    const uint32_t x = std::bit_cast<uint32_t>(f);
    const uint32_t sign = (x >> 16) & 0x8000u;
    const uint32_t abs = x & 0x7FFFFFFFu;
    if (abs > 0x7F800000u) return uint16_t(sign | 0x7E00u);  // NaN: a quiet NaN
    if (abs >= 0x38800000u) {                                // normal half (≥ 2⁻¹⁴)
        // Re-bias the exponent (127 → 15) and round the 13 dropped mantissa bits.
        const uint32_t h = (abs - 0x38000000u) >> 13;
        const uint32_t rest = abs & 0x1FFFu;
        const uint32_t round = (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ? 1u : 0u;
        return uint16_t(sign | (h + round));
    }
    if (abs < 0x33000000u) return uint16_t(sign);  // below half the smallest subnormal: ±0
    // Subnormal half: the value in units of 2⁻²⁴, rounded to nearest even.
    const uint32_t exponent = abs >> 23;  // 102 … 112
    const uint32_t mantissa = (abs & 0x7FFFFFu) | 0x800000u;
    const uint32_t shift = 126u - exponent;  // 14 … 24
    const uint32_t h = mantissa >> shift;
    const uint32_t rest = mantissa & ((1u << shift) - 1u), halfway = 1u << (shift - 1u);
    const uint32_t round = (rest > halfway || (rest == halfway && (h & 1u))) ? 1u : 0u;
    return uint16_t(sign | (h + round));
}

constexpr float floatFromHalfPortable(uint16_t h) {
    const uint32_t sign = uint32_t(h & 0x8000u) << 16;
    const uint32_t exponent = (h >> 10) & 0x1Fu, mantissa = h & 0x3FFu;
    if (exponent == 0x1Fu) return std::bit_cast<float>(sign | 0x7F800000u | (mantissa << 13));
    if (exponent != 0) return std::bit_cast<float>(sign | ((exponent + 112u) << 23) | (mantissa << 13));
    // Zero or subnormal: mantissa × 2⁻²⁴, exact in float.
    const float m = float(mantissa) * (1.0f / 16777216.0f);
    return sign ? -m : m;
}
}  // namespace detail

inline Half::Half(float f) {
    // A NaN fails both comparisons and stays NaN.
    const float clamped = f > kHalfMax ? kHalfMax : (f < -kHalfMax ? -kHalfMax : f);
#if defined(__F16C__)
    bits = uint16_t(_cvtss_sh(clamped, _MM_FROUND_TO_NEAREST_INT));
#else
    bits = detail::halfBitsPortable(clamped);
#endif
}

inline Half::operator float() const {
#if defined(__F16C__)
    return _cvtsh_ss(bits);
#else
    return detail::floatFromHalfPortable(bits);
#endif
}

/// Four floats to halves at once (as Half(float) each: rounded to nearest even, clamped, NaN kept).
inline void narrow4(const float in[4], Half out[4]) {
#if defined(__F16C__)
    // min/max return their second operand where either is NaN: the NaN passes through.
    __m128 v = _mm_min_ps(_mm_set1_ps(kHalfMax), _mm_loadu_ps(in));
    v = _mm_max_ps(_mm_set1_ps(-kHalfMax), v);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT));
#else
    for (int i = 0; i < 4; ++i) out[i] = Half(in[i]);
#endif
}

/// Eight floats to halves at once (as narrow4 each, in one instruction with AVX and F16C).
inline void narrow8(const float in[8], Half out[8]) {
#if defined(__AVX__) && defined(__F16C__)
    __m256 v = _mm256_min_ps(_mm256_set1_ps(kHalfMax), _mm256_loadu_ps(in));
    v = _mm256_max_ps(_mm256_set1_ps(-kHalfMax), v);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm256_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT));
#else
    narrow4(in, out);
    narrow4(in + 4, out + 4);
#endif
}

}  // namespace vct
