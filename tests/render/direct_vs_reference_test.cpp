// `--mode direct` and the reference path tracer at --bounces 0 estimate the same integral; they
// must agree within noise on the Cornell box, with a point light and with an area light + sky.

#include <gtest/gtest.h>

#include "support/test_scenes.h"
#include "vct/image/metrics.h"
#include "vct/render/renderer.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

Image render(const Scene& s, RenderMode mode, int spp, int aa, int size = 64, uint64_t seed = 7) {
    RenderOptions o;
    o.mode = mode;
    o.width = o.height = size;
    o.spp = spp;
    o.aa = aa;
    o.bounces = 0;
    o.seed = seed;
    Result<Image> r = renderImage(s, o);
    EXPECT_TRUE(r.ok());
    return r.ok() ? std::move(r).value() : Image(size, size);
}

TEST(DirectVsReference, CornellBoxPointLight) {
    const Scene s = makeCornellBox();
    // Both jitter 16 primary samples per pixel; the point light is exact in both, so only the
    // pixel footprint integration differs (independent jitter): means agree to < 1%.
    const Image d = render(s, RenderMode::Direct, 16, 16);
    const Image r = render(s, RenderMode::Reference, 16, 1);
    Result<ImageMetrics> m = compareImages(d, r);
    ASSERT_TRUE(m.ok());
    EXPECT_NEAR(m->energyRatio, 1.0, 0.01);
    // Per pixel, "within noise": direct vs reference differs no more than two reference renders
    // with different seeds do (edge pixels, 16 jittered samples each); 25% margin.
    const Image r2 = render(s, RenderMode::Reference, 16, 1, 64, 8);
    const double noise = compareImages(r2, r)->maeRel;
    EXPECT_LT(m->maeRel, 1.25 * noise) << "noise floor " << noise;
    EXPECT_GT(luminance(test::meanPixel(r)), 0.01f);  // the box is lit at all
}

TEST(DirectVsReference, CornellBoxAreaLightAndSky) {
    Scene s = makeCornellBox();
    s.lights.clear();
    // The published light quad, 1 cm under the ceiling, emitting 12 W/(m²·sr); a dim sky enters
    // through the open front.
    s.materials.push_back(Material{.name = "light", .albedo = vec3(0.0f), .emission = vec3(12.0f)});
    test::addQuad(s, vec3(0.343f, 0.5388f, 0.227f), vec3(0.343f, 0.5388f, 0.332f),
                  vec3(0.213f, 0.5388f, 0.332f), vec3(0.213f, 0.5388f, 0.227f),
                  uint32_t(s.materials.size() - 1));
    s.environment.radiance = vec3(0.2f, 0.25f, 0.3f);
    // 256 primary samples (a light sample each), at the positions of the reference's 256 paths
    // (render/camera.h pixelJitter, the same seed): the bright quad's edge pixels then alias alike
    // in both. (With 64, whose positions cover the pixel as evenly, their edges differed more than
    // two reference renders do: 0.0372 against a floor of 0.0262.)
    const Image d = render(s, RenderMode::Direct, 256, 256, 32);
    const Image r = render(s, RenderMode::Reference, 256, 1, 32);
    Result<ImageMetrics> m = compareImages(d, r);
    ASSERT_TRUE(m.ok());
    // 1024 pixels × 256 samples of MIS direct light: the noise of the image mean is ~0.3%;
    // 2% leaves room for the visible light quad's edge pixels.
    EXPECT_NEAR(m->energyRatio, 1.0, 0.02);
    // Per pixel: no further apart than two reference renders with different seeds (the ceiling
    // beside the two-sided light quad is very noisy in both); 25% margin.
    const Image r2 = render(s, RenderMode::Reference, 256, 1, 32, 8);
    const double noise = compareImages(r2, r)->maeRel;
    EXPECT_LT(m->maeRel, 1.25 * noise) << "noise floor " << noise;
    if (HasFailure()) {
        test::writeFailureImage("direct_vs_reference_area_direct.exr", d);
        test::writeFailureImage("direct_vs_reference_area_reference.exr", r);
    }
}

}  // namespace
}  // namespace vct
