// Texture filtering against the pixel: a sample's texture footprint is its share of the pixel
// (CameraFrame::sampleSpread), so that many samples per pixel converge to the full-resolution
// texture integrated over the pixel, not to the pixel footprint's blurrier mip level.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_scenes.h"
#include "vct/render/renderer.h"
#include "vct/scene/texture.h"

namespace vct {
namespace {

constexpr int kImage = 64;     // pixels across
constexpr int kTexture = 256;  // texels across: 4 per pixel, so the pixel's mip level is 2

// A plane seen straight from above, filling the image exactly, its albedo texture four quadrants
// of 0 and 1 (edges along the image's centre lines), lit by a sun of irradiance π: the truth of a
// pixel is the fraction of it over white, 0 or 1 but for the centre lines' pixels' own halves.
Scene quadrantScene() {
    Scene s = test::makeLitPlane(1.0f, 5.0f * std::tan(0.5f * kPi / 180.0f));  // fov 1° from 5 m
    std::vector<uint8_t> px(size_t(kTexture) * kTexture * 3);
    for (int y = 0; y < kTexture; ++y)
        for (int x = 0; x < kTexture; ++x) {
            const uint8_t v = ((x < kTexture / 2) != (y < kTexture / 2)) ? 255 : 0;
            for (int c = 0; c < 3; ++c) px[(size_t(y) * kTexture + size_t(x)) * 3 + size_t(c)] = v;
        }
    s.textures.push_back(makeTexture("quadrants", kTexture, kTexture, 3, px.data(), false));
    s.materials[0].albedoTexture = 0;
    s.lights = {Light{.type = LightType::Directional, .direction = vec3(0, -1, 0), .irradiance = vec3(kPi)}};
    s.environment.radiance = vec3(0.0f);
    return s;
}

// The largest distance from 0 or 1 of the pixels beside the centre lines (where the pixel
// footprint's level blurs the edge into its neighbours), leaving out the border and the centre.
float worstEdgePixel(const Image& img) {
    float worst = 0.0f;
    const int c = kImage / 2;
    for (int i = 4; i < kImage - 4; ++i) {
        if (std::abs(i - c) < 3) continue;
        for (const int k : {c - 1, c}) {
            for (const vec3 v : {img.at(i, k), img.at(k, i)}) {
                const float x = v.x;
                worst = std::max(worst, std::min(std::abs(x), std::abs(1.0f - x)));
            }
        }
    }
    return worst;
}

// Renders the quadrant plane and checks the pixels beside its edges. With the pixel's own
// footprint (level 2, a texel per pixel, bilinear) the pixel beside an edge takes 1/8 of the other
// side and more with the trilinear blend; with a 64th of the pixel per sample or less (level 0, a
// quarter-pixel texel) about 1/64. 0.05 lies between, with room for the samples' noise (64 or more
// stratified positions over the pixel: under 0.01).
void expectEdgesResolved(RenderOptions o, const char* name) {
    o.width = o.height = kImage;
    Result<Image> img = renderImage(quadrantScene(), o);
    ASSERT_TRUE(img.ok()) << img.error().message;
    const float worst = worstEdgePixel(*img);
    if (worst > 0.05f) test::writeFailureImage(name, *img);
    EXPECT_LE(worst, 0.05f);
    // Half the image is white: the mean does not depend on the filtering (within the noise).
    EXPECT_NEAR(test::meanPixel(*img).x, 0.5f, 0.01f);
}

TEST(TextureFootprint, ManyPathsPerPixelResolveTheTextureInsideThePixel) {
    expectEdgesResolved({.mode = RenderMode::Reference, .bounces = 0, .spp = 256},
                        "texture_footprint_reference");
}

// The G-buffer's samples (--aa N, here 64: an eighth of the pixel each, still level 0) alike.
TEST(TextureFootprint, ManyPrimarySamplesResolveTheTextureInsideThePixel) {
    expectEdgesResolved({.mode = RenderMode::Direct, .aa = 64}, "texture_footprint_direct");
}

}  // namespace
}  // namespace vct
