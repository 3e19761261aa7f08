// Numeric guards through the `vct` binary: small scenes, some built to produce NaN or infinity
// (zero-area triangles, a zero-length normal, a point light on a vertex, a spot whose cone edge
// grazes the surface, a 179° field of view), rendered in every mode. Each render succeeds and
// its EXR holds only finite, non-negative radiance — read back with vct's own readImage.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run.h"
#include "support/test_scenes.h"
#include "vct/image/image.h"

namespace vct {
namespace {

namespace fs = std::filesystem;
using test::runVct;
using test::shellQuote;
using test::TempDir;

const fs::path kData = fs::path(VCT_TEST_DATA_DIR);
const char* const kModes[] = {"vct", "direct", "reference", "ao", "voxels"};

// Counts the pixels that are not finite or are negative (radiance, AO and the voxel view's
// colours are all ≥ 0).
size_t badPixels(const Image& image, std::string& first) {
    size_t bad = 0;
    for (size_t i = 0; i < image.pixels.size(); ++i) {
        const vec3 p = image.pixels[i];
        if (isFinite(p) && p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f) continue;
        if (bad++ == 0)
            first = "pixel " + std::to_string(i) + " = (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                    ", " + std::to_string(p.z) + ")";
    }
    return bad;
}

TEST(NumericGuards, EveryModeWritesFiniteNonNegativePixels) {
    const std::vector<std::string> scenes = {
            "",  // the built-in Cornell box
            (kData / "malformed/obj/degenerate.obj").string(),
            (kData / "malformed/obj/zero_normal.obj").string(),
            (kData / "malformed/obj/tiny.obj").string(),
            (kData / "malformed/gltf/degenerate.gltf").string(),
            (kData / "reliability/nan_prone.json").string(),
    };
    TempDir dir;
    for (const std::string& scene : scenes) {
        for (const char* mode : kModes) {
            SCOPED_TRACE(scene + " --mode " + mode);
            const std::string out = dir.file("out.exr");
            const auto r = runVct("render " + (scene.empty() ? "" : shellQuote(scene)) +
                                  " --width 32 --height 24 --voxel-res 32 --spp 4 --bounces 2 --mode " +
                                  mode + " -o " + out);
            ASSERT_EQ(r.exitCode, 0) << r.err;
            Result<Image> image = readImage(out);
            ASSERT_TRUE(image.ok()) << image.error().message;
            EXPECT_EQ(image->width, 32);
            EXPECT_EQ(image->height, 24);
            std::string first;
            EXPECT_EQ(badPixels(*image, first), 0u) << first;
            fs::remove(out);
        }
    }
    // The same for an 8-bit PNG (exposure applied, clamped): readable and of the right size.
    const auto r = runVct("render " + shellQuote((kData / "reliability/nan_prone.json").string()) +
                          " --mode direct --exposure 20 -o " + dir.file("out.png"));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    Result<Image> png = readImage(dir.file("out.png"));
    ASSERT_TRUE(png.ok()) << png.error().message;
    std::string first;
    EXPECT_EQ(badPixels(*png, first), 0u) << first;
    EXPECT_EQ(png->width, 32);  // the scene's render block
}

// Only zero-area triangles: every mode but the voxel debug view renders the sky (vct and ao build
// no octree: nothing to voxelize, so no cones, AO 1); the voxel view has no voxels to show and
// says so (exit 2, a clear message, no file) rather than crash or lie.
TEST(NumericGuards, OnlyDegenerateTrianglesRenderOrFailClearly) {
    const std::string scene = shellQuote((kData / "malformed/obj/only_degenerate.obj").string());
    TempDir dir;
    for (const char* mode : kModes) {
        SCOPED_TRACE(mode);
        const std::string out = dir.file(std::string(mode) + ".exr");
        const auto r = runVct("render " + scene + " --width 32 --height 24 --voxel-res 32 --spp 4 --mode " +
                              mode + " -o " + out);
        if (std::string(mode) == "voxels") {
            EXPECT_EQ(r.exitCode, 2) << r.err;
            EXPECT_NE(r.err.find("no surface inside the voxel region"), std::string::npos) << r.err;
            EXPECT_FALSE(fs::exists(out));
            continue;
        }
        ASSERT_EQ(r.exitCode, 0) << r.err;
        Result<Image> image = readImage(out);
        ASSERT_TRUE(image.ok());
        std::string first;
        EXPECT_EQ(badPixels(*image, first), 0u) << first;
        // Nothing but sky: every pixel sees the constant 0.3 W/(m²·sr) of a bare model's sky
        // (tolerance: float rounding of the environment lookup); AO: open, 1.
        const float expected = std::string(mode) == "ao" ? 1.0f : 0.3f;
        for (const vec3& p : image->pixels) EXPECT_NEAR(p.y, expected, 1e-5f);
    }
}

}  // namespace
}  // namespace vct
