// Temporal stability (issue: dynamic scenes, item 4): an object moving by a tenth of a voxel per
// frame must not make the indirect light jump. The remedy is in the voxelization: a cell's
// opacity is the triangle area inside it (coverage, voxelize.h), not 0 or 1, so a sub-voxel move
// changes the cells' values by a sub-voxel amount; no frame history is used, so a frame still
// equals that instant rendered alone (frame_test.cpp).
//
// What is compared: the indirect light (vct − direct) at the pixels that never see the object, frame
// to frame. Set VCT_FLICKER_CSV=FILE to write the curve (bench/flicker-curve.py draws it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <optional>

#include "support/test_scenes.h"
#include "vct/render/camera.h"
#include "vct/render/direct.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"
#include "vct/render/ray_scene.h"
#include "vct/render/renderer.h"
#include "vct/render/vct.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

constexpr int kSize = 48;
constexpr int kFrames = 31;
constexpr int kResolution = 64;

TEST(VctFlicker, ASubVoxelMoveChangesTheIndirectLightSmoothly) {
    Scene s = makeCornellBox();
    s.materials.push_back(Material{.name = "cube", .albedo = vec3(0.9f, 0.6f, 0.1f)});
    const auto material = uint32_t(s.materials.size() - 1);
    // A cube of 0.1 m floating 0.1 m above the floor (touching nothing); the voxel is 0.57 m / 64 ≈ 9 mm: 0.9
    // mm per frame is a tenth of a voxel, 3 voxels over the sequence.
    Result<VoxelGrid> grid = makeVoxelGrid(s, kResolution);
    ASSERT_TRUE(grid.ok());
    const float step = 0.1f * grid->cellSize();
    const uint32_t firstCube =
            test::addMovingCube(s, vec3(0.30f, 0.15f, 0.20f), 0.05f, vec3(step * float(kFrames - 1), 0, 0),
                                float(kFrames - 1), material);

    VctOptions options;
    options.voxelResolution = kResolution;
    std::vector<std::vector<vec3>> indirect;
    std::vector<uint8_t> seesCube(size_t(kSize) * kSize, 0);
    std::optional<VctState> state;
    for (int k = 0; k < kFrames; ++k) {
        Scene now;
        sceneAtTime(s, double(k), now);
        const RayScene rays(now);
        const LightSampler lights(rays);
        Result<CameraFrame> cam = makeCameraFrame(now.camera, kSize, kSize);
        ASSERT_TRUE(cam.ok());
        const GBuffer g = renderGBuffer(rays, *cam, 1, 1);
        if (!state) {
            Result<VctState> built = buildVctState(now, options);
            ASSERT_TRUE(built.ok()) << built.error().message;
            state = std::move(built).value();
        } else {
            ASSERT_TRUE(updateVctState(*state, now).ok());
        }
        Result<Image> full = renderVctFrame(*state, rays, lights, g);
        ASSERT_TRUE(full.ok());
        const Image direct = shadeDirect(rays, lights, g, options.lightSamples, options.seed);
        std::vector<vec3> ind(full->pixels.size());
        for (size_t i = 0; i < ind.size(); ++i) {
            ind[i] = full->pixels[i] - direct.pixels[i];
            const GSample& gs = g.samples[i];
            if (gs.hit && gs.surface.mesh >= firstCube) seesCube[i] = 1;
        }
        indirect.push_back(std::move(ind));
    }
    EXPECT_EQ(state->rebuilds, 0u);

    // Per frame step: the mean absolute change of the indirect luminance over the pixels that
    // never see the cube, relative to their mean indirect luminance.
    size_t count = 0;
    for (const uint8_t sees : seesCube) count += !sees;
    double meanIndirect = 0.0;
    for (const auto& frame : indirect)
        for (size_t i = 0; i < frame.size(); ++i)
            if (!seesCube[i]) meanIndirect += luminance(frame[i]);
    meanIndirect /= double(count) * double(kFrames);
    ASSERT_GT(meanIndirect, 0.0);
    std::vector<double> change;
    for (int k = 0; k + 1 < kFrames; ++k) {
        double sum = 0.0;
        for (size_t i = 0; i < seesCube.size(); ++i)
            if (!seesCube[i])
                sum += std::abs(double(luminance(indirect[size_t(k) + 1][i] - indirect[size_t(k)][i])));
        change.push_back(sum / double(count) / meanIndirect);
    }
    // The whole move, first to last frame, at the same pixels.
    double total = 0.0;
    for (size_t i = 0; i < seesCube.size(); ++i)
        if (!seesCube[i]) total += std::abs(double(luminance(indirect.back()[i] - indirect.front()[i])));
    total = total / double(count) / meanIndirect;
    std::vector<double> sorted = change;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2], largest = sorted.back();
    if (const char* csv = std::getenv("VCT_FLICKER_CSV")) {
        std::ofstream out(csv);
        out << "step,relative_change\n";
        for (size_t k = 0; k < change.size(); ++k) out << k << "," << change[k] << "\n";
    }
    // The largest step is where a face of the cube crosses a cell face (its cells' shared
    // centroids jump: a cell holds one centroid for all its surfaces, docs/vct.md, "Temporal
    // stability"); today about 0.2 % of the light, a sixth of the whole 3-voxel move's change.
    // Bounds: 0.5 % of the indirect light, and a quarter of the whole move's change (a step is
    // the motion's, not a jump).
    EXPECT_LE(largest, 0.005) << "median step " << median;
    EXPECT_LE(largest, 0.25 * total) << "median step " << median;
    EXPECT_GT(total, 0.0);  // the cube's move does change the light (the test is not vacuous)
}

}  // namespace
}  // namespace vct
