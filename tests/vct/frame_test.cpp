// Frames that share one octree (render/vct.h VctState): what a frame sequence of a scene with
// static geometry does. A frame re-injects the light and re-filters only what it changed; its image
// must equal a render of the same instant from scratch.
#include <gtest/gtest.h>

#include <algorithm>

#include <fmt/format.h>

#include "support/test_scenes.h"
#include "vct/render/camera.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"
#include "vct/render/ray_scene.h"
#include "vct/render/renderer.h"
#include "vct/render/vct.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

constexpr int kSize = 32;

VctOptions options() {
    VctOptions o;
    o.voxelResolution = 64;
    o.bounces = 1;
    return o;
}

// One frame of `scene` with `state`'s octree.
Image frame(VctState& state, const Scene& scene) {
    const RayScene rays(scene);
    const LightSampler lights(rays);
    Result<CameraFrame> cam = makeCameraFrame(scene.camera, kSize, kSize);
    EXPECT_TRUE(cam.ok());
    const GBuffer g = renderGBuffer(rays, *cam, 1, 1);
    Result<Image> img = renderVctFrame(state, rays, lights, g);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(kSize, kSize);
}

Image fromScratch(const Scene& scene) {
    Result<VctState> state = buildVctState(scene, options());
    EXPECT_TRUE(state.ok());
    return frame(*state, scene);
}

// The bits of both images: the changed-only re-filter sums the same floats in the same order as a
// full filter (tests/octree/filter_test.cpp) and the injection is deterministic for a seed.
void expectSameImage(const Image& a, const Image& b) {
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    size_t differ = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) differ += a.pixels[i] != b.pixels[i];
    EXPECT_EQ(differ, 0u);
}

// renderFrames over `range`; each frame must equal renderImage of the scene at its instant (bit
// for bit: expectSameImage). Returns the frames (none when the sequence failed).
std::vector<Image> sequenceEqualToFramesAlone(const Scene& s, const RenderOptions& o,
                                              const FrameRange& range) {
    std::vector<Image> frames;
    const Status st = renderFrames(s, o, range, [&](int, const Image& image, const RenderStats&) -> Status {
        frames.push_back(image);
        return Ok{};
    });
    EXPECT_TRUE(st.ok()) << (st.ok() ? "" : st.error().message);
    if (!st.ok()) return {};
    for (int k = range.first; k <= range.last; ++k) {
        Scene at;
        sceneAtTime(s, double(k) / range.fps, at);
        Result<Image> alone = renderImage(at, o);
        EXPECT_TRUE(alone.ok()) << (alone.ok() ? "" : alone.error().message);
        if (!alone.ok()) continue;
        SCOPED_TRACE("frame " + std::to_string(k));
        expectSameImage(frames[size_t(k - range.first)], *alone);
    }
    return frames;
}

TEST(VctFrames, AFrameEqualsTheSameInstantFromScratchAndRefiltersOnlyWhatChanged) {
    Scene a = makeCornellBox();
    Result<VctState> state = buildVctState(a, options());
    ASSERT_TRUE(state.ok()) << state.error().message;
    const Image first = frame(*state, a);
    EXPECT_EQ(state->refilteredNodes, uint32_t(state->octree.nodes.size()));  // the first frame filters all

    // The same light again: nothing changed, nothing re-filtered, the same image.
    const Image again = frame(*state, a);
    EXPECT_EQ(state->refilteredNodes, 0u);
    expectSameImage(again, first);

    // The light moves: the frame re-filters the nodes whose light changed and equals a render of
    // the moved light from scratch.
    Scene b = a;
    ASSERT_FALSE(b.lights.empty());
    b.lights[0].position += vec3(0.15f, -0.1f, 0.1f);
    const Image moved = frame(*state, b);
    EXPECT_GT(state->refilteredNodes, 0u);
    expectSameImage(moved, fromScratch(b));
    // And back.
    expectSameImage(frame(*state, a), first);
}

