// --mode vct against the reference path tracer on Crytek Sponza lit by a sun and a sky
// (../shared/scenes; skipped with a message when absent), bounce for bounce: vct --bounces 1
// against the path tracer's --bounces 1. The indirect part of each is the render less the exact
// direct light (--mode direct with the same seed is exactly vct's direct part, and the path
// tracer's direct part in expectation).
#include <filesystem>

#include <gtest/gtest.h>

#include <cstdio>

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
    std::printf(
            "[measured] Sponza reference vs reference (seed 2 vs 1), indirect (4x4 blocks): energy %.4f "
            "mae_rel %.4f\n",
            noise->energyRatio, noise->maeRel);
    // The reference's own noise (measured mae_rel 0.098) must stay well below the vct error it
    // judges (0.48), or the bounds below would measure the reference.
    EXPECT_LT(noise->maeRel, 0.2);
    for (bool aniso : {true, false}) {
        const Image vct = renderOrDie(*scene, RenderMode::Vct, 0, aniso);
        const Result<ImageMetrics> whole = compareImages(vct, ref);
        const Result<ImageMetrics> indirect =
                compareImages(boxDownsample(subtract(vct, direct), kBlock), refIndirect);
        ASSERT_TRUE(whole.ok() && indirect.ok());
        std::printf(
                "[measured] Sponza vct %s vs reference (160x90, R=256, B=1): image energy %.4f mae_rel %.4f "
                "SSIM %.4f; indirect (4x4 blocks) energy %.4f mae_rel %.4f\n",
                aniso ? "aniso" : "iso", whole->energyRatio, whole->maeRel, whole->ssim,
                indirect->energyRatio, indirect->maeRel);
        // Measured (R = 256, 160×90, aa 4): aniso image energy 0.984, mae_rel 0.108, SSIM 0.704,
        // indirect energy 0.733, mae_rel 0.483; iso 0.990, 0.108, 0.721, indirect 0.821, 0.516.
        // In Sponza the isotropic levels do as well as the anisotropic ones: its walls are thick
        // (several voxels at R = 256), where the Cornell box's are one voxel. Bounds: the error
        // measures + 25% (mae_rel), − 0.07 (SSIM), energy within 25% of the measured.
        const double indirectMae = aniso ? 0.483 : 0.516, ssimMeasured = aniso ? 0.704 : 0.721;
        const double indirectEnergy = aniso ? 0.733 : 0.821;
        EXPECT_LT(indirect->maeRel, 1.25 * indirectMae);
        EXPECT_GT(whole->ssim, ssimMeasured - 0.07);
        EXPECT_LT(whole->maeRel, 1.25 * 0.108);
        EXPECT_NEAR(indirect->energyRatio, indirectEnergy, 0.25 * indirectEnergy);
        EXPECT_NEAR(whole->energyRatio, 1.0, 0.05);
        if (HasFailure())
            test::writeFailureImage(std::string("vct_sponza_") + (aniso ? "aniso" : "iso") + ".exr", vct);
    }
}

}  // namespace
}  // namespace vct
