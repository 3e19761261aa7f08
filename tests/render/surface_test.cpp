// makeSurfacePoint's detail levels (render/surface.h): light injection's photons ask for the
// albedo only (SurfaceDetail::Albedo) and must get the same albedo as the camera's full shading.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <vector>

#include "support/test_scenes.h"
#include "vct/render/ray_scene.h"
#include "vct/render/surface.h"

namespace vct {
namespace {

bool sameBits(vec3 a, vec3 b) {
    return std::bit_cast<uint32_t>(a.x) == std::bit_cast<uint32_t>(b.x) &&
           std::bit_cast<uint32_t>(a.y) == std::bit_cast<uint32_t>(b.y) &&
           std::bit_cast<uint32_t>(a.z) == std::bit_cast<uint32_t>(b.z);
}

// A floor with every texture that changes a hit's albedo (a coloured albedo map, a metallic-
// roughness map: albedo = base·(1 − metallic)) and a normal map that tilts the normal, hit from
// above at many points. Albedo detail: the position, the geometric normal, the albedo and the
// specular terms equal the full shading's bit for bit; its normal is the unmapped one, which the
// full shading's normal map moves (so the test sees the difference it allows).
TEST(SurfacePoint, AlbedoDetailHasTheFullShadingsAlbedo) {
    Scene s;
    std::vector<uint8_t> albedo(16 * 16 * 4), mr(16 * 16 * 4), normal(16 * 16 * 4);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            uint8_t* a = &albedo[size_t(y * 16 + x) * 4];
            a[0] = uint8_t(16 * x), a[1] = uint8_t(16 * y), a[2] = 128, a[3] = 255;
            uint8_t* m = &mr[size_t(y * 16 + x) * 4];
            m[0] = 0, m[1] = 200, m[2] = uint8_t(8 * (x + y)), m[3] = 255;
            uint8_t* n = &normal[size_t(y * 16 + x) * 4];
            n[0] = 200, n[1] = 128, n[2] = 220, n[3] = 255;  // tilted towards +u
        }
    s.textures.push_back(makeTexture("albedo", 16, 16, 4, albedo.data(), true));
    s.textures.push_back(makeTexture("metallic-roughness", 16, 16, 4, mr.data(), false));
    s.textures.push_back(makeTexture("normal", 16, 16, 4, normal.data(), false));
    Material m{.name = "floor", .albedo = vec3(0.8f)};
    m.albedoTexture = 0;
    m.metallicWorkflow = true;
    m.metallic = 1.0f;
    m.roughness = 0.8f;
    m.metallicRoughnessTexture = 1;
    m.normalTexture = 2;
    s.materials.push_back(m);
    test::addQuad(s, vec3(-1, 0, -1), vec3(-1, 0, 1), vec3(1, 0, 1), vec3(1, 0, -1), 0, vec2(3.0f));
    const RayScene rays(s);
    int hits = 0, mapped = 0;
    for (int i = 0; i < 20; ++i)
        for (int j = 0; j < 20; ++j) {
            const vec3 dir = glm::normalize(vec3(0.1f, -1.0f, 0.2f));
            const Ray ray{vec3(-0.95f + 0.095f * float(i), 1.0f, -0.95f + 0.095f * float(j)) - 0.2f * dir,
                          dir};
            const Hit hit = rays.intersect(ray);
            if (!hit.valid()) continue;
            ++hits;
            const float footprint = 0.01f * float(i % 4);  // several mip levels
            const SurfacePoint full = makeSurfacePoint(rays, hit, dir, footprint);
            const SurfacePoint a = makeSurfacePoint(rays, hit, dir, footprint, SurfaceDetail::Albedo);
            ASSERT_TRUE(sameBits(a.position, full.position));
            ASSERT_TRUE(sameBits(a.ng, full.ng));
            ASSERT_TRUE(sameBits(a.n, a.ng));  // no interpolated normals (render/surface.h)
            ASSERT_TRUE(sameBits(a.albedo, full.albedo)) << i << " " << j;
            ASSERT_TRUE(sameBits(a.specular, full.specular));
            ASSERT_EQ(std::bit_cast<uint32_t>(a.exponent), std::bit_cast<uint32_t>(full.exponent));
            mapped += glm::dot(full.n, a.n) < 0.999f;
        }
    EXPECT_GT(hits, 350);
    EXPECT_EQ(mapped, hits) << "the normal map should tilt every full-shading normal";
}

}  // namespace
}  // namespace vct
