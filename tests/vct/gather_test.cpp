// The per-pixel gathers of --mode vct / --mode ao (render/vct.h): ambient occlusion, the glossy
// cone, the diffuse cone set, and the whole pipeline against the reference path tracer (Cornell
// box) and on a sealed room (light leaking).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "support/test_scenes.h"
#include "vct/image/image.h"
#include "vct/image/metrics.h"
#include "vct/render/camera.h"
#include "vct/render/ray_scene.h"
#include "vct/render/renderer.h"
#include "vct/render/vct.h"
#include "vct/scene/load.h"
#include "vct/voxelize/voxelize.h"

namespace vct {
namespace {

using test::addQuad;
using test::meanPixel;

struct Render {
    RenderMode mode = RenderMode::Vct;
    int width = 32, height = 32;
    int spp = 0;
    int bounces = 1;
    int resolution = 64;
    bool anisotropic = true;
    uint64_t seed = 1;
};

Image render(const Scene& scene, const Render& r) {
    RenderOptions o;
    o.mode = r.mode;
    o.width = r.width;
    o.height = r.height;
    o.spp = r.spp;
    o.bounces = r.bounces;
    o.voxelResolution = r.resolution;
    o.cones.anisotropic = r.anisotropic;
    o.seed = r.seed;
    Result<Image> img = renderImage(scene, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(r.width, r.height);
}

// Six quads of an axis-aligned box.
void addBox(Scene& s, vec3 lo, vec3 hi, uint32_t material) {
    const vec3 c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                       {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
    const int faces[6][4] = {{0, 1, 2, 3}, {5, 4, 7, 6}, {4, 0, 3, 7},
                             {1, 5, 6, 2}, {4, 5, 1, 0}, {3, 2, 6, 7}};
    for (const auto& f : faces) addQuad(s, c[f[0]], c[f[1]], c[f[2]], c[f[3]], material);
}

// ---------------------------------------------------------------------------------------------
// (a) Ambient occlusion.

TEST(VctAo, OpenPlaneIsUnoccluded) {
    // makeLitPlane: ±50 m, the 1° camera sees the centre; nothing but the plane itself is there,
    // so AO must be 1 up to the cones' self-occlusion (their footprint reaching the plane's voxels):
    // 1.000 today at R = 32 and 64, aniso and iso. Bound: 0.95, the issue's.
    const Scene s = test::makeLitPlane(0.5f);
    for (bool aniso : {true, false}) {
        for (int r : {32, 64}) {
            const Image ao = render(
                    s,
                    {.mode = RenderMode::Ao, .width = 8, .height = 8, .resolution = r, .anisotropic = aniso});
            const float m = meanPixel(ao).x;
            EXPECT_GE(m, 0.95f) << (aniso ? "aniso" : "iso") << " R " << r;
            if (HasFailure()) test::writeFailureImage("vct_ao_open_plane.exr", ao);
        }
    }
}

TEST(VctAo, DecreasesTowardsACrease) {
    // Floor y = 0 (x, z ∈ [−1, 1]) and a wall x = 1 (y ∈ [0, 2]); the camera looks straight down
    // from 3 m. Pixels of the middle row see the floor at x from −0.9 to the crease at x = 1.
    Scene s;
    s.materials.push_back(Material{.name = "white", .albedo = vec3(0.5f)});
    addQuad(s, vec3(-1, 0, -1), vec3(-1, 0, 1), vec3(1, 0, 1), vec3(1, 0, -1), 0);
    addQuad(s, vec3(1, 0, -1), vec3(1, 0, 1), vec3(1, 2, 1), vec3(1, 2, -1), 0);
    s.camera = Camera{
            .position = vec3(0.1f, 3, 0), .target = vec3(0.1f, 0, 0), .up = vec3(0, 0, -1), .fovYDeg = 11.5f};
    s.hasCamera = true;
    constexpr int kW = 64, kH = 16;
    const Image ao = render(s, {.mode = RenderMode::Ao, .width = kW, .height = kH, .resolution = 64});
    Result<CameraFrame> cam = makeCameraFrame(s.camera, kW, kH);
    ASSERT_TRUE(cam.ok());
    const RayScene rays(s);
    const int row = kH / 2;
    std::vector<std::pair<float, float>> xs;  // (floor x, AO) along the row, x increasing
    for (int x = 0; x < kW; ++x) {
        const Ray ray = cam->ray(float(x) + 0.5f, float(row) + 0.5f);
        const Hit hit = rays.intersect(ray);
        if (!hit.valid() || hit.mesh != 0) continue;  // the wall, seen beyond the crease
        // The mean over the middle half of the column: the pixels of a column see the floor at
        // one x, and the cones' start jitter (cone_trace.cpp) gives each its own noise.
        float sum = 0.0f;
        for (int y = kH / 4; y < 3 * kH / 4; ++y) sum += ao.at(x, y).x;
        xs.push_back({ray.origin.x + hit.t * ray.dir.x, sum / float(kH / 2)});
    }
    ASSERT_GT(xs.size(), 40u);
    const float h = 2.0f * (1.0f + 2.0f * kVoxelRegionMargin) / 64.0f;  // cell size (m)
    std::string trace = "AO towards the crease (x:AO): ";
    for (const auto& [x, a] : xs) trace += fmt::format("{:.2f}:{:.3f} ", x, a);
    // Open part: a point far (> 0.8 m, a quarter of the region) from the wall is nearly open.
    const float far = xs.front().second;
    EXPECT_GE(far, 0.9f) << trace;
    // Monotone within the voxel discretization: as x grows AO may rise by at most 0.01 between
    // neighbouring columns (the cones' samples cross cell borders, and the jitter's noise over 8
    // pixels is about 0.002).
    for (size_t i = 1; i < xs.size(); ++i)
        EXPECT_LE(xs[i].second, xs[i - 1].second + 0.01f) << "x " << xs[i].first << "; " << trace;
    // Near the crease (the last floor pixel, within 2 cells of the wall) clearly below the open
    // part: by more than 0.1.
    ASSERT_GT(xs.back().first, 1.0f - 2.0f * h);
    EXPECT_LT(xs.back().second, far - 0.1f) << trace;
    if (HasFailure()) test::writeFailureImage("vct_ao_crease.exr", ao);
}

// ---------------------------------------------------------------------------------------------
// (b) Glossy reflections.

// A floor (specular 0.9, albedo 0) at y = 0 and a red diffuse box floating 0.3 m above it, lit by
// a sun from behind the camera; the camera looks down at the floor in front of the box, where the
// box's front face is mirrored. The sun's own mirror direction points away from the camera.
Scene glossyScene(float exponent, float cameraHeight = 1.0f) {
    Scene s;
    s.materials.push_back(
            Material{.name = "floor", .albedo = vec3(0.0f), .specular = vec3(0.9f), .exponent = exponent});
    s.materials.push_back(Material{.name = "red", .albedo = vec3(0.8f, 0.05f, 0.05f)});
    addQuad(s, vec3(-2, 0, -2), vec3(-2, 0, 2), vec3(2, 0, 2), vec3(2, 0, -2), 0);
    addBox(s, vec3(-0.3f, 0.3f, -0.3f), vec3(0.3f, 0.9f, 0.3f), 1);
    s.lights.push_back(Light{.type = LightType::Directional,
                             .direction = glm::normalize(vec3(0.2f, -1.0f, -1.0f)),
                             .irradiance = vec3(5.0f)});
    s.hasLights = true;
    s.camera = Camera{.position = vec3(0, cameraHeight, 3.0f),
                      .target = vec3(0, 0.1f, 0),
                      .up = vec3(0, 1, 0),
                      .fovYDeg = 40};
    s.hasCamera = true;
    return s;
}

// Which pixels' primary rays (pixel centres) hit the floor (mesh 0).
std::vector<bool> floorMask(const Scene& s, int w, int h) {
    std::vector<bool> mask(size_t(w) * size_t(h), false);
    Result<CameraFrame> cam = makeCameraFrame(s.camera, w, h);
    if (!cam.ok()) return mask;
    const RayScene rays(s);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Hit hit = rays.intersect(cam->ray(float(x) + 0.5f, float(y) + 0.5f));
            mask[size_t(y) * size_t(w) + size_t(x)] = hit.valid() && hit.mesh == 0;
        }
    return mask;
}

struct Region {
    std::vector<bool> in, ring;  // the reflection; floor pixels within 4 px of it
};

// The reflection: floor pixels where `ref` is above 25% of its brightest floor pixel (red channel).
Region reflectionRegion(const Image& ref, const std::vector<bool>& floor) {
    Region r;
    r.in.assign(floor.size(), false);
    r.ring.assign(floor.size(), false);
    float peak = 0.0f;
    for (size_t i = 0; i < floor.size(); ++i)
        if (floor[i]) peak = std::max(peak, ref.pixels[i].x);
    for (size_t i = 0; i < floor.size(); ++i) r.in[i] = floor[i] && ref.pixels[i].x > 0.25f * peak;
    for (int y = 0; y < ref.height; ++y)
        for (int x = 0; x < ref.width; ++x) {
            const size_t i = size_t(y) * size_t(ref.width) + size_t(x);
            if (!floor[i] || r.in[i]) continue;
            for (int dy = -4; dy <= 4 && !r.ring[i]; ++dy)
                for (int dx = -4; dx <= 4; ++dx) {
                    const int u = x + dx, v = y + dy;
                    if (u < 0 || v < 0 || u >= ref.width || v >= ref.height) continue;
                    if (r.in[size_t(v) * size_t(ref.width) + size_t(u)]) {
                        r.ring[i] = true;
                        break;
                    }
                }
        }
    return r;
}

vec3 maskMean(const Image& img, const std::vector<bool>& mask) {
    glm::dvec3 sum(0.0);
    size_t n = 0;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) sum += glm::dvec3(img.pixels[i]), ++n;
    return n ? vec3(sum / double(n)) : vec3(0.0f);
}

// Michelson contrast of the luminance between the reflection and the floor around it.
float contrast(const Image& img, const Region& r) {
    const float a = luminance(maskMean(img, r.in)), b = luminance(maskMean(img, r.ring));
    return (a - b) / std::max(a + b, 1e-9f);
}

TEST(VctGlossy, MirrorFloorReflectsTheRedBoxAndARoughFloorBlursIt) {
    constexpr int kW = 48, kH = 48;
    const Scene mirror = glossyScene(2000.0f), rough = glossyScene(10.0f);
    const std::vector<bool> floor = floorMask(mirror, kW, kH);
    const Render vctR{.width = kW, .height = kH, .bounces = 1, .resolution = 64};
    const Render refR{.mode = RenderMode::Reference, .width = kW, .height = kH, .spp = 64, .bounces = 1};
    const Image refMirror = render(mirror, refR), vctMirror = render(mirror, vctR);
    const Image refRough = render(rough, refR), vctRough = render(rough, vctR);
    const Region region = reflectionRegion(refMirror, floor);
    const size_t inCount = size_t(std::count(region.in.begin(), region.in.end(), true));
    ASSERT_GT(inCount, 20u) << "the reference shows no reflection";
    ASSERT_GT(std::count(region.ring.begin(), region.ring.end(), true), 20);

    const vec3 ref = maskMean(refMirror, region.in), got = maskMean(vctMirror, region.in);
    const float ratio = luminance(got) / luminance(ref);
    const float cRefMirror = contrast(refMirror, region), cVctMirror = contrast(vctMirror, region);
    const float cRefRough = contrast(refRough, region), cVctRough = contrast(vctRough, region);
    // Red dominant in both: the box is red (0.8 vs 0.05), the floor is black (albedo 0); today
    // reference (0.334, 0.021, 0.021), vct (0.218, 0.014, 0.014).
    EXPECT_GT(ref.x, 4.0f * std::max(ref.y, ref.z));
    EXPECT_GT(got.x, 4.0f * std::max(got.y, got.z));
    // The reflection's luminance, vct / reference (the truth is 1): 0.652 today (R = 64), as the
    // narrow cone crosses the box's one-cell walls, whose leaf samples hold half their opacity
    // (box filter), and keeps part of the transmittance. Floor 0.60, under today's value, so that
    // a loss fails; ceiling 1.10, the truth and the reference's noise (178 pixels × 64 paths, under
    // 2 %) with a margin: a reflection brighter than the truth is no improvement.
    EXPECT_GE(ratio, 0.60f) << "vct/reference luminance of the reflection (" << inCount << " px)";
    EXPECT_LE(ratio, 1.10f) << "vct/reference luminance of the reflection (" << inCount << " px)";
    // Blur: the rough lobe spreads the box over its neighbours, in the reference and in vct (the
    // glossy cone's lateral taps near the floor, cone_trace.h, blur vct's as the lobe does).
    EXPECT_LT(cRefRough, cRefMirror);
    EXPECT_LT(cVctRough, cVctMirror);
    EXPECT_LT(cVctRough, 0.7f * cVctMirror);
    // The mirror's contrast (the reflection against the floor around it): reference 0.966, vct
    // 0.780 today. The target is vct within 10 % of the reference (≥ 0.87 here); until then a
    // floor under today's value, 0.72, so that a blurrier mirror fails. (Above the reference is
    // not reachable: a Michelson contrast is at most 1.)
    EXPECT_GE(cVctMirror, 0.72f) << "mirror contrast; reference " << cRefMirror;
    // The rough floor's contrast meets that target today (vct 0.415, reference 0.396): within 10 %
    // of the reference, on both sides (too sharp or too blurred).
    EXPECT_NEAR(cVctRough / cRefRough, 1.0f, 0.10f)
            << "rough contrast " << cVctRough << ", reference " << cRefRough;
    if (HasFailure()) {
        test::writeFailureImage("vct_glossy_mirror_reference.exr", refMirror);
        test::writeFailureImage("vct_glossy_mirror_vct.exr", vctMirror);
        test::writeFailureImage("vct_glossy_rough_reference.exr", refRough);
        test::writeFailureImage("vct_glossy_rough_vct.exr", vctRough);
    }
}

TEST(VctGlossy, GlossyReflectionFollowsTheViewAngle) {
    // The material's lobe reflects ks·L·cos θ·(n+2)/(n+1) of a radiance L seen in the mirror
    // direction (θ the angle of view to the normal): at a low camera the reflection is darker. The
    // vct/reference ratio of the reflection must not depend on the view: with the camera at 0.6 m
    // (mean cos θ over the reflection 0.404) and 2 m (0.676).
    constexpr int kW = 48, kH = 48;
    float ratios[2];
    int i = 0;
    for (float height : {0.6f, 2.0f}) {
        const Scene s = glossyScene(2000.0f, height);
        const Image ref = render(s, {.mode = RenderMode::Reference, .width = kW, .height = kH, .spp = 64});
        const Image got = render(s, {.width = kW, .height = kH, .resolution = 64});
        const Region region = reflectionRegion(ref, floorMask(s, kW, kH));
        ASSERT_GT(std::count(region.in.begin(), region.in.end(), true), 50);
        ratios[i++] = luminance(maskMean(got, region.in)) / luminance(maskMean(ref, region.in));
    }
    // vct / reference 0.635 (camera 0.6 m) and 0.674 (2 m) today, for the one-cell walls of the box
    // (above). The truth is 1: floors 0.58, under today's values, so that a loss fails; ceilings
    // 1.10, the truth and the reference's noise with a margin.
    for (int k = 0; k < 2; ++k) {
        EXPECT_GE(ratios[k], 0.58f) << "camera " << (k ? "2 m" : "0.6 m");
        EXPECT_LE(ratios[k], 1.10f) << "camera " << (k ? "2 m" : "0.6 m");
    }
    // The same fraction at both view angles, as the glossy term carries the cosine (20 %: the two
    // regions differ in size and voxels).
    EXPECT_NEAR(ratios[0] / ratios[1], 1.0f, 0.2f);
}

// ---------------------------------------------------------------------------------------------
// (c) The cone set.

TEST(VctCones, DiffuseConeSetIsCosineWeightedAndNormalized) {
    for (int n = 1; n <= 16; ++n) {
        const ConeSet s = coneSet(n);
        ASSERT_EQ(s.dirs.size(), size_t(n));
        ASSERT_EQ(s.weights.size(), size_t(n));
        double sum = 0.0;
        for (int k = 0; k < n; ++k) {
            sum += double(s.weights[size_t(k)]);
            EXPECT_NEAR(glm::length(s.dirs[size_t(k)]), 1.0f, 1e-6f) << n << " cones, #" << k;
            EXPECT_GT(s.dirs[size_t(k)].z, 0.0f) << n << " cones, #" << k;
            // Equal solid angles: each weight ∝ cos θ of its cone (the first is the normal's, except
            // for two cones, which are a symmetric pair at 30°).
            EXPECT_NEAR(s.weights[size_t(k)] / s.weights[0], s.dirs[size_t(k)].z / s.dirs[0].z, 1e-6f)
                    << n << " cones, #" << k;
        }
        // Float sum of ≤ 16 weights: 1e-6.
        EXPECT_NEAR(sum, 1.0, 1e-6) << n << " cones";
        // The ring is balanced: the weighted mean direction is the normal (no tangential bias), for
        // every count (two cones are an opposite pair). Float sums: 1e-6.
        vec3 mean(0.0f);
        for (int k = 0; k < n; ++k) mean += s.weights[size_t(k)] * s.dirs[size_t(k)];
        EXPECT_LT(glm::length(vec2(mean.x, mean.y)), 1e-6f) << n << " cones";
    }
}

TEST(VctCones, GlossyConeNarrowsWithTheExponent) {
    float previous = glossyConeTanHalf(0.0f);
    EXPECT_NEAR(previous, std::tan(glm::radians(40.0f)), 1e-6f);  // clamped: √(2/2) = tan 45°
    for (float e : {1.0f, 2.0f, 5.0f, 10.0f, 30.0f, 100.0f, 300.0f, 1000.0f, 3000.0f, 10000.0f, 30000.0f}) {
        const float t = glossyConeTanHalf(e);
        EXPECT_LE(t, previous) << "exponent " << e;
        // Strictly inside the clamp range it is √(2/(n+2)).
        if (t > std::tan(glm::radians(0.5f)) && t < std::tan(glm::radians(40.0f))) {
            EXPECT_NEAR(t, std::sqrt(2.0f / (e + 2.0f)), 1e-6f) << "exponent " << e;
        }
        previous = t;
    }
    EXPECT_LT(glossyConeTanHalf(100.0f), glossyConeTanHalf(10.0f));
    EXPECT_NEAR(glossyConeTanHalf(1e6f), std::tan(glm::radians(0.5f)), 1e-7f);
}

// ---------------------------------------------------------------------------------------------
// (d) Cornell box against the reference.

TEST(VctCornell, EnergyOfImageAndIndirectLightAgainstTheReference) {
    const Scene s = makeCornellBox();
    constexpr int kSize = 64;
    const Render base{.width = kSize, .height = kSize};
    Render ref = base;
    ref.mode = RenderMode::Reference;
    ref.spp = 256;
    const Image b = render(s, ref);
    ref.seed = 2;
    const Image b2 = render(s, ref);
    ref.bounces = 0;
    ref.seed = 3;
    const Image db = render(s, ref);
    Render direct = base;
    direct.mode = RenderMode::Direct;
    const Image da = render(s, direct);
    const Image indirectB = subtract(b, db);
    // The reference's own noise: two seeds. Today energy +0.0011, indirect +0.0037 (256 paths per
    // pixel), far below the vct errors and the margins of the bounds below.
    const double noise = compareImages(b2, b)->energyRatio - 1.0;
    const double noiseIndirect = compareImages(subtract(b2, db), indirectB)->energyRatio - 1.0;
    EXPECT_LT(std::abs(noise), 0.01);
    EXPECT_LT(std::abs(noiseIndirect), 0.03);
    for (bool aniso : {true, false}) {
        SCOPED_TRACE(aniso ? "aniso" : "iso");
        Render v = base;
        v.anisotropic = aniso;
        const Image a = render(s, v);
        const Result<ImageMetrics> m = compareImages(a, b);
        const Image indirectA = subtract(a, da);
        const Result<ImageMetrics> ind = compareImages(indirectA, indirectB);
        const Result<ImageMetrics> blocks =
                compareImages(boxDownsample(indirectA, 4), boxDownsample(indirectB, 4));
        ASSERT_TRUE(m.ok() && ind.ok() && blocks.ok());
        // Today (64×64, R = 64): aniso image energy 0.980, indirect energy 0.936, indirect mae_rel
        // 0.424 per pixel and 0.353 on 4×4 blocks; iso 0.818, 0.385, 0.638, 0.621 (the isotropic
        // inner levels are nearly transparent to the box's one-voxel walls). The quality issue's
        // targets: image energy 0.97–1.03, indirect energy 0.90–1.10, indirect mae_rel ≤ 0.25 per
        // pixel and ≤ 0.20 on blocks. Where a target is met (aniso energies) it is the bound; else
        // a floor under today's energy (a loss fails) and a ceiling over today's error (+ ~10 %, for
        // the reference's noise and rounding; a growing error fails), with the energy's ceiling at
        // the truth plus noise (more light than the truth is no improvement).
        const double wholeFloor = aniso ? 0.97 : 0.78, indirectFloor = aniso ? 0.90 : 0.34;
        const double pixelCeiling = aniso ? 0.47 : 0.70, blockCeiling = aniso ? 0.39 : 0.68;
        EXPECT_GE(m->energyRatio, wholeFloor) << "image energy";
        EXPECT_LE(m->energyRatio, 1.03) << "image energy";
        EXPECT_GE(ind->energyRatio, indirectFloor) << "indirect energy";
        EXPECT_LE(ind->energyRatio, 1.10) << "indirect energy";
        EXPECT_LE(ind->maeRel, pixelCeiling) << "indirect mae_rel per pixel";
        EXPECT_LE(blocks->maeRel, blockCeiling) << "indirect mae_rel on 4x4 blocks";
        if (HasFailure())
            test::writeFailureImage(std::string("vct_cornell_") + (aniso ? "aniso" : "iso") + ".exr", a);
    }
}

TEST(VctCornell, TwoBouncesAgainstTheReferencesTwoBounces) {
    // --bounces 2 against the path tracer's --bounces 2: the second bounce is the voxel-space
    // gather (render/vct.cpp voxelBounce) re-filtered, then the per-pixel cones.
    const Scene s = makeCornellBox();
    constexpr int kSize = 64;
    Render ref{.mode = RenderMode::Reference, .width = kSize, .height = kSize, .spp = 256, .bounces = 2};
    const Image b2 = render(s, ref);
    ref.bounces = 1;
    const Image b1 = render(s, ref);
    const Image v2 = render(s, {.width = kSize, .height = kSize, .bounces = 2});
    const Image v1 = render(s, {.width = kSize, .height = kSize, .bounces = 1});
    const Result<ImageMetrics> m = compareImages(v2, b2);
    ASSERT_TRUE(m.ok());
    // What the second bounce adds, in each renderer.
    const double refAdded = meanPixel(b2).y - meanPixel(b1).y, vctAdded = meanPixel(v2).y - meanPixel(v1).y;
    // Today (64×64, R = 64, aniso): image energy 0.971, mae_rel 0.144; the second bounce adds 0.0850
    // (mean green channel), the reference's 0.0930 (ratio 0.914). Targets: image energy 0.97–1.03, a
    // bounce's light 0.90–1.10 of the truth's. The image energy only just meets its target: floor
    // 0.95, so that rounding and the reference's noise (0.1 %) do not fail it and a loss does;
    // ceiling 1.03. The error: today's + ~10 %. The second bounce: floor 0.85 under today's, and
    // at most 1.10 (more than the reference's second bounce is light from nowhere).
    const double added = vctAdded / refAdded;
    EXPECT_GE(m->energyRatio, 0.95) << "image energy";
    EXPECT_LE(m->energyRatio, 1.03) << "image energy";
    EXPECT_LE(m->maeRel, 0.16) << "image mae_rel";
    EXPECT_GE(added, 0.85) << "the second bounce adds " << vctAdded << ", the reference's " << refAdded;
    EXPECT_LE(added, 1.10) << "the second bounce adds " << vctAdded << ", the reference's " << refAdded;
    if (HasFailure()) test::writeFailureImage("vct_cornell_b2.exr", v2);
}

// ---------------------------------------------------------------------------------------------
// (e) Light leaking into a sealed room.

constexpr float kRoomRho = 0.8f;
constexpr float kSunE = 10.0f;
const vec3 kRoomSun = glm::normalize(vec3(0.3f, -1.0f, 0.2f));

// A sealed room: an outer box and an inner box (walls `thick` cells thick, the roof `roofThick`),
// in the voxel region [−1, 1]³ (h = 1/32 m at R = 64), outer faces at voxel 4.5 and 59.5; the
// camera at the centre looks up at a top corner.
Scene sealedRoom(float thick, float roofThick) {
    constexpr float h = 2.0f / 64.0f;
    constexpr float outer = 27.5f * h;
    Scene s;
    s.materials.push_back(Material{.name = "wall", .albedo = vec3(kRoomRho)});
    addBox(s, vec3(-outer), vec3(outer), 0);
    const float in = outer - thick * h;
    addBox(s, vec3(-in), vec3(in, outer - roofThick * h, in), 0);
    s.render.voxelRegion = Bounds{vec3(-1.0f), vec3(1.0f)};
    s.lights.push_back(
            Light{.type = LightType::Directional, .direction = kRoomSun, .irradiance = vec3(kSunE)});
    s.hasLights = true;
    s.camera = Camera{
            .position = vec3(0.0f), .target = vec3(0.5f, 0.8f, -0.4f), .up = vec3(0, 1, 0), .fovYDeg = 90};
    s.hasCamera = true;
    return s;
}

TEST(VctLeaking, SealedRoomStaysDark) {
    // The roof facing the sun: L_out = ρ·E·cos θ/π outside; inside the exact answer is 0.
    const float outside = kRoomRho * kSunE * -kRoomSun.y / kPi;
    // Today's mean leak, relative to the outside: thick walls aniso 0.0133, iso 0.0056; thin roof
    // aniso 0.0146, iso 0.0071. The wide cones' coarse samples average the lit outer faces with the
    // dark inner ones, where the normals of opposite walls cancel and the lit-side test fades out.
    // The quality issue's target: ≤ 0.005 of the outside for walls ≥ 4 cells thick, ≤ 0.01 for 2
    // cells. Bounds: today's + 10 % (the photons' and cones' jitter moves it by under 0.5 %), so that
    // more leak fails and less never does.
    struct Case {
        const char* name;
        float thick, roof;
        float boundAniso, boundIso;
    };
    for (const Case& c : {Case{"thick (3 cells)", 3.0f, 3.0f, 0.0147f, 0.0062f},
                          Case{"thin roof (1 cell)", 3.0f, 1.0f, 0.0161f, 0.0078f}}) {
        const Scene s = sealedRoom(c.thick, c.roof);
        // The reference confirms the room is sealed: no path from the camera reaches the sun.
        const Image ref = render(s, {.mode = RenderMode::Reference, .width = 16, .height = 16, .spp = 4});
        EXPECT_EQ(maxComponent(meanPixel(ref)), 0.0f) << c.name;
        for (bool aniso : {true, false}) {
            const Image img = render(s, {.width = 32, .height = 32, .bounces = 1, .anisotropic = aniso});
            const float leak = luminance(meanPixel(img)) / outside;
            EXPECT_LE(leak, aniso ? c.boundAniso : c.boundIso)
                    << c.name << (aniso ? " aniso" : " iso") << ": mean leak relative to the outside "
                    << outside;
            if (HasFailure()) test::writeFailureImage("vct_leak.exr", img);
        }
    }
}

}  // namespace
}  // namespace vct