// Two lights, one moves: only that one is traced again (the other's photons are kept, the moved
// one's are new photons), and the frame still equals the instant from scratch bit for bit (the
// photons of all lights are reduced in light order either way). Then nothing moves: no injection
// at all.
TEST(VctFrames, OnlyTheLightThatMovesIsInjectedAgain) {
    Scene a = makeCornellBox();
    ASSERT_EQ(a.lights.size(), 1u);
    Light second = a.lights[0];
    second.position += vec3(-0.15f, -0.2f, 0.1f);
    second.intensity *= 0.5f;
    a.lights.push_back(second);
    Result<VctState> state = buildVctState(a, options());
    ASSERT_TRUE(state.ok());
    frame(*state, a);
    ASSERT_EQ(state->injectionCache.photons.size(), 2u);
    ASSERT_FALSE(state->injectionCache.photons[0].empty());
    const std::vector<PhotonSplat> keptBefore = state->injectionCache.photons[0].splats;
    const std::vector<PhotonSplat> movedBefore = state->injectionCache.photons[1].splats;
    const auto samePhotons = [](const std::vector<PhotonSplat>& x, const std::vector<PhotonSplat>& y) {
        return x.size() == y.size() &&
               std::equal(x.begin(), x.end(), y.begin(), [](const PhotonSplat& p, const PhotonSplat& q) {
                   return p.cell == q.cell && p.flux == q.flux && p.toLight == q.toLight;
               });
    };

    Scene b = a;
    b.lights[1].position += vec3(0.1f, 0.0f, 0.05f);
    StageTimes times;
    const RayScene rays(b);
    const LightSampler lights(rays);
    Result<CameraFrame> cam = makeCameraFrame(b.camera, kSize, kSize);
    ASSERT_TRUE(cam.ok());
    const GBuffer g = renderGBuffer(rays, *cam, 1, 1);
    Result<Image> img = renderVctFrame(*state, rays, lights, g, &times);
    ASSERT_TRUE(img.ok());
    EXPECT_TRUE(samePhotons(state->injectionCache.photons[0].splats, keptBefore));    // light 0: kept
    EXPECT_FALSE(samePhotons(state->injectionCache.photons[1].splats, movedBefore));  // light 1: traced again
    EXPECT_TRUE(times.count("inject"));
    expectSameImage(*img, fromScratch(b));

    // Nothing moves: the octree's light is this frame's; no injection, no filter.
    StageTimes still;
    Result<Image> again = renderVctFrame(*state, rays, lights, g, &still);
    ASSERT_TRUE(again.ok());
    EXPECT_FALSE(still.count("inject"));
    EXPECT_EQ(state->refilteredNodes, 0u);
    expectSameImage(*again, *img);
}

// forgetLastLight (what `vct bench` does before each frame of a moving light): the next frame
// re-filters all its light, equal to the instant from scratch bit for bit.
TEST(VctFrames, AForgottenLightIsRefilteredWhole) {
    Scene a = makeCornellBox();
    Result<VctState> state = buildVctState(a, options());
    ASSERT_TRUE(state.ok());
    frame(*state, a);
    ASSERT_FALSE(state->lastLight.empty());
    Scene b = a;
    b.lights[0].position += vec3(0.1f, -0.05f, 0.05f);
    forgetLastLight(*state);
    EXPECT_TRUE(state->lastLight.empty());
    const Image moved = frame(*state, b);
    EXPECT_EQ(state->refilteredNodes, uint32_t(state->octree.nodes.size()));  // the full filter
    expectSameImage(moved, fromScratch(b));
}

