// The OBJ + MTL loader: geometry, materials, textures and every malformed-input error.
#include <stb/stb_image_write.h>

#include <gtest/gtest.h>

#include "support/test_scenes.h"
#include "vct/core/log.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

using test::TempDir;
using test::writeText;

Result<Scene> loadObjFile(const std::string& path) {
    Scene s;
    TextureCache cache(s);
    Status st = loadObj(path, s, MeshImport{}, cache);
    if (!st) return st.error();
    return s;
}

const char* kCube = R"(# unit cube, quads
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 4 8 7 3
f 1 5 8 4
f 2 3 7 6
)";

TEST(ObjLoader, QuadsAreTriangulatedAndFlatWithoutNormals) {
    TempDir dir;
    writeText(dir.file("cube.obj"), kCube);
    Result<Scene> s = loadObjFile(dir.file("cube.obj"));
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->triangleCount(), 12u);
    EXPECT_TRUE(s->meshes[0].normals.empty());  // flat: the renderer uses the geometric normal
    EXPECT_EQ(s->vertexCount(), 8u);            // flat files share their vertices
    const Bounds b = s->worldBounds();
    EXPECT_EQ(b.min, vec3(0.0f));
    EXPECT_EQ(b.max, vec3(1.0f));
    ASSERT_EQ(s->materials.size(), 1u);  // the default material
    EXPECT_EQ(s->materials[0].albedo, vec3(0.8f));
}

TEST(ObjLoader, SmoothingGroupAveragesNormals) {
    TempDir dir;
    // Two triangles folded at 90° sharing the edge (1,2); smoothing on → the shared vertices
    // get the normalized sum of both face normals, (0, 1, 1)/√2 up to orientation.
    writeText(dir.file("fold.obj"), "v 0 0 0\nv 1 0 0\nv 0 0 -1\nv 0 1 0\ns 1\nf 1 2 3\nf 2 1 4\n");
    Result<Scene> s = loadObjFile(dir.file("fold.obj"));
    ASSERT_TRUE(s.ok()) << s.error().message;
    const Mesh& m = s->meshes[0];
    ASSERT_EQ(m.normals.size(), m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
        if (m.positions[i] == vec3(0.0f) || m.positions[i] == vec3(1, 0, 0)) {
            EXPECT_NEAR(std::abs(m.normals[i].y), std::sqrt(0.5f), 1e-5f);
            EXPECT_NEAR(std::abs(m.normals[i].z), std::sqrt(0.5f), 1e-5f);
        }
    }
}

TEST(ObjLoader, MtlValuesAndTextures) {
    TempDir dir;
    const uint8_t rgb[2 * 2 * 3] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    ASSERT_TRUE(stbi_write_png(dir.file("albedo.png").c_str(), 2, 2, 3, rgb, 6));
    const uint8_t grey[2 * 2] = {0, 255, 255, 0};
    ASSERT_TRUE(stbi_write_png(dir.file("mask.png").c_str(), 2, 2, 1, grey, 2));
    writeText(dir.file("m.mtl"),
              "newmtl shiny\nKd 0.5 0.25 0.125\nKs 0.1 0.2 0.3\nNs 50\nKe 1 2 3\nmap_Kd albedo.png\nmap_d "
              "mask.png\n");
    writeText(
            dir.file("t.obj"),
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl shiny\nf 1/1 2/2 3/3\n");
    Result<Scene> s = loadObjFile(dir.file("t.obj"));
    ASSERT_TRUE(s.ok()) << s.error().message;
    ASSERT_EQ(s->materials.size(), 1u);
    const Material& m = s->materials[0];
    EXPECT_EQ(m.albedo, vec3(0.5f, 0.25f, 0.125f));  // exact: decimal fractions of 2
    EXPECT_NEAR(m.specular.y, 0.2f, 1e-7f);
    EXPECT_EQ(m.exponent, 50.0f);
    EXPECT_EQ(m.emission, vec3(1, 2, 3));
    ASSERT_GE(m.albedoTexture, 0);
    EXPECT_EQ(s->textures[size_t(m.albedoTexture)].width(), 2);
    EXPECT_TRUE(s->textures[size_t(m.albedoTexture)].srgb);
    ASSERT_TRUE(m.alphaMask);
    EXPECT_EQ(m.alphaChannel, 0);  // a grey mask without alpha: its grey value
    EXPECT_FALSE(s->textures[size_t(m.alphaTexture)].srgb);
    // The v coordinate is flipped: OBJ vt (0,1) is the image's top row → uv (0,0).
    EXPECT_EQ(s->meshes[0].uvs[2], vec2(0.0f, 0.0f));
    EXPECT_EQ(s->meshes[0].uvs[0], vec2(0.0f, 1.0f));
}

TEST(ObjLoader, MissingMtlAndTextureWarnOnceAndFallBack) {
    TempDir dir;
    takeWarnings();
    writeText(dir.file("a.obj"), "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n");
    Result<Scene> s = loadObjFile(dir.file("a.obj"));
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->triangleCount(), 1u);
    EXPECT_EQ(takeWarnings().size(), 1u);

    writeText(dir.file("b.mtl"), "newmtl a\nKd 0.3 0.3 0.3\nmap_Kd gone.png\nnewmtl b\nmap_Kd gone.png\n");
    writeText(dir.file("b.obj"),
              "mtllib b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n");
    s = loadObjFile(dir.file("b.obj"));
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->materials[0].albedoTexture, -1);
    EXPECT_EQ(s->materials[0].albedo, vec3(0.3f));  // the constant colour stays
    const auto w = takeWarnings();
    ASSERT_EQ(w.size(), 1u);  // one texture, used twice, warned once
    EXPECT_NE(w[0].find("gone.png"), std::string::npos);
}

