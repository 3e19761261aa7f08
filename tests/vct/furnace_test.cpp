// Furnace tests of --mode vct: scenes whose exact answer is known at every pixel.
//   (a) an open plane under a uniform sky sees only the sky: L = ρ·L_sky at any bounce count, so
//       whatever the cones add on top of the direct sky light is self-illumination (an error);
//   (b) a closed emitting enclosure (albedo ρ, emission Le on the inside) is a furnace: every point
//       sees only the enclosure, L = Le·Σ_{k≤B+1} ρ^k with B bounces.
// For a fixed seed the direct part (exact sampling, render/direct.h) is the same image at every B,
// so vct(B) − vct(0) isolates exactly what the cones add.

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "support/test_scenes.h"
#include "vct/image/image.h"
#include "vct/render/renderer.h"

namespace vct {
namespace {

using test::meanPixel;

Image renderOrDie(const Scene& scene, RenderMode mode, int bounces, int spp, int resolution,
                  bool anisotropic = true) {
    RenderOptions o;
    o.mode = mode;
    o.width = scene.render.width;
    o.height = scene.render.height;
    o.spp = spp;
    o.bounces = bounces;
    o.voxelResolution = resolution;
    o.cones.anisotropic = anisotropic;
    Result<Image> img = renderImage(scene, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(o.width, o.height);
}

Image renderVct(const Scene& scene, int bounces, int spp, int resolution, bool anisotropic = true) {
    return renderOrDie(scene, RenderMode::Vct, bounces, spp, resolution, anisotropic);
}

// Closed cube of edge `size` centred on the origin, six quads whose winding normals point inwards
// (or outwards); camera at the centre, looking at a corner region, so that the view holds three
// walls at many distances and angles.
Scene makeFurnaceBox(float albedo, vec3 emission, float size, bool inward = true) {
    Scene s;
    s.materials.push_back(Material{.name = "furnace", .albedo = vec3(albedo), .emission = emission});
    const float h = 0.5f * size;
    const vec3 c[8] = {{-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h},
                       {-h, -h, h},  {h, -h, h},  {h, h, h},  {-h, h, h}};
    const int faces[6][4] = {{0, 1, 2, 3}, {5, 4, 7, 6}, {4, 0, 3, 7},
                             {1, 5, 6, 2}, {4, 5, 1, 0}, {3, 2, 6, 7}};
    for (const auto& f : faces) {
        if (inward)
            test::addQuad(s, c[f[0]], c[f[1]], c[f[2]], c[f[3]], 0);
        else
            test::addQuad(s, c[f[3]], c[f[2]], c[f[1]], c[f[0]], 0);
    }
    s.camera = Camera{
            .position = vec3(0.0f), .target = vec3(1, 0.6f, -0.8f), .up = vec3(0, 1, 0), .fovYDeg = 90.0f};
    s.hasCamera = true;
    s.hasLights = true;
    s.render.width = 16;
    s.render.height = 16;
    return s;
}

constexpr float kRho = 0.5f;

// Renders the open plane under a uniform sky at B = 0 and 1; returns what the cones add at B = 1
// relative to the exact ρ·L_sky, after checking the direct part.
float openPlaneSelfIllumination(float rho, bool aniso, int resolution) {
    constexpr float kSky = 0.3f;
    Scene s = test::makeLitPlane(rho);
    s.lights.clear();
    s.environment.radiance = vec3(kSky);
    const float expected = rho * kSky;
    const Image b0 = renderVct(s, 0, 256, resolution, aniso);
    const Image b1 = renderVct(s, 1, 256, resolution, aniso);
    const vec3 m0 = meanPixel(b0), m1 = meanPixel(b1);
    // B = 0 is the direct sky light alone: 64 pixels × 256 cosine-sampled sky directions (MIS),
    // < 1% standard deviation of the mean; 2% bound (as tests/render/analytic_test.cpp).
    EXPECT_NEAR(m0.x, expected, expected * 0.02f) << "rho " << rho;
    // B = 1: the same seed gives the same direct part, so m1 − m0 is what the cones add.
    const float selfLit = (m1.x - m0.x) / expected;
    if (::testing::Test::HasFailure()) test::writeFailureImage("vct_furnace_plane_b1.exr", b1);
    return selfLit;
}

// The plane's voxels do carry ρ·L_sky (the emitter/sky gather at B ≥ 1), but no point of a plane
// sees the plane: the cones must add nothing. What they add (× ρ·L_sky) is within ±0.00005 today at
// R = 32 and 64, aniso and iso, for ρ = 1 and 0.5. Bounds 0.01·ρ and −0.005: the exact answer is
// 0; the margin is for the residue of the samples' clearance above the surface (cone/march.h) at
// other resolutions.
TEST(VctFurnace, OpenPlaneUnderUniformSkySeesOnlyTheSky) {
    for (bool aniso : {false, true})
        for (int r : {32, 64})
            for (float rho : {1.0f, 0.5f}) {
                const float selfLit = openPlaneSelfIllumination(rho, aniso, r);
                EXPECT_LT(selfLit, 0.01f * rho) << (aniso ? "aniso" : "iso") << " rho " << rho << " R " << r;
                EXPECT_GT(selfLit, -0.005f) << (aniso ? "aniso" : "iso") << " rho " << rho << " R " << r;
            }
}

Image renderSky(const Scene& s, bool cones, int resolution) {
    RenderOptions o;
    o.mode = RenderMode::Vct;
    o.width = s.render.width;
    o.height = s.render.height;
    o.spp = 256;
    o.voxelResolution = resolution;
    o.cones.skyFromCones = cones;
    Result<Image> img = renderImage(s, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(o.width, o.height);
}

// --sky-light cones: the sky's light on surfaces is what the diffuse cones see of it, (1 − α)·L_sky
// per cone. (a) The open plane sees all of the sky: ρ·L_sky, the cosine-weighted cone set's weights
// summing to 1 (1.0000 of it today at R = 32 and 64; bound 2 %). (b) A black wall 2 m from the
// viewed point, 10 m tall and 20 m wide, hides 39 % of the sky (the shadow rays: 256 per pixel,
// < 1 % noise, are the truth). The cones see the wall's voxels blurred over their footprint and
// hide more: cones/rays 0.865 today at R = 32 (the wall 3 cells away), 0.924 at R = 64 (6 cells).
// Floors under today's values, 0.83 and 0.89, so that a loss fails; ceiling 1.02, the truth and
// the rays' noise (more sky than the rays see is no improvement).
TEST(VctFurnace, SkyThroughTheConesMatchesTheSampledSky) {
    constexpr float kSky = 0.3f, kRhoPlane = 0.5f;
    Scene open = test::makeLitPlane(kRhoPlane, 10.0f);
    open.lights.clear();
    open.environment.radiance = vec3(kSky);
    Scene walled = open;
    walled.materials.push_back(Material{.name = "black", .albedo = vec3(0.0f)});
    test::addQuad(walled, vec3(2, 0, -10), vec3(2, 10, -10), vec3(2, 10, 10), vec3(2, 0, 10), 1);
    for (const int r : {32, 64}) {
        const float openCones = meanPixel(renderSky(open, true, r)).x;
        EXPECT_NEAR(openCones, kRhoPlane * kSky, 0.02f * kRhoPlane * kSky) << "R " << r;
        const float rays = meanPixel(renderSky(walled, false, r)).x;
        const float cones = meanPixel(renderSky(walled, true, r)).x;
        EXPECT_LT(rays, 0.9f * kRhoPlane * kSky);  // the wall does hide a part of the sky
        EXPECT_GE(cones / rays, r == 32 ? 0.83f : 0.89f) << "R " << r << ": cones/rays";
        EXPECT_LE(cones / rays, 1.02f) << "R " << r << ": cones/rays";
    }
}

TEST(VctFurnace, ClosedEmittingBoxGivesTheGeometricSeries) {
    // Edge 4 m: see DirectLightOfASmallBoxIsNotSelfShadowed.
    const Scene s = makeFurnaceBox(kRho, vec3(1.0f), 4.0f);
    for (bool aniso : {true, false}) {
        const vec3 m0 = meanPixel(renderVct(s, 0, 64, 64, aniso));
        // B = 0 (no cones): Le seen + ρ·Le from the emitters sampled with MIS, exact but for the
        // sampling noise of 256 pixels × 64 samples (under 0.1 %).
        EXPECT_NEAR(m0.x, 1.0f + kRho, (1.0f + kRho) * 0.01f) << "B 0";
        float previous = m0.x;
        for (int bounces : {1, 2, 3}) {
            const Image img = renderVct(s, bounces, 64, 64, aniso);
            float expected = 0.0f, conePart = 0.0f;
            for (int k = 0; k <= bounces + 1; ++k) expected += std::pow(kRho, float(k));
            for (int k = 2; k <= bounces + 1; ++k) conePart += std::pow(kRho, float(k));
            const float m = meanPixel(img).x;
            // The cones never add light that is not there: the total stays under the exact value
            // (1 % for the direct part's noise), and so does each bounce's share, Le·ρ^(B+1).
            EXPECT_LT(m, expected * 1.01f) << "B " << bounces;
            EXPECT_LT(m - previous, std::pow(kRho, float(bounces + 1)) * 1.02f + 0.01f) << "B " << bounces;
            // What the cones deliver of the exact cone part, at least: the one-voxel walls are seen
            // at coarse levels diluted in empty space, and the isotropic levels are nearly
            // transparent to them (docs/vct.md). Floors under what they deliver now (anisotropic
            // 0.86–0.89, isotropic 0.13–0.17 at B ≤ 2), so that a loss fails: the quality issue's
            // target is 0.90.
            const float coneRatio = (m - m0.x) / conePart;
            EXPECT_GT(coneRatio, aniso ? 0.80f : 0.10f) << "B " << bounces;
            // More bounces, more light.
            EXPECT_GE(m, previous - 1e-4f) << "B " << bounces;
            previous = m;
            if (HasFailure()) test::writeFailureImage("vct_furnace_box.exr", img);
        }
    }
}

TEST(VctFurnace, BounceLightDoesNotDependOnTheWinding) {
    // Every surface is two-sided (scene.h): flipping the winding of the furnace box's quads (their
    // normals point out instead of in) must not change the image. Direct light does not (B 0:
    // 1.5001 inwards, 1.5011 outwards, sampling noise); the cones' part must not either.
    // voxelBounce gathers both hemispheres, so that the bounce of an outward-wound enclosure does
    // not go to its outside. The B 1 cone part is exactly ρ²·Le = 0.25 in any closed enclosure;
    // today the box wound inwards gives 0.2332, outwards 0.2329, the icosphere of test_scenes
    // (wound outwards, facets at many angles to the cells) 0.1697.
    const Scene in = makeFurnaceBox(kRho, vec3(1.0f), 4.0f, true);
    const Scene out = makeFurnaceBox(kRho, vec3(1.0f), 4.0f, false);
    const float coneIn = meanPixel(renderVct(in, 1, 64, 64)).x - meanPixel(renderVct(in, 0, 64, 64)).x;
    const float coneOut = meanPixel(renderVct(out, 1, 64, 64)).x - meanPixel(renderVct(out, 0, 64, 64)).x;
    const Scene sphere = test::makeFurnaceSphere(kRho, vec3(1.0f), 3);
    const float coneSphere =
            meanPixel(renderVct(sphere, 1, 64, 64)).x - meanPixel(renderVct(sphere, 0, 64, 64)).x;
    // 10%: the two windings voxelize alike, only the hemisphere choice could differ.
    EXPECT_NEAR(coneOut, coneIn, 0.1f * coneIn);
    // Against the exact 0.25 (the quality issue's target: 0.90 of it): floors under today's values
    // (box 0.21, sphere 0.15), so that light lost, e.g. to the outside of an outward-wound
    // enclosure, fails; ceilings at the exact value + 2 %, as ClosedEmittingBoxGivesTheGeometricSeries
    // bounds a bounce's share (the cones adding more than the enclosure holds is light from nowhere).
    for (const auto& [name, cone, floor] :
         {std::tuple{"box inwards", coneIn, 0.21f}, std::tuple{"box outwards", coneOut, 0.21f},
          std::tuple{"sphere outwards", coneSphere, 0.15f}}) {
        EXPECT_GE(cone, floor) << name << ": B 1 cone part (exact 0.25)";
        EXPECT_LE(cone, 0.25f * 1.02f) << name << ": B 1 cone part (exact 0.25)";
    }
}

TEST(VctFurnace, DirectLightOfASmallBoxIsNotSelfShadowed) {
    // B = 0 of --mode vct is the direct light of render/direct.h: Le + ρ·Le in any closed
    // emitting box, whatever its size. 256 pixels × 64 MIS samples: 1% bound (today 1.5002 at
    // edges 1 and 2 m, 1.5001 at 4 m). The 1 m box checks that shadow rays between facing surfaces
    // closer than about a metre do not hit the emitter's own triangle.
    for (float size : {1.0f, 2.0f, 4.0f}) {
        const Scene s = makeFurnaceBox(kRho, vec3(1.0f), size);
        const float m = meanPixel(renderVct(s, 0, 64, 64)).x;
        EXPECT_NEAR(m, 1.5f, 0.015f) << "edge " << size;
    }
}

}  // namespace
}  // namespace vct