// ConeSettings::photonSpacing reaches the injection: twice the spacing lands about a quarter of the
// photons (the light views' texels per side halve), and the indirect light stays about the same
// (the photons' flux grows as their count falls).
TEST(VctFrames, ThePhotonSpacingSetsTheLightViewsDensity) {
    const Scene s = makeCornellBox();
    size_t splats[2] = {};
    Image images[2];
    for (int k = 0; k < 2; ++k) {
        VctOptions o = options();
        o.cones.photonSpacing = k == 0 ? 0.5f : 1.0f;
        Result<VctState> state = buildVctState(s, o);
        ASSERT_TRUE(state.ok());
        images[k] = frame(*state, s);
        ASSERT_EQ(state->injectionCache.photons.size(), 1u);
        splats[k] = state->injectionCache.photons[0].size();
    }
    const double ratio = double(splats[1]) / double(splats[0]);
    // The point light's views are cut into texels of 8 × 8 photons at most, each traced at a density
    // rounded up to whole photons: the ratio is a quarter within that rounding.
    EXPECT_NEAR(ratio, 0.25, 0.05) << splats[0] << " photons landed at spacing 0.5, " << splats[1] << " at 1";
    double sum[2] = {};
    for (int k = 0; k < 2; ++k)
        for (const vec3& p : images[k].pixels) sum[k] += double(p.x + p.y + p.z);
    // The image (direct light included) within 2 %: the photons' count varies per cell, their mean not.
    EXPECT_NEAR(sum[1] / sum[0], 1.0, 0.02);
}

// renderFrames: a sequence's frame K equals frame K rendered alone from scratch (renderImage of
// the scene at K / fps), with a light and the camera animated, in vct mode (one shared octree)
// and in direct mode (each instant on its own).
TEST(VctFrames, ASequencesFrameEqualsThatFrameAlone) {
    Scene s = makeCornellBox();
    auto lightAnim = std::make_shared<Animation>();
    lightAnim->keys = {{.t = 0.0f}, {.t = 1.0f, .position = s.lights[0].position + vec3(0.2f, -0.15f, 0.0f)}};
    s.lights[0].animation = lightAnim;
    auto camAnim = std::make_shared<Animation>();
    camAnim->keys = {{.t = 0.0f}, {.t = 1.0f, .position = s.camera.position + vec3(0.1f, 0.05f, 0.1f)}};
    s.camera.animation = camAnim;
    for (RenderMode mode : {RenderMode::Vct, RenderMode::Direct}) {
        RenderOptions o;
        o.mode = mode;
        o.width = o.height = kSize;
        o.voxelResolution = 64;
        const std::vector<Image> frames =
                sequenceEqualToFramesAlone(s, o, FrameRange{.first = 1, .last = 3, .fps = 3.0});
        ASSERT_EQ(frames.size(), 3u);
        // The animation moves the image.
        size_t moved = 0;
        for (size_t i = 0; i < frames[0].pixels.size(); ++i)
            moved += frames[0].pixels[i] != frames[2].pixels[i];
        EXPECT_GT(moved, frames[0].pixels.size() / 2);
    }
}

// A light animation seen by a camera that holds still, then moves: while the camera and the
// geometry hold still the sequence keeps the last frame's G-buffer (no "gbuffer" stage) and, in
// the interactive setting, its gather plan (render/gather_plan.h: no "gather_plan" stage), and its
// frames still equal those instants alone, bit for bit; once the camera moves, each frame traces
// and plans its own.
struct StillCameraCase {
    int gatherScale = 1;
    RenderMode mode = RenderMode::Vct;
    bool glossy = false;  // a specular lobe on the white surfaces: the plan's glossy samples
    float aoStrength = 0.0f;
};