// Decoding in parallel beforehand (TextureCache::prefetch, which the OBJ loader uses) changes
// nothing that get() gives: the same indices in the order of the get() calls, the same pixels,
// one warning per missing file, each file decoded once (a duplicate in the list, and a key that
// differs only in sRGB, which is another texture).
TEST(TextureCache, PrefetchGivesWhatGetGives) {
    TempDir dir;
    const uint8_t a[2 * 2 * 3] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    const uint8_t b[3 * 1 * 3] = {10, 20, 30, 40, 50, 60, 70, 80, 90};
    ASSERT_TRUE(stbi_write_png(dir.file("a.png").c_str(), 2, 2, 3, a, 6));
    ASSERT_TRUE(stbi_write_png(dir.file("b.png").c_str(), 3, 1, 3, b, 9));
    const std::vector<TextureCache::Key> calls = {{dir.file("a.png"), true},
                                                  {dir.file("gone.png"), true},
                                                  {dir.file("b.png"), false},
                                                  {dir.file("a.png"), false},
                                                  {dir.file("a.png"), true}};
    takeWarnings();
    Scene plain;
    TextureCache plainCache(plain);
    std::vector<int> plainIds;
    for (const auto& [path, srgb] : calls) plainIds.push_back(plainCache.get(path, srgb));
    const auto plainWarnings = takeWarnings();

    Scene pre;
    TextureCache preCache(pre);
    std::vector<TextureCache::Key> list(calls.rbegin(), calls.rend());  // another order
    list.push_back(calls[0]);
    preCache.prefetch(list);
    std::vector<int> preIds;
    for (const auto& [path, srgb] : calls) preIds.push_back(preCache.get(path, srgb));
    const auto preWarnings = takeWarnings();

    EXPECT_EQ(plainIds, (std::vector<int>{0, -1, 1, 2, 0}));
    EXPECT_EQ(preIds, plainIds);
    ASSERT_EQ(plainWarnings.size(), 1u);
    EXPECT_EQ(preWarnings, plainWarnings);
    ASSERT_EQ(pre.textures.size(), 3u);
    ASSERT_EQ(plain.textures.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(pre.textures[i].path, plain.textures[i].path);
        EXPECT_EQ(pre.textures[i].srgb, plain.textures[i].srgb);
        ASSERT_EQ(pre.textures[i].levels.size(), plain.textures[i].levels.size());
        for (size_t l = 0; l < pre.textures[i].levels.size(); ++l)
            EXPECT_EQ(pre.textures[i].levels[l].rgba, plain.textures[i].levels[l].rgba);
    }
}

struct BadObj {
    const char* name;
    const char* text;
    const char* expected;  // in the message, besides the file name
};

TEST(ObjLoader, MalformedFilesAreErrorsWithTheLine) {
    const BadObj cases[] = {
            {"nan", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", ":2:"},
            {"inf", "v 0 0 0\nv 1e40 0 0\nv 0 1 0\nf 1 2 3\n", ":2:"},
            {"text", "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", ":2:"},
            {"index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4:"},
            {"negative", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", ":4:"},
            {"zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ":4:"},
            {"uv", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", ":5:"},
            {"truncated", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2", ":4:"},
            {"short vertex", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ":1:"},
            {"no triangles", "v 0 0 0\nv 1 0 0\n", "no triangles"},
    };
    TempDir dir;
    for (const BadObj& c : cases) {
        const std::string path = dir.file(std::string(c.name) + ".obj");
        writeText(path, c.text);
        Result<Scene> s = loadObjFile(path);
        ASSERT_FALSE(s.ok()) << c.name;
        EXPECT_NE(s.error().message.find(path), std::string::npos) << s.error().message;
        EXPECT_NE(s.error().message.find(c.expected), std::string::npos)
                << c.name << ": " << s.error().message;
    }
    Result<Scene> missing = loadObjFile(dir.file("absent.obj"));
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("absent.obj"), std::string::npos);
}

}  // namespace
}  // namespace vct
