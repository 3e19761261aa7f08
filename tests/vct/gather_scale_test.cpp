// The interactive setting (--gather-scale): the diffuse cones at 1/2 or 1/4 of the resolution,
// upsampled by the full-resolution depth and normals (render/upsample.h). Its image error is
// asserted against the full-resolution render of the same scene, on the indirect part (vct −
// direct), where the upsampling acts.
#include <gtest/gtest.h>

#include "vct/image/metrics.h"
#include "vct/render/renderer.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

Image render(const Scene& s, RenderMode mode, int scale, int aa = 1) {
    RenderOptions o;
    o.mode = mode;
    o.aa = aa;
    o.width = o.height = 96;
    o.voxelResolution = 64;
    o.cones.gatherScale = scale;
    Result<Image> img = renderImage(s, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(96, 96);
}

TEST(GatherScale, HalfAndQuarterResolutionGathersStayCloseToFullResolution) {
    const Scene s = makeCornellBox();
    const Image direct = render(s, RenderMode::Direct, 1);
    const Image full = subtract(render(s, RenderMode::Vct, 1), direct);
    double pixel[5] = {}, block[5] = {};
    for (const int scale : {2, 4}) {
        const Image part = subtract(render(s, RenderMode::Vct, scale), direct);
        Result<ImageMetrics> m = compareImages(part, full);
        Result<ImageMetrics> b = compareImages(boxDownsample(part, 4), boxDownsample(full, 4));
        ASSERT_TRUE(m.ok() && b.ok());
        // Energy: the upsampling is a normalized weighted mean of gathered values, so it keeps the
        // full-resolution gather's (1.0015 and 1.031 today); 6 %, on either side an error.
        EXPECT_NEAR(m->energyRatio, 1.0, 0.06) << "scale " << scale;
        pixel[scale] = m->maeRel;
        block[scale] = b->maeRel;
        EXPECT_GT(m->maeRel, 0.0);  // the scale takes effect: the low-resolution gather is not the full one
    }
    // Today per pixel 0.108 (½) and 0.153 (¼), most of it the full-resolution gather's own noise
    // (the cones' start jitter differs from pixel to pixel, a low-resolution sample carries one value
    // over its block); on 4×4 blocks, where that noise averages out, 0.058 and 0.099. Bounds: today's
    // + about a quarter (the jitter's share moves with any change to the cones); a coarser gather is
    // not better.
    EXPECT_LT(pixel[2], 0.14);
    EXPECT_LT(pixel[4], 0.20);
    EXPECT_LT(block[2], 0.08);
    EXPECT_LT(block[4], 0.13);
    EXPECT_LE(block[2], block[4] * 1.05);
}

// With several samples per pixel the upsampling runs once per surface a pixel shows (a pixel's
// samples on one surface share its light, render/vct.cpp sharesLight): the half-resolution
// gather stays as close to the full-resolution one (every sample gathered) as with one sample.
TEST(GatherScale, SamplesOfAPixelShareTheUpsampledLightAndStayCloseToFullResolution) {
    const Scene s = makeCornellBox();
    const Image direct = render(s, RenderMode::Direct, 1, 4);
    const Image full = subtract(render(s, RenderMode::Vct, 1, 4), direct);
    const Image half = subtract(render(s, RenderMode::Vct, 2, 4), direct);
    Result<ImageMetrics> m = compareImages(half, full);
    Result<ImageMetrics> b = compareImages(boxDownsample(half, 4), boxDownsample(full, 4));
    ASSERT_TRUE(m.ok() && b.ok());
    // The bounds of one sample per pixel (above). Today 0.095 per pixel (a pixel's samples average
    // some of the full-resolution gathers' noise) and 0.060 on blocks, as with one sample.
    EXPECT_NEAR(m->energyRatio, 1.0, 0.06);
    EXPECT_GT(m->maeRel, 0.0);
    EXPECT_LT(m->maeRel, 0.14);
    EXPECT_LT(b->maeRel, 0.08);
}

}  // namespace
}  // namespace vct