void expectStillCameraKeepsItsGBuffer(const StillCameraCase& c) {
    Scene s = makeCornellBox();
    if (c.glossy)
        for (Material& m : s.materials)
            if (m.name == "white") m.specular = vec3(0.3f), m.exponent = 60.0f;
    auto lightAnim = std::make_shared<Animation>();
    lightAnim->keys = {{.t = 0.0f}, {.t = 2.0f, .position = s.lights[0].position + vec3(0.2f, -0.15f, 0.0f)}};
    s.lights[0].animation = lightAnim;
    auto camAnim = std::make_shared<Animation>();  // still until t = 1, then moving
    camAnim->keys = {
            {.t = 0.0f}, {.t = 1.0f}, {.t = 2.0f, .position = s.camera.position + vec3(0.1f, 0.05f, 0.1f)}};
    s.camera.animation = camAnim;
    RenderOptions o;
    o.width = o.height = kSize;
    o.voxelResolution = 64;
    o.aa = 2;
    o.mode = c.mode;
    o.cones.gatherScale = c.gatherScale;
    o.cones.aoStrength = c.aoStrength;
    const FrameRange range{.first = 0, .last = 5, .fps = 3.0};  // t = 0 … 5/3 s
    std::vector<bool> traced, planned;
    const Status st = renderFrames(s, o, range, [&](int, const Image&, const RenderStats& stats) -> Status {
        traced.push_back(stats.stageMs.count("gbuffer") != 0);
        planned.push_back(stats.stageMs.count("gather_plan") != 0);
        return Ok{};
    });
    ASSERT_TRUE(st.ok()) << st.error().message;
    const std::vector<bool> first{true, false, false, false, true, true};  // or the camera moved
    EXPECT_EQ(traced, first);
    // At full resolution the plan is not kept: every frame plans.
    EXPECT_EQ(planned, c.gatherScale > 1 ? first : std::vector<bool>(6, true));
    const std::vector<Image> frames = sequenceEqualToFramesAlone(s, o, range);
    ASSERT_EQ(frames.size(), 6u);
    if (c.mode == RenderMode::Ao) return;  // occlusion does not see the light
    // The light moved while the camera held: frames 0 and 3 differ.
    size_t moved = 0;
    for (size_t i = 0; i < frames[0].pixels.size(); ++i) moved += frames[0].pixels[i] != frames[3].pixels[i];
    EXPECT_GT(moved, frames[0].pixels.size() / 2);
}

// With the gather at full resolution and in the interactive setting (the plan's upsampling taps
// and a pixel's shared light), with glossy samples and AO darkening the light, and in AO mode.
TEST(VctFrames, AStillCameraKeepsItsGBufferWhileTheLightMoves) {
    for (const StillCameraCase& c : {StillCameraCase{}, StillCameraCase{.gatherScale = 2},
                                     StillCameraCase{.gatherScale = 2, .glossy = true, .aoStrength = 0.5f},
                                     StillCameraCase{.gatherScale = 2, .mode = RenderMode::Ao}}) {
        SCOPED_TRACE(fmt::format("gather scale {}, mode {}, glossy {}, AO strength {}", c.gatherScale,
                                 c.mode == RenderMode::Ao ? "ao" : "vct", c.glossy, c.aoStrength));
        expectStillCameraKeepsItsGBuffer(c);
    }
}

// A moving object: the sequence updates the octree's dynamic part every frame (and keeps the
// static part), yet each frame equals that instant rendered alone — bit for bit, as the merged
// cells, the leaf bricks and the re-filtered samples are the same sums in the same order. Moving
// it back gives back the first image.
TEST(VctFrames, AMovingObjectsFramesEqualThoseInstantsAlone) {
    Scene s = makeCornellBox();
    test::addMovingCube(s, vec3(0.2f, 0.06f, 0.25f), 0.06f, vec3(0.15f, 0.1f, 0.1f), 1.0f, 0);
    RenderOptions o;
    o.width = o.height = kSize;
    o.voxelResolution = 64;
    const std::vector<Image> frames =
            sequenceEqualToFramesAlone(s, o, FrameRange{.first = 0, .last = 3, .fps = 3.0});
    ASSERT_EQ(frames.size(), 4u);
    size_t moved = 0;
    for (size_t i = 0; i < frames[0].pixels.size(); ++i) moved += frames[0].pixels[i] != frames[3].pixels[i];
    EXPECT_GT(moved, 20u);  // the cube covers some 5 % of the image and moves by twice its size

    // Through the state: away and back.
    Scene at0, at1;
    sceneAtTime(s, 0.0, at0);
    sceneAtTime(s, 1.0, at1);
    Result<VctState> state = buildVctState(at0, options());
    ASSERT_TRUE(state.ok()) << state.error().message;
    EXPECT_TRUE(state->dynamicGeometry);
    const Image first = frame(*state, at0);
    ASSERT_TRUE(updateVctState(*state, at1).ok());
    EXPECT_GT(state->lastUpdate.leavesRewritten, 0u);
    expectSameImage(frame(*state, at1), fromScratch(at1));
    ASSERT_TRUE(updateVctState(*state, at0).ok());
    expectSameImage(frame(*state, at0), first);
    EXPECT_EQ(state->rebuilds, 0u);
}

}  // namespace
}  // namespace vct
