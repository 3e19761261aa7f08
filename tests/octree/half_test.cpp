// The halves the octree's pools store (core/half.h): exact widening, round-to-nearest-even
// narrowing, clamping instead of overflow, and the portable conversions equal to F16C's.
#include <cmath>
#include <cstdint>
#include <limits>

#include <gtest/gtest.h>

#include "vct/core/half.h"
#include "vct/core/rng.h"

namespace vct {
namespace {

Half fromBits(uint16_t bits) {
    Half h;
    h.bits = bits;
    return h;
}

bool isNanBits(uint16_t bits) {
    return (bits & 0x7C00u) == 0x7C00u && (bits & 0x3FFu) != 0;
}

// Every one of the 65536 patterns: the portable widening equals the active one (F16C where the
// build has it), and narrowing the widened value gives the pattern back (the halves are a subset
// of the floats). Infinities are the exception: they are clamped to ±65504.
TEST(Half, EveryPatternWidensExactlyAndNarrowsBack) {
    for (uint32_t bits = 0; bits <= 0xFFFFu; ++bits) {
        const uint16_t h = uint16_t(bits);
        const float f = fromBits(h);
        const float portable = detail::floatFromHalfPortable(h);
        if (isNanBits(h)) {
            EXPECT_TRUE(std::isnan(f) && std::isnan(portable)) << std::hex << bits;
            EXPECT_TRUE(isNanBits(Half(f).bits)) << std::hex << bits;
            continue;
        }
        ASSERT_EQ(std::bit_cast<uint32_t>(f), std::bit_cast<uint32_t>(portable)) << std::hex << bits;
        if (std::isinf(f)) {
            EXPECT_EQ(float(Half(f)), std::copysign(kHalfMax, f));
            continue;
        }
        ASSERT_EQ(Half(f).bits, h) << std::hex << bits;
    }
}

// Known values: the largest half, the smallest subnormal and ties to even on both sides of it.
TEST(Half, RoundsToNearestEvenAndClampsBeyondTheLargestHalf) {
    EXPECT_EQ(Half(1.0f).bits, 0x3C00u);
    EXPECT_EQ(Half(-2.0f).bits, 0xC000u);
    EXPECT_EQ(Half(65504.0f).bits, 0x7BFFu);
    EXPECT_EQ(Half(1e9f).bits, 0x7BFFu);  // clamped, not infinite
    EXPECT_EQ(Half(-std::numeric_limits<float>::infinity()).bits, 0xFBFFu);
    EXPECT_TRUE(std::isnan(float(Half(std::numeric_limits<float>::quiet_NaN()))));
    // 1 + 2⁻¹¹ is halfway between 1 and 1 + 2⁻¹⁰: to the even 1; 1 + 3·2⁻¹¹ up to 1 + 2⁻⁹.
    EXPECT_EQ(Half(1.0f + std::ldexp(1.0f, -11)).bits, 0x3C00u);
    EXPECT_EQ(Half(1.0f + 3.0f * std::ldexp(1.0f, -11)).bits, 0x3C02u);
    // Subnormals: 2⁻²⁴ is the smallest; 2⁻²⁵ ties to 0, 1.5·2⁻²⁵ rounds up, 3·2⁻²⁵ ties to 2.
    EXPECT_EQ(Half(std::ldexp(1.0f, -24)).bits, 0x0001u);
    EXPECT_EQ(Half(std::ldexp(1.0f, -25)).bits, 0x0000u);
    EXPECT_EQ(Half(1.5f * std::ldexp(1.0f, -25)).bits, 0x0001u);
    EXPECT_EQ(Half(3.0f * std::ldexp(1.0f, -25)).bits, 0x0002u);
    EXPECT_EQ(Half(-std::ldexp(1.0f, -30)).bits, 0x8000u);  // −0
}

// Random floats over the whole half range, and values halfway between neighbouring halves (the
// ties): the portable narrowing gives the active conversion's bits (F16C's, where the build has
// it), and the result is within half an ulp: 2⁻¹¹ relative for normal halves.
TEST(Half, PortableNarrowingEqualsTheActiveOneWithinHalfAnUlp) {
    Rng rng(7, 1);
    for (int i = 0; i < 200000; ++i) {
        const float magnitude = std::ldexp(1.0f, int(rng.nextU32() % 41) - 26);  // 2⁻²⁶ … 2¹⁴
        const float f = (rng.next() < 0.5f ? -1.0f : 1.0f) * magnitude * (1.0f + rng.next());
        const Half h(f);
        ASSERT_EQ(detail::halfBitsPortable(f), h.bits) << f;
        if (std::abs(f) >= std::ldexp(1.0f, -14))
            ASSERT_LE(std::abs(float(h) - f), std::ldexp(std::abs(f), -11)) << f;
        else
            ASSERT_LE(std::abs(float(h) - f), std::ldexp(1.0f, -25)) << f;  // subnormal: half of 2⁻²⁴
    }
    for (uint32_t bits = 0; bits < 0x7BFFu; ++bits) {
        const float a = fromBits(uint16_t(bits)), b = fromBits(uint16_t(bits + 1));
        const float tie = 0.5f * (a + b);  // exact in float
        ASSERT_EQ(detail::halfBitsPortable(tie), Half(tie).bits) << std::hex << bits;
        ASSERT_EQ(Half(tie).bits & 1u, 0u) << std::hex << bits;
    }
}

}  // namespace
}  // namespace vct
