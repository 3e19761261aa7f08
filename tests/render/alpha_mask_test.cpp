// Alpha masks: rays pass through masked texels (Embree filter callbacks), for shadows and for
// camera rays, without counting a bounce.
#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "support/test_scenes.h"
#include "vct/core/rng.h"
#include "vct/render/direct.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"
#include "vct/render/ray_scene.h"
#include "vct/render/renderer.h"

namespace vct {
namespace {

Scene maskedOccluderScene() {
    Scene s = test::makeLitPlane(0.5f, 5.0f, 0.5f);
    s.camera.fovYDeg = 60.0f;
    s.render.width = s.render.height = 32;
    // An 8×8 checker of alpha 0 / 255 repeated 40 times over a 10 m occluder at y = 1.
    std::vector<uint8_t> px(8 * 8 * 4);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            uint8_t* p = &px[size_t(y * 8 + x) * 4];
            p[0] = p[1] = p[2] = 200;
            p[3] = ((x + y) & 1) ? 255 : 0;
        }
    s.textures.push_back(makeTexture("checker", 8, 8, 4, px.data(), true));
    Material occ{.name = "leaves", .albedo = vec3(0.5f)};
    occ.alphaMask = true;
    occ.alphaTexture = 0;
    occ.alphaChannel = 3;
    s.materials.push_back(occ);
    test::addQuad(s, vec3(-5, 1, -5), vec3(-5, 1, 5), vec3(5, 1, 5), vec3(5, 1, -5), 1, vec2(40.0f));
    s.lights = {Light{.type = LightType::Directional, .direction = vec3(0, -1, 0), .irradiance = vec3(4.0f)}};
    return s;
}

TEST(AlphaMask, HalfMaskedOccluderPassesHalfTheLight) {
    const Scene s = maskedOccluderScene();
    RenderOptions o;
    o.mode = RenderMode::Direct;
    o.width = o.height = 32;
    o.aa = 16;
    Result<Image> img = renderImage(s, o);
    ASSERT_TRUE(img.ok());
    const float unshadowed = 4.0f * 0.5f / kPi;
    // The camera (below the occluder) sees ≈ 18 checker cells across; their shadows cover half
    // of the floor. The count of lit cells in view varies by a few percent around one half.
    EXPECT_NEAR(test::meanPixel(*img).x, 0.5f * unshadowed, 0.05f * unshadowed);

    // Fully opaque alpha: the floor is in shadow.
    Scene opaque = s;
    opaque.materials[1].alphaMask = false;
    Result<Image> dark = renderImage(opaque, o);
    ASSERT_TRUE(dark.ok());
    EXPECT_LT(test::meanPixel(*dark).x, 1e-6f);
}

TEST(AlphaMask, CameraRaysSeeThroughHoles) {
    Scene s = maskedOccluderScene();
    s.camera.position = vec3(0, 3, 0);  // above the occluder now
    s.camera.fovYDeg = 20.0f;
    s.lights.clear();
    s.environment.radiance = vec3(0.0f);
    s.materials[0].emission = vec3(1.0f);  // an emissive floor shows through the holes
    s.materials[0].albedo = vec3(0.0f);
    s.materials[1].albedo = vec3(0.0f);
    RenderOptions o;
    o.mode = RenderMode::Direct;
    o.width = o.height = 32;
    o.aa = 16;
    Result<Image> img = renderImage(s, o);
    ASSERT_TRUE(img.ok());
    // Half of the view is holes onto the floor of radiance 1 (a few percent from cell counts).
    EXPECT_NEAR(test::meanPixel(*img).x, 0.5f, 0.05f);
}

// The packet queries give what one ray at a time gives (exact: the same booleans, hits and
// distances),
// through the alpha-mask callbacks too: 826 random rays between the plane and above the masked
// occluder, in packets of every size 1..16 (8 at most for the 8-ray queries; a lane beyond the
// count is left out). The rays cross the occluder's holes and texels alike, so both answers occur
// (checked).
TEST(RayPackets, EqualSingleRaysThroughAlphaMasks) {
    const Scene s = maskedOccluderScene();
    const RayScene rays(s);
    Rng rng(3, 1);
    int occludedCount = 0, hitCount = 0, n = 0;
    for (int packet = 0; packet < 100; ++packet) {
        const int count = 1 + packet % 16;
        Ray batch[16];
        for (int k = 0; k < count; ++k) {
            const vec3 from(8.0f * rng.next() - 4.0f, 0.05f + 2.0f * rng.next(), 8.0f * rng.next() - 4.0f);
            const vec3 to(8.0f * rng.next() - 4.0f, 0.05f + 2.0f * rng.next(), 8.0f * rng.next() - 4.0f);
            batch[k] = Ray{from, glm::normalize(to - from), 0.0f, glm::length(to - from)};
        }
        bool occluded[8];
        Hit hits[8], hits16[16];
        const int count8 = std::min(count, 8);
        rays.occluded8(batch, count8, occluded);
        rays.intersect8(batch, count8, hits);
        rays.intersect16(batch, count, hits16);
        float distances[16];
        rays.distance16(batch, count, distances);
        for (int k = 0; k < count; ++k) {
            const Hit single = rays.intersect(batch[k]);
            // distance16: the hit's t, +∞ for a miss.
            EXPECT_EQ(distances[k], single.valid() ? single.t : std::numeric_limits<float>::infinity())
                    << "distance16 packet " << packet << " lane " << k;
            const auto expectSame = [&](const Hit& h, const char* what) {
                EXPECT_EQ(h.valid(), single.valid()) << what << " packet " << packet << " lane " << k;
                if (single.valid() && h.valid()) {
                    EXPECT_EQ(h.t, single.t) << what;
                    EXPECT_EQ(h.triangle, single.triangle) << what;
                }
            };
            expectSame(hits16[k], "16");
            if (k < count8) {
                EXPECT_EQ(occluded[k], rays.occluded(batch[k])) << "packet " << packet << " lane " << k;
                expectSame(hits[k], "8");
                occludedCount += occluded[k];
                ++n;
            }
            hitCount += single.valid();
        }
    }
    EXPECT_GT(occludedCount, n / 10);
    EXPECT_LT(occludedCount, n - n / 10);
    EXPECT_GT(hitCount, 0);
}

// A mesh whose materials are partly alpha-masked is traced as two Embree geometries, so that only
// its masked triangles take the alpha test (render/ray_scene.cpp). Its hits must be those of the
// same triangles as two meshes: the same answers, distances and materials, for rays from above
// the occluder through its holes and texels onto the floor, and between the two. The floor's
// triangles come first in the joined mesh, so the masked ones' indices there are not their
// indices in their own geometry (the alpha test, and the single and packet queries' hits, must
// name the mesh's triangle).
TEST(RayScene, AMeshOfMaskedAndOpaqueMaterialsHitsAsTwoMeshes) {
    const Scene apart = maskedOccluderScene();  // mesh 0 the floor (material 0), mesh 1 the occluder (1)
    ASSERT_EQ(apart.meshes.size(), 2u);
    Scene joined = apart;
    Mesh& into = joined.meshes[0];
    const Mesh& occluder = apart.meshes[1];
    ASSERT_EQ(into.worldFromObject, occluder.worldFromObject);
    const auto offset = uint32_t(into.positions.size());
    const auto floorTriangles = uint32_t(into.triangleCount());
    into.uvs.resize(into.positions.size());  // the floor's, unused: its material has no alpha mask
    into.normals.resize(occluder.normals.empty() ? 0 : into.positions.size(), vec3(0, 1, 0));
    into.positions.insert(into.positions.end(), occluder.positions.begin(), occluder.positions.end());
    into.uvs.insert(into.uvs.end(), occluder.uvs.begin(), occluder.uvs.end());
    into.normals.insert(into.normals.end(), occluder.normals.begin(), occluder.normals.end());
    for (uint32_t i : occluder.indices) into.indices.push_back(offset + i);
    into.materialIds.insert(into.materialIds.end(), occluder.materialIds.begin(), occluder.materialIds.end());
    joined.meshes.pop_back();
    const RayScene twoMeshes(apart), oneMesh(joined);
    auto material = [](const Scene& s, const Hit& h) { return s.meshes[h.mesh].materialIds[h.triangle]; };
    Rng rng(5, 1);
    int throughHoles = 0, onTexels = 0;
    for (int i = 0; i < 600; ++i) {
        // Half the rays from above the occluder down to below it, half anywhere below 3 m.
        const bool down = i % 2 == 0;
        const vec3 from(8.0f * rng.next() - 4.0f, down ? 1.2f + 2.0f * rng.next() : 3.0f * rng.next(),
                        8.0f * rng.next() - 4.0f);
        const vec3 to(8.0f * rng.next() - 4.0f, down ? -0.5f : 3.0f * rng.next(), 8.0f * rng.next() - 4.0f);
        const Ray ray{from, glm::normalize(to - from), 0.0f, glm::length(to - from)};
        const Hit a = twoMeshes.intersect(ray), b = oneMesh.intersect(ray);
        ASSERT_EQ(a.valid(), b.valid()) << "ray " << i;
        const bool occluded = twoMeshes.occluded(ray);
        bool occluded8 = false, occluded16 = false;
        oneMesh.occluded8(&ray, 1, &occluded8);
        oneMesh.occluded16(&ray, 1, &occluded16);
        EXPECT_EQ(oneMesh.occluded(ray), occluded) << "ray " << i;
        EXPECT_EQ(occluded8, occluded) << "ray " << i;
        EXPECT_EQ(occluded16, occluded) << "ray " << i;
        Hit packet8, packet16;  // the packet queries map their primitives the same way
        oneMesh.intersect8(&ray, 1, &packet8);
        oneMesh.intersect16(&ray, 1, &packet16);
        for (const Hit& h : {b, packet8, packet16}) {
            ASSERT_EQ(h.valid(), a.valid()) << "ray " << i;
            if (!a.valid()) continue;
            EXPECT_EQ(h.mesh, 0u) << "ray " << i;
            // The joined mesh's triangle: the floor's as it was, the occluder's after the floor's.
            EXPECT_EQ(h.triangle, a.mesh == 1 ? floorTriangles + a.triangle : a.triangle) << "ray " << i;
            // The same triangles in the same two geometries: the same distance and barycentrics
            // up to the BVH's rounding of the hit (1e-5 relative).
            EXPECT_NEAR(h.t, a.t, 1e-5f * a.t) << "ray " << i;
            EXPECT_NEAR(h.u, a.u, 1e-5f) << "ray " << i;
            EXPECT_NEAR(h.v, a.v, 1e-5f) << "ray " << i;
        }
        if (!a.valid()) continue;
        EXPECT_EQ(material(apart, a), material(joined, b)) << "ray " << i;
        if (down) (material(apart, a) == 0 ? throughHoles : onTexels) += 1;
    }
    // About half of the downward rays pass a hole (checked: both cases occur).
    EXPECT_GT(throughHoles, 60);
    EXPECT_GT(onTexels, 60);
}

// The direct pass traces its delta lights' shadow rays in packets (render/direct.cpp); each
// pixel must still be emission + directFromDeltaLights, per sample, averaged: the same sums in the
// same order, equal within 2·10⁻⁷ relative (the compiler may fuse a contribution's last multiply
// into the sum in one and not the other: an ulp; a wrong shadow test would be the whole light).
// A sun and a point light through the alpha-masked occluder (shadowed and lit samples both,
// checked), 4 samples per pixel.
TEST(RayPackets, DirectPassEqualsThePerSampleSum) {
    Scene s = maskedOccluderScene();
    s.lights.push_back(
            Light{.type = LightType::Point, .position = vec3(0.5f, 3.0f, 0.2f), .intensity = vec3(6.0f)});
    const RayScene rays(s);
    const LightSampler lights(rays);
    Result<CameraFrame> camera = makeCameraFrame(s.camera, 24, 24);
    ASSERT_TRUE(camera.ok());
    const GBuffer g = renderGBuffer(rays, *camera, 4, 9);
    const Image img = shadeDirect(rays, lights, g, 4, 9, false);
    int lit = 0, dark = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            vec3 sum(0.0f);
            for (int k = 0; k < g.samplesPerPixel; ++k) {
                const GSample& gs = g.at(x, y, k);
                if (!gs.hit) {
                    sum += lights.environment(gs.viewDir);
                    continue;
                }
                const vec3 l =
                        gs.surface.emission + directFromDeltaLights(rays, lights, gs.surface, -gs.viewDir);
                sum += l;
                (maxComponent(l) > 0.0f ? lit : dark) += 1;
            }
            const vec3 expected = sum / float(g.samplesPerPixel);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(img.at(x, y)[c], expected[c], 2e-7f * std::abs(expected[c])) << x << ", " << y;
        }
    EXPECT_GT(lit, 100);
    EXPECT_GT(dark, 100);
}

}  // namespace
}  // namespace vct
