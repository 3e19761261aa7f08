// --mode vct against the reference path tracer on Crytek Sponza lit by a sun and a sky
// (../shared/scenes; skipped with a message when absent), bounce for bounce: vct --bounces 1
// against the path tracer's --bounces 1. The indirect part of each is the render less the exact
// direct light (--mode direct with the same seed is exactly vct's direct part, and the path
// tracer's direct part in expectation).
#include <filesystem>

#include <gtest/gtest.h>

#include "support/test_scenes.h"
#include "vct/image/image.h"
#include "vct/image/metrics.h"
#include "vct/render/renderer.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

constexpr int kWidth = 160, kHeight = 90;
// The indirect parts are compared on 4×4 blocks (40×22): 512 paths per pixel leave the reference's
// indirect light too noisy per pixel in Sponza's shadowed arcades (its mae_rel against a second
// seed is then 0.5); per block the noise is a quarter of that.
constexpr int kBlock = 4;
// Primary samples per pixel of vct and --mode direct, so that their edges are antialiased like
// the path tracer's (whose paths start at random points in the pixel).
constexpr int kAa = 4;

Result<Scene> sponzaScene(const test::TempDir& dir, const std::string& obj) {
    // As bench/sponza-sun.json, at a test's image size.
    const std::string json = R"({
  "camera": {"position": [-11, 2.0, -0.4], "target": [0, 3.5, 0.3], "up": [0, 1, 0], "fov_y_deg": 60},
  "environment": {"radiance": [0.6, 0.7, 0.9]},
  "lights": [{"type": "directional", "direction": [0.25, -1, 0.15], "irradiance": [20, 19, 17]}],
  "meshes": [{"file": ")" + obj +
                             R"(", "scale": 0.01}],
  "render": {"width": 160, "height": 90, "voxel_resolution": 256, "bounces": 1}
})";
    test::writeText(dir.file("sponza.json"), json);
    return loadScene(dir.file("sponza.json"));
}

Image renderOrDie(const Scene& scene, RenderMode mode, int spp, bool anisotropic, int bounces = 1,
                  uint64_t seed = 1) {
    RenderOptions o;
    o.mode = mode;
    o.width = kWidth;
    o.height = kHeight;
    o.spp = spp;
    o.bounces = bounces;
    o.aa = kAa;
    o.voxelResolution = 256;
    o.cones.anisotropic = anisotropic;
    o.seed = seed;
    Result<Image> img = renderImage(scene, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(kWidth, kHeight);
}

TEST(VctSponza, IndirectLightAndImageAgainstTheReference) {
    const std::string obj = std::string(VCT_SHARED_SCENES_DIR) + "/crytek-sponza/sponza.obj";
    if (!std::filesystem::exists(obj)) GTEST_SKIP() << "shared scene absent: " << obj;
    const test::TempDir dir;
    Result<Scene> scene = sponzaScene(dir, std::filesystem::absolute(obj).string());
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    const Image ref = renderOrDie(*scene, RenderMode::Reference, 512, true);
    const Image direct = renderOrDie(*scene, RenderMode::Direct, 0, true);
    const Image refDirect = renderOrDie(*scene, RenderMode::Reference, 512, true, 0, 3);
    const Image refIndirect = boxDownsample(subtract(ref, refDirect), kBlock);
    const Image ref2 = renderOrDie(*scene, RenderMode::Reference, 512, true, 1, 2);
    const Result<ImageMetrics> noise =
            compareImages(boxDownsample(subtract(ref2, refDirect), kBlock), refIndirect);
    ASSERT_TRUE(noise.ok());
    // The reference's own noise (mae_rel 0.071 today) must stay well below the vct error it judges
    // (0.45), or the bounds below would measure the reference.
    EXPECT_LT(noise->maeRel, 0.2);
    for (bool aniso : {true, false}) {
        const Image vct = renderOrDie(*scene, RenderMode::Vct, 0, aniso);
        const Result<ImageMetrics> whole = compareImages(vct, ref);
        const Result<ImageMetrics> indirect =
                compareImages(boxDownsample(subtract(vct, direct), kBlock), refIndirect);
        ASSERT_TRUE(whole.ok() && indirect.ok());
        SCOPED_TRACE(aniso ? "aniso" : "iso");
        // Today (R = 256, 160×90, aa 4): aniso image energy 0.986, mae_rel 0.101, SSIM 0.722,
        // indirect energy 0.757, mae_rel 0.451 (4×4 blocks); iso 0.992, 0.102, 0.733, indirect
        // 0.847, 0.491. In Sponza the isotropic levels do as well as the anisotropic ones: its walls
        // are thick (several voxels at R = 256), where the Cornell box's are one voxel. The quality
        // issue's targets: image energy 0.97–1.03 (met), indirect energy 0.90–1.10. Bounds: the
        // image energy's target; the indirect energy a floor under today's (− 0.06: the
        // reference's noise is 0.1 % of it, the margin is for rounding and small changes), so that a
        // loss fails, and at most 1.10 (more light than the truth is no improvement); the errors
        // today's + ~10 % (mae_rel) and − 0.04 (SSIM), so that a growing error fails.
        const double indirectMae = aniso ? 0.50 : 0.54, ssimFloor = aniso ? 0.68 : 0.69;
        const double indirectFloor = aniso ? 0.70 : 0.79;
        EXPECT_LE(indirect->maeRel, indirectMae) << "indirect mae_rel (4x4 blocks)";
        EXPECT_GE(whole->ssim, ssimFloor) << "image SSIM";
        EXPECT_LE(whole->maeRel, 0.115) << "image mae_rel";
        EXPECT_GE(indirect->energyRatio, indirectFloor) << "indirect energy";
        EXPECT_LE(indirect->energyRatio, 1.10) << "indirect energy";
        EXPECT_GE(whole->energyRatio, 0.97) << "image energy";
        EXPECT_LE(whole->energyRatio, 1.03) << "image energy";
        if (HasFailure())
            test::writeFailureImage(std::string("vct_sponza_") + (aniso ? "aniso" : "iso") + ".exr", vct);
    }
}

}  // namespace
}  // namespace vct
