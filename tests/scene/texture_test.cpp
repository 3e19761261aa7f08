// Textures: sRGB decoding, the mip chain (box filter in linear space), wrap-around addressing.
#include <gtest/gtest.h>

#include "vct/scene/texture.h"

namespace vct {
namespace {

TEST(Texture, MipChainDownToOneTexel) {
    std::vector<uint8_t> px(8 * 4 * 3, 128);
    const Texture t = makeTexture("t", 8, 4, 3, px.data(), false);
    ASSERT_EQ(t.levels.size(), 4u);  // 8x4, 4x2, 2x1, 1x1
    EXPECT_EQ(t.levels[3].width, 1);
    EXPECT_EQ(t.levels[3].height, 1);
}

TEST(Texture, SrgbIsDecodedAndMipsAverageInLinearSpace) {
    // A 2×1 texture black | white (sRGB): the 1×1 mip is the linear mean 0.5, not sRGB 0.5.
    const uint8_t px[2 * 3] = {0, 0, 0, 255, 255, 255};
    const Texture t = makeTexture("t", 2, 1, 3, px, true);
    // Stored as 8-bit sRGB: linear 0.5 encodes to 188/255 → 0.5029 decoded (quantization).
    EXPECT_NEAR(t.sample(vec2(0.5f), 1.0f).x, 0.5f, 0.004f);
    // Level 0 at a texel centre returns that texel exactly.
    EXPECT_NEAR(t.sample(vec2(0.75f, 0.5f), 0.0f).x, 1.0f, 1e-6f);
    EXPECT_NEAR(t.sample(vec2(0.25f, 0.5f), 0.0f).x, 0.0f, 1e-6f);
    const uint8_t mid[3] = {188, 188, 188};
    EXPECT_NEAR(makeTexture("m", 1, 1, 3, mid, true).sample(vec2(0.5f), 0.0f).x, 0.5029f, 1e-3f);
}

TEST(Texture, RepeatAddressingAndAlphaExpansion) {
    const uint8_t px[2 * 2] = {10, 255, 200, 0};  // grey + alpha
    const Texture t = makeTexture("t", 2, 1, 2, px, false);
    // uv 1.25 wraps to 0.25 (the first texel's centre); alpha is carried, grey fills rgb.
    const vec4 a = t.sample(vec2(1.25f, 0.5f), 0.0f);
    EXPECT_NEAR(a.x, 10.0f / 255.0f, 1e-6f);
    EXPECT_NEAR(a.z, 10.0f / 255.0f, 1e-6f);
    EXPECT_NEAR(a.w, 1.0f, 1e-6f);
    const vec4 b = t.sample(vec2(-0.25f, 0.5f), 0.0f);  // wraps to 0.75
    EXPECT_NEAR(b.w, 0.0f, 1e-6f);
    // Non-finite uv and lod fall back to (0,0) and level 0 instead of reading out of bounds.
    const vec4 c = t.sample(vec2(std::nanf(""), 1e30f), std::nanf(""));
    EXPECT_TRUE(std::isfinite(c.x));
}

TEST(Texture, RepeatIsPeriodicOverManyPeriods) {
    // 3×5 texels of distinct values (odd sizes: no power-of-two shortcut); the texel wrap is
    // exact for coordinates below 2^24 texels, so whole periods of uv give the same bilinear
    // sample, both signs, far from the origin. Tolerance: the bilinear weights of uv + k differ from
    // those of uv by the float rounding of the larger coordinate (k = 4096: 2^-11 of a texel).
    uint8_t px[3 * 5];
    for (int i = 0; i < 15; ++i) px[i] = uint8_t(17 * i);
    const Texture t = makeTexture("p", 3, 5, 1, px, false);
    for (float u : {0.05f, 0.3f, 0.5f, 0.97f}) {
        for (float v : {0.02f, 0.41f, 0.88f}) {
            const float ref = t.sample(vec2(u, v), 0.0f).x;
            for (float k : {-4096.0f, -3.0f, -1.0f, 1.0f, 7.0f, 4096.0f}) {
                SCOPED_TRACE(testing::Message() << "uv " << u << ", " << v << ", period " << k);
                EXPECT_NEAR(t.sample(vec2(u + k, v + k), 0.0f).x, ref, 2e-3f);
            }
        }
    }
}

}  // namespace
}  // namespace vct
