// The scalar and vectorized kernels (core/simd.h) give the same image: a whole cone-traced
// Cornell frame (diffuse cones in lanes and glossy cones, both bounces of the gather, anisotropic
// and isotropic) rendered with each path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "vct/core/simd.h"
#include "vct/render/renderer.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

Image render(const Scene& s, SimdPath path, bool anisotropic, int bounces) {
    const SimdPath before = activeSimdPath();
    setSimdPath(path);
    RenderOptions o;
    o.mode = RenderMode::Vct;
    o.width = o.height = 64;
    o.voxelResolution = 64;
    o.cones.anisotropic = anisotropic;
    o.bounces = bounces;
    Result<Image> img = renderImage(s, o);
    setSimdPath(before);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(64, 64);
}

// Tolerance: 1e-4 of the image's mean, per pixel. The kernels differ by float rounding (a few
// ulps per lookup, tests/octree/sample_test.cpp; the diffuse cones' lanes, cone/cone_batch.h, use
// log2 and power polynomials a few ulps from libm's); a march adds ~50 lookups and a pixel 6
// cones, and a rounding difference can move the opacity cut-off of a march by one sample.
// Today the largest difference is 2.7e-6 of the mean.
void expectFramesEqualToScalar(SimdPath path) {
    Scene s = makeCornellBox();
    for (Material& m : s.materials) m.specular = vec3(0.3f), m.exponent = 40.0f;  // glossy cones too
    for (const bool anisotropic : {true, false}) {
        for (const int bounces : {1, 2}) {
            const Image a = render(s, SimdPath::kScalar, anisotropic, bounces);
            const Image b = render(s, path, anisotropic, bounces);
            double mean = 0.0, largest = 0.0;
            for (size_t i = 0; i < a.pixels.size(); ++i)
                mean += double(a.pixels[i].x + a.pixels[i].y + a.pixels[i].z);
            mean /= 3.0 * double(a.pixels.size());
            ASSERT_GT(mean, 0.01);
            for (size_t i = 0; i < a.pixels.size(); ++i)
                for (int c = 0; c < 3; ++c)
                    largest = std::max(largest, double(std::abs(a.pixels[i][c] - b.pixels[i][c])));
            EXPECT_LE(largest, 1e-4 * mean) << (anisotropic ? "aniso" : "iso") << ", B " << bounces
                                            << ": largest pixel difference scalar vs " << simdPathName(path);
        }
    }
}

TEST(SimdPaths, ScalarAndAvx2FramesAreEqualWithinRounding) {
    if (detectedSimdPath() < SimdPath::kAvx2) GTEST_SKIP() << "this CPU has no AVX2";
    expectFramesEqualToScalar(SimdPath::kAvx2);
}

TEST(SimdPaths, ScalarAndAvx512FramesAreEqualWithinRounding) {
    if (detectedSimdPath() < SimdPath::kAvx512) GTEST_SKIP() << "this CPU has no AVX-512";
    expectFramesEqualToScalar(SimdPath::kAvx512);
}

// VCT_SIMD and setSimdPath never choose a path the CPU lacks, and the names are the ones the
// README and `vct bench --json` give.
TEST(SimdPaths, ChosenPathsAreOnesTheCpuHas) {
    const SimdPath before = activeSimdPath();
    for (const SimdPath p : {SimdPath::kScalar, SimdPath::kAvx2, SimdPath::kAvx512}) {
        setSimdPath(p);
        EXPECT_EQ(activeSimdPath(), std::min(p, detectedSimdPath())) << simdPathName(p);
    }
    setSimdPath(before);
    EXPECT_STREQ(simdPathName(SimdPath::kScalar), "scalar");
    EXPECT_STREQ(simdPathName(SimdPath::kAvx2), "avx2");
    EXPECT_STREQ(simdPathName(SimdPath::kAvx512), "avx512");
}

}  // namespace
}  // namespace vct
