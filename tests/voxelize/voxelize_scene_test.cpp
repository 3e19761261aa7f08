// The voxelizer on Crytek Sponza from ../shared/scenes (skipped, with a message, when absent):
// loaded once, in metres (scale 0.01) through a scene JSON, then voxelized at R = 512. Records the
// time of voxelize() alone and the fragment and cell counts as test properties (the XML report);
// checks their plausibility and that a second run is bit-identical.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "support/test_scenes.h"
#include "vct/scene/load.h"
#include "vct/voxelize/voxelize.h"

namespace vct {
namespace {

TEST(VoxelizeScenes, CrytekSponzaAt512) {
    const std::string obj = std::string(VCT_SHARED_SCENES_DIR) + "/crytek-sponza/sponza.obj";
    if (!std::filesystem::exists(obj)) GTEST_SKIP() << "shared scene absent: " << obj;
    test::TempDir dir;
    const std::string json = dir.file("sponza.json");
    test::writeText(json, R"({"meshes": [{"file": ")" + obj + R"(", "scale": 0.01}]})");
    const Result<Scene> scene = loadScene(json);
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    const Result<VoxelGrid> grid = makeVoxelGrid(scene.value(), 512);
    ASSERT_TRUE(grid.ok()) << grid.error().message;

    Voxelization first;
    double best = 1e30;
    for (int run = 0; run < 3; ++run) {
        const auto start = std::chrono::steady_clock::now();
        Voxelization v = voxelize(scene.value(), grid.value());
        const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        best = std::min(best, seconds);
        if (run == 0) {
            first = std::move(v);
        } else {
            ASSERT_EQ(v.cells.size(), first.cells.size());
            EXPECT_EQ(v.fragments, first.fragments);
            EXPECT_EQ(std::memcmp(v.cells.data(), first.cells.data(), v.cells.size() * sizeof(VoxelCell)), 0);
        }
    }
    RecordProperty("voxelize_seconds", std::to_string(best));
    RecordProperty("fragments", std::to_string(first.fragments));
    RecordProperty("cells", std::to_string(first.cells.size()));
    // About 37 m × 16 m × 23 m of walls, floors, columns and curtains at 7.5 cm: millions of cells.
    EXPECT_GT(first.cells.size(), 1000000u);
    EXPECT_LT(first.cells.size(), 20000000u);
    EXPECT_GE(first.fragments, first.cells.size());
}

}  // namespace
}  // namespace vct
