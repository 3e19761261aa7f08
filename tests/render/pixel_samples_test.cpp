// The pixel-sample positions of the G-buffer and the path tracer (render/camera.h pixelJitter):
// the R2 lattice with a random shift per pixel, whose first N points cover the pixel evenly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "vct/render/camera.h"
#include "vct/render/gbuffer.h"

namespace vct {
namespace {

// Every pixel's first N samples split evenly between the halves and the quadrants of the pixel.
// The bounds are the R2 lattice's worst over 20,000 random shifts (halves within 1, 2 and 3 of N/2
// for N = 4, 16 and 64, quadrants within 1, 2 and 4 of N/4); independent uniform positions miss
// them by far (halves up to 6 from N/2 at 16, 13 at 64, over 2,000 pixels).
TEST(PixelSamples, CoverThePixelEvenly) {
    struct Case {
        int n, half, quadrant;
    };
    for (const auto [n, halfBound, quadrantBound] : {Case{4, 1, 1}, Case{16, 2, 2}, Case{64, 3, 4}}) {
        int worstHalf = 0, worstQuadrant = 0;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                int left = 0, low = 0, quadrant[4] = {};
                for (int s = 0; s < n; ++s) {
                    const vec2 j = pixelJitter(7, x, y, uint64_t(s));
                    ASSERT_TRUE(j.x >= 0.0f && j.x < 1.0f && j.y >= 0.0f && j.y < 1.0f) << j.x << " " << j.y;
                    left += j.x < 0.5f;
                    low += j.y < 0.5f;
                    ++quadrant[(j.x >= 0.5f) + 2 * (j.y >= 0.5f)];
                }
                worstHalf = std::max({worstHalf, std::abs(2 * left - n), std::abs(2 * low - n)});
                for (const int q : quadrant) worstQuadrant = std::max(worstQuadrant, std::abs(4 * q - n));
            }
        // The deviations are kept doubled (halves) and quadrupled (quadrants), as integers.
        EXPECT_LE(worstHalf, 2 * halfBound) << n << " samples";
        EXPECT_LE(worstQuadrant, 4 * quadrantBound) << n << " samples";
    }
}

// Each pixel has its own shift (else every pixel's samples would sit at the same places and
// alias alike), fixed by the seed; one sample per pixel is the pixel's centre.
TEST(PixelSamples, AreShiftedPerPixelAndSeededAndOneIsTheCentre) {
    EXPECT_NE(pixelJitter(7, 3, 5, 0), pixelJitter(7, 4, 5, 0));
    EXPECT_NE(pixelJitter(7, 3, 5, 0), pixelJitter(8, 3, 5, 0));
    EXPECT_EQ(pixelJitter(7, 3, 5, 2), pixelJitter(7, 3, 5, 2));
    EXPECT_EQ(pixelSamplePosition(3, 5, 0, 1, 7), vec2(3.5f, 5.5f));
    EXPECT_EQ(pixelSamplePosition(3, 5, 2, 4, 7), vec2(3.0f, 5.0f) + pixelJitter(7, 3, 5, 2));
}

}  // namespace
}  // namespace vct
