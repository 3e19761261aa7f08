// Tests of the glTF loader (scene/load_gltf.cpp): small files written by the tests into a temporary
// directory (.gltf with a data-URI or separate .bin buffer, .glb), checking geometry, node
// transforms, accessor encodings, materials, lights, camera, embedded textures, node animations, and
// that malformed files are Errors naming the file and the place.
#include <stb/stb_image_write.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "vct/core/log.h"
#include "vct/scene/animation.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kByte = 5121;   // UNSIGNED_BYTE
constexpr int kShort = 5123;  // UNSIGNED_SHORT
constexpr int kUint = 5125;   // UNSIGNED_INT
constexpr int kFloat = 5126;

std::string base64(const std::vector<uint8_t>& data) {
    static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < data.size(); i += 3) {
        const uint32_t b0 = data[i];
        const uint32_t b1 = i + 1 < data.size() ? data[i + 1] : 0;
        const uint32_t b2 = i + 2 < data.size() ? data[i + 2] : 0;
        const uint32_t v = (b0 << 16) | (b1 << 8) | b2;
        out += kAlphabet[(v >> 18) & 63];
        out += kAlphabet[(v >> 12) & 63];
        out += i + 1 < data.size() ? kAlphabet[(v >> 6) & 63] : '=';
        out += i + 2 < data.size() ? kAlphabet[v & 63] : '=';
    }
    return out;
}

std::vector<uint8_t> encodePng(int width, int height, int channels, const std::vector<uint8_t>& pixels) {
    std::vector<uint8_t> png;
    stbi_write_png_to_func(
            [](void* context, void* data, int size) {
                auto* out = static_cast<std::vector<uint8_t>*>(context);
                out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
            },
            &png, width, height, channels, pixels.data(), width * channels);
    return png;
}

/// Builds a glTF document and its single binary buffer.
class GltfBuilder {
  public:
    GltfBuilder() {
        doc["asset"] = {{"version", "2.0"}};
        doc["scene"] = 0;
        doc["scenes"] = json::array({{{"nodes", json::array()}}});
    }

    /// Appends bytes (4-byte aligned) as a new bufferView.
    int addView(const void* data, size_t size, size_t stride = 0) {
        while (bin.size() % 4) bin.push_back(0);
        const size_t offset = bin.size();
        bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
        json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", size}};
        if (stride) view["byteStride"] = stride;
        doc["bufferViews"].push_back(view);
        return int(doc["bufferViews"].size()) - 1;
    }
    int addAccessor(int view, int componentType, size_t count, const std::string& type, size_t byteOffset = 0,
                    bool normalized = false) {
        json a = {{"bufferView", view}, {"componentType", componentType}, {"count", count}, {"type", type}};
        if (byteOffset) a["byteOffset"] = byteOffset;
        if (normalized) a["normalized"] = true;
        doc["accessors"].push_back(a);
        return int(doc["accessors"].size()) - 1;
    }
    int addVec3(const std::vector<vec3>& v) {
        return addAccessor(addView(v.data(), v.size() * sizeof(vec3)), kFloat, v.size(), "VEC3");
    }
    template <typename T>
    int addIndices(const std::vector<T>& v, int componentType) {
        return addAccessor(addView(v.data(), v.size() * sizeof(T)), componentType, v.size(), "SCALAR");
    }
    int addMesh(json primitive) {
        // "m" + to_string() trips GCC 12's -Wrestrict false positive (PR 105329).
        std::string name = "m";
        name += std::to_string(doc["meshes"].size());
        doc["meshes"].push_back({{"name", name}, {"primitives", json::array({primitive})}});
        return int(doc["meshes"].size()) - 1;
    }
    /// Adds a node; a root of scene 0 unless `root` is false.
    int addNode(json node, bool root = true) {
        doc["nodes"].push_back(node);
        const int index = int(doc["nodes"].size()) - 1;
        if (root) doc["scenes"][0]["nodes"].push_back(index);
        return index;
    }
    /// A unit quad [0,1]² in z = 0 (2 triangles) as a mesh; returns the mesh index.
    int addQuadMesh(int material = -1) {
        json prim = {{"attributes", {{"POSITION", addVec3(quadPositions())}}},
                     {"indices", addIndices<uint16_t>({0, 1, 2, 0, 2, 3}, kShort)}};
        if (material >= 0) prim["material"] = material;
        return addMesh(prim);
    }
    static std::vector<vec3> quadPositions() { return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}; }

    /// Tightly packed floats as an accessor of `type` (SCALAR, VEC3, VEC4).
    int addFloats(const std::vector<float>& v, const std::string& type) {
        const size_t n = type == "SCALAR" ? 1 : type == "VEC3" ? 3 : 4;
        return addAccessor(addView(v.data(), v.size() * sizeof(float)), kFloat, v.size() / n, type);
    }
    /// A sampler (times → values) and a channel targeting node.path in animation `animation`.
    void animate(int node, const std::string& path, const std::vector<float>& times,
                 const std::vector<float>& values, const std::string& interpolation = "LINEAR",
                 size_t animation = 0) {
        const int input = addFloats(times, "SCALAR");
        const int output = addFloats(values, path == "rotation"  ? "VEC4"
                                             : path == "weights" ? "SCALAR"
                                                                 : "VEC3");
        while (doc["animations"].size() <= animation)
            doc["animations"].push_back({{"channels", json::array()}, {"samplers", json::array()}});
        json& a = doc["animations"][animation];
        a["samplers"].push_back({{"input", input}, {"output", output}, {"interpolation", interpolation}});
        a["channels"].push_back(
                {{"sampler", a["samplers"].size() - 1}, {"target", {{"node", node}, {"path", path}}}});
    }

    /// .gltf with the buffer as a base64 data URI.
    std::string writeEmbedded(const fs::path& dir, const std::string& name) {
        json d = doc;
        d["buffers"] = json::array({{{"byteLength", bin.size()},
                                     {"uri", "data:application/octet-stream;base64," + base64(bin)}}});
        return writeText(dir / name, d.dump(1));
    }
    /// .gltf + name.bin.
    std::string writeWithBin(const fs::path& dir, const std::string& name) {
        const std::string binName = fs::path(name).stem().string() + ".bin";
        json d = doc;
        d["buffers"] = json::array({{{"byteLength", bin.size()}, {"uri", binName}}});
        std::ofstream(dir / binName, std::ios::binary)
                .write(reinterpret_cast<const char*>(bin.data()), bin.size());
        return writeText(dir / name, d.dump(1));
    }
    /// .glb: JSON chunk + BIN chunk.
    std::string writeGlb(const fs::path& dir, const std::string& name) {
        json d = doc;
        std::vector<uint8_t> payload = bin;
        while (payload.size() % 4) payload.push_back(0);
        d["buffers"] = json::array({{{"byteLength", bin.size()}}});
        std::string text = d.dump();
        while (text.size() % 4) text += ' ';
        std::vector<uint8_t> out;
        auto u32 = [&](uint32_t v) {
            for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
        };
        u32(0x46546C67);  // "glTF"
        u32(2);
        u32(uint32_t(12 + 8 + text.size() + 8 + payload.size()));
        u32(uint32_t(text.size()));
        u32(0x4E4F534A);  // "JSON"
        out.insert(out.end(), text.begin(), text.end());
        u32(uint32_t(payload.size()));
        u32(0x004E4942);  // "BIN\0"
        out.insert(out.end(), payload.begin(), payload.end());
        const fs::path path = dir / name;
        std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(out.data()), out.size());
        return path.string();
    }
    static std::string writeText(const fs::path& path, const std::string& text) {
        std::ofstream(path) << text;
        return path.string();
    }

    json doc;
    std::vector<uint8_t> bin;
};

class GltfLoader : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() / ("vct_gltf_test_" + std::string(info->name()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        takeWarnings();  // warnings are global: start each test from none
    }
    void TearDown() override { fs::remove_all(dir_); }

    Status load(const std::string& path, const MeshImport& import = {}) {
        TextureCache cache(scene_);
        return loadGltf(path, scene_, import, cache);
    }
    /// Loads a file that must fail; returns the message.
    std::string loadError(const std::string& path) {
        Status status = load(path);
        EXPECT_FALSE(status.ok());
        if (status.ok()) return "";
        EXPECT_TRUE(scene_.meshes.empty()) << "an Error must leave the scene untouched";
        EXPECT_NE(status.error().message.find(fs::path(path).filename().string()), std::string::npos)
                << status.error().message;
        return status.error().message;
    }
    /// World-space bounds computed here (not Scene::worldBounds) so that only the loader is tested.
    Bounds bounds() const {
        Bounds b;
        for (const Mesh& mesh : scene_.meshes)
            for (vec3 p : mesh.positions) b.extend(vec3(mesh.worldFromObject * vec4(p, 1.0f)));
        return b;
    }
    size_t triangles() const {
        size_t n = 0;
        for (const Mesh& mesh : scene_.meshes) n += mesh.triangleCount();
        return n;
    }

    fs::path dir_;
    Scene scene_;
};

#define EXPECT_VEC3_NEAR(a, b, tol)          \
    do {                                     \
        const vec3 vctA_ = (a), vctB_ = (b); \
        EXPECT_NEAR(vctA_.x, vctB_.x, tol);  \
        EXPECT_NEAR(vctA_.y, vctB_.y, tol);  \
        EXPECT_NEAR(vctA_.z, vctB_.z, tol);  \
    } while (0)

// ---- geometry -----------------------------------------------------------------------------------

TEST_F(GltfLoader, QuadFromDataUri) {
    GltfBuilder b;
    b.addNode({{"mesh", b.addQuadMesh()}, {"name", "quadNode"}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "quad.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 1u);
    const Mesh& mesh = scene_.meshes[0];
    EXPECT_EQ(mesh.triangleCount(), 2u);
    EXPECT_EQ(mesh.name, "quad.gltf:m0/quadNode");
    // Exact: positions are copied bit for bit from the buffer.
    EXPECT_EQ(mesh.positions, GltfBuilder::quadPositions());
    EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
    EXPECT_TRUE(mesh.normals.empty()) << "no NORMAL: flat shading";
    ASSERT_EQ(mesh.materialIds.size(), 2u);
    ASSERT_EQ(scene_.materials.size(), 1u) << "the default material for a primitive without one";
    EXPECT_EQ(mesh.materialIds[0], 0u);
    EXPECT_TRUE(takeWarnings().empty());
}

TEST_F(GltfLoader, SeparateBinAndGlbGiveTheSameMesh) {
    GltfBuilder b;
    b.addNode({{"mesh", b.addQuadMesh()}});
    ASSERT_TRUE(load(b.writeWithBin(dir_, "quad.gltf")).ok());
    ASSERT_TRUE(load(b.writeGlb(dir_, "quad.glb")).ok());
    ASSERT_EQ(scene_.meshes.size(), 2u);
    // Exact: the same bytes, read through two containers.
    EXPECT_EQ(scene_.meshes[0].positions, scene_.meshes[1].positions);
    EXPECT_EQ(scene_.meshes[0].indices, scene_.meshes[1].indices);
    EXPECT_EQ(triangles(), 4u);
    EXPECT_EQ(scene_.meshes[1].materialIds[0], 1u)
            << "the second file's default material follows the first's";
}

TEST_F(GltfLoader, NodeTransformsGiveWorldBounds) {
    GltfBuilder b;
    // Child: T(1,2,3)·Rz(90°)·S(2,1,1) maps the quad [0,1]² to x ∈ [−1,0]+1, y ∈ [0,2]+2, z = 3.
    const float h = std::sqrt(0.5f);
    const int child = b.addNode({{"mesh", b.addQuadMesh()},
                                 {"translation", {1, 2, 3}},
                                 {"rotation", {0, 0, h, h}},
                                 {"scale", {2, 1, 1}}},
                                false);
    // Parent: a column-major matrix translating by (0, 0, −1).
    b.addNode({{"children", {child}}, {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -1, 1}}});
    MeshImport import;
    import.worldFromFile = glm::translate(mat4(1.0f), vec3(10, 0, 0));
    import.dynamic = true;
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "trs.gltf"), import).ok());
    ASSERT_EQ(scene_.meshes.size(), 1u);
    EXPECT_TRUE(scene_.meshes[0].dynamic);
    const Bounds world = bounds();
    // 1e-5: float rounding of sin/cos 45° and of the matrix products at magnitudes ≤ 11.
    EXPECT_VEC3_NEAR(world.min, vec3(10, 2, 2), 1e-5f);
    EXPECT_VEC3_NEAR(world.max, vec3(11, 4, 2), 1e-5f);
}

TEST_F(GltfLoader, IndexTypesGiveTheSameTriangles) {
    const std::vector<uint32_t> expected{0, 1, 2, 0, 2, 3};
    GltfBuilder b;
    const int positions = b.addVec3(GltfBuilder::quadPositions());
    const int i8 = b.addIndices<uint8_t>({0, 1, 2, 0, 2, 3}, kByte);
    const int i16 = b.addIndices<uint16_t>({0, 1, 2, 0, 2, 3}, kShort);
    const int i32 = b.addIndices<uint32_t>({0, 1, 2, 0, 2, 3}, kUint);
    for (int indices : {i8, i16, i32})
        b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", positions}}}, {"indices", indices}})}});
    // Non-indexed: the vertices in order.
    const int flat = b.addVec3({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}});
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", flat}}}})}});
    ASSERT_TRUE(load(b.writeGlb(dir_, "indices.glb")).ok());
    ASSERT_EQ(scene_.meshes.size(), 4u);
    for (int m = 0; m < 3; ++m) EXPECT_EQ(scene_.meshes[size_t(m)].indices, expected) << "mesh " << m;
    EXPECT_EQ(scene_.meshes[3].indices, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5}));
}

TEST_F(GltfLoader, ByteStrideIsHonoured) {
    // Interleaved position + normal + 4 padding bytes: stride 28.
    struct Vertex {
        vec3 position, normal;
        float pad;
    };
    static_assert(sizeof(Vertex) == 28);
    std::vector<Vertex> vertices;
    for (vec3 p : GltfBuilder::quadPositions()) vertices.push_back({p, vec3(0, 0, 1) + p, -1.0f});
    GltfBuilder b;
    const int view = b.addView(vertices.data(), vertices.size() * sizeof(Vertex), sizeof(Vertex));
    const int pos = b.addAccessor(view, kFloat, 4, "VEC3");
    const int nrm = b.addAccessor(view, kFloat, 4, "VEC3", 12);
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}}},
                                   {"indices", b.addIndices<uint8_t>({0, 1, 2, 0, 2, 3}, kByte)}})}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "stride.gltf")).ok());
    const Mesh& mesh = scene_.meshes.at(0);
    ASSERT_EQ(mesh.normals.size(), 4u);
    for (size_t v = 0; v < 4; ++v) {
        // Exact: copied values, no arithmetic.
        EXPECT_EQ(mesh.positions[v], vertices[v].position);
        EXPECT_EQ(mesh.normals[v], vertices[v].normal);
    }
}

TEST_F(GltfLoader, StripsFansUvsAndColours) {
    GltfBuilder b;
    const int positions = b.addVec3(GltfBuilder::quadPositions());
    const std::vector<vec2> uvs{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const int uv = b.addAccessor(b.addView(uvs.data(), uvs.size() * sizeof(vec2)), kFloat, 4, "VEC2");
    const std::vector<uint8_t> rgba{255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 51, 102, 153, 0};
    const int color = b.addAccessor(b.addView(rgba.data(), rgba.size()), kByte, 4, "VEC4", 0, true);
    json attributes = {{"POSITION", positions}, {"TEXCOORD_0", uv}, {"COLOR_0", color}};
    b.addNode({{"mesh", b.addMesh({{"attributes", attributes}, {"mode", 5}})}});  // strip 0 1 2 3
    b.addNode({{"mesh", b.addMesh({{"attributes", attributes}, {"mode", 6}})}});  // fan 0 1 2 3
    b.addNode({{"mesh", b.addMesh({{"attributes", attributes}, {"mode", 1}})}});  // lines: skipped
    b.addNode({{"mesh", b.addMesh({{"attributes", attributes}, {"mode", 0}})}});  // points: skipped
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "modes.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 2u);
    // glTF 2.0 §3.7.2.1: strip p_i = (v_i, v_{i+1+i%2}, v_{i+2−i%2}); fan p_i = (v_{i+1}, v_{i+2}, v_0).
    EXPECT_EQ(scene_.meshes[0].indices, (std::vector<uint32_t>{0, 1, 2, 1, 3, 2}));
    EXPECT_EQ(scene_.meshes[1].indices, (std::vector<uint32_t>{1, 2, 0, 2, 3, 0}));
    const Mesh& mesh = scene_.meshes[0];
    EXPECT_EQ(mesh.uvs, uvs);
    ASSERT_EQ(mesh.colors.size(), 4u);
    // 1e-6: one float division by 255.
    EXPECT_VEC3_NEAR(mesh.colors[0], vec3(1, 0, 0), 1e-6f);
    EXPECT_VEC3_NEAR(mesh.colors[3], vec3(0.2f, 0.4f, 0.6f), 1e-6f);
    const auto warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 1u) << "one warning for both skipped primitives";
    EXPECT_NE(warnings[0].find("POINTS/LINES"), std::string::npos);
}

TEST_F(GltfLoader, InstancesAndNoScenes) {
    GltfBuilder b;
    const int mesh = b.addQuadMesh();
    const int child = b.addNode({{"mesh", mesh}, {"translation", {0, 0, 5}}}, false);
    b.addNode({{"mesh", mesh}, {"children", {child}}});
    b.doc.erase("scenes");
    b.doc.erase("scene");
    // Without scenes every node that is nobody's child is a root: node 1, which holds node 0.
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "instances.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 2u);
    EXPECT_EQ(triangles(), 4u);
    const Bounds world = bounds();
    EXPECT_EQ(world.min.z, 0.0f);  // exact: translations of whole numbers
    EXPECT_EQ(world.max.z, 5.0f);
}

TEST_F(GltfLoader, SparseAccessorSubstitutes) {
    GltfBuilder b;
    const int base = b.addVec3(GltfBuilder::quadPositions());
    const std::vector<uint8_t> which{2};
    const std::vector<vec3> values{{2, 2, 0}};
    const int whichView = b.addView(which.data(), which.size());
    const int valuesView = b.addView(values.data(), sizeof(vec3));
    b.doc["accessors"][size_t(base)]["sparse"] = {
            {"count", 1},
            {"indices", {{"bufferView", whichView}, {"componentType", kByte}}},
            {"values", {{"bufferView", valuesView}}}};
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", base}}},
                                   {"indices", b.addIndices<uint8_t>({0, 1, 2, 0, 2, 3}, kByte)}})}});
    ASSERT_TRUE(load(b.writeGlb(dir_, "sparse.glb")).ok());
    // Exact: copied values.
    EXPECT_EQ(scene_.meshes.at(0).positions, (std::vector<vec3>{{0, 0, 0}, {1, 0, 0}, {2, 2, 0}, {0, 1, 0}}));
}

// ---- materials ----------------------------------------------------------------------------------

TEST_F(GltfLoader, MetallicRoughnessConversion) {
    GltfBuilder b;
    const vec3 base(0.5f, 0.25f, 1.0f);
    b.doc["materials"] =
            json::array({{{"name", "dielectric"},
                          {"pbrMetallicRoughness",
                           {{"baseColorFactor", {base.x, base.y, base.z, 1}},
                            {"metallicFactor", 0},
                            {"roughnessFactor", 0.5}}}},
                         {{"name", "metal"},
                          {"pbrMetallicRoughness",
                           {{"baseColorFactor", {base.x, base.y, base.z, 1}}, {"metallicFactor", 1}}}}});
    b.addNode({{"mesh", b.addQuadMesh(0)}});
    b.addNode({{"mesh", b.addQuadMesh(1)}});
    scene_.materials.emplace_back();  // an earlier file's material: indices must be offset
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "pbr.gltf")).ok());
    ASSERT_EQ(scene_.materials.size(), 3u) << "no default material: every primitive has one";
    EXPECT_EQ(scene_.meshes[0].materialIds[0], 1u);
    EXPECT_EQ(scene_.meshes[1].materialIds[0], 2u);

    const Material& dielectric = scene_.materials[1];
    const Material& metal = scene_.materials[2];
    EXPECT_EQ(dielectric.name, "pbr.gltf:dielectric");
    EXPECT_TRUE(dielectric.metallicWorkflow);
    // 1e-6: factors pass through double → float; mix() adds one rounding.
    EXPECT_VEC3_NEAR(dielectric.albedo, base, 1e-6f);  // albedo holds the base colour
    EXPECT_VEC3_NEAR(dielectric.specular, vec3(0.04f), 1e-6f);
    EXPECT_NEAR(dielectric.metallic, 0.0f, 1e-6f);
    EXPECT_NEAR(dielectric.roughness, 0.5f, 1e-6f);
    EXPECT_FLOAT_EQ(dielectric.exponent, exponentFromRoughness(0.5f));  // same function, same input
    EXPECT_VEC3_NEAR(metal.albedo, base, 1e-6f);
    EXPECT_VEC3_NEAR(metal.specular, base, 1e-6f);  // mix(0.04, base, 1) = base
    EXPECT_NEAR(metal.roughness, 1.0f, 1e-6f);      // glTF default
    EXPECT_FLOAT_EQ(metal.exponent, exponentFromRoughness(1.0f));
    EXPECT_FALSE(metal.alphaMask);
    EXPECT_EQ(metal.albedoTexture, -1);
}

TEST_F(GltfLoader, AlphaModesAndEmission) {
    GltfBuilder b;
    b.doc["extensionsUsed"] = {"KHR_materials_emissive_strength"};
    b.doc["materials"] =
            json::array({{{"name", "cutout"},
                          {"alphaMode", "MASK"},
                          {"alphaCutoff", 0.3},
                          {"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 0.7}}}}},
                         {{"name", "defaultCutoff"}, {"alphaMode", "MASK"}},
                         {{"name", "glass"}, {"alphaMode", "BLEND"}},
                         {{"name", "lamp"},
                          {"emissiveFactor", {1, 0.5, 0.25}},
                          {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4}}}}}}});
    for (int m = 0; m < 4; ++m) b.addNode({{"mesh", b.addQuadMesh(m)}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "alpha.gltf")).ok());
    ASSERT_EQ(scene_.materials.size(), 4u);
    const Material& cutout = scene_.materials[0];
    EXPECT_TRUE(cutout.alphaMask);
    // 1e-6: double → float.
    EXPECT_NEAR(cutout.alphaCutoff, 0.3f, 1e-6f);
    EXPECT_NEAR(cutout.alphaFactor, 0.7f, 1e-6f);
    EXPECT_EQ(cutout.alphaChannel, 3);
    EXPECT_TRUE(scene_.materials[1].alphaMask);
    EXPECT_EQ(scene_.materials[1].alphaCutoff, 0.5f);  // exact: the glTF default
    EXPECT_TRUE(scene_.materials[2].alphaMask) << "BLEND is treated as MASK";
    EXPECT_EQ(scene_.materials[2].alphaCutoff, 0.5f);
    // 1e-6: products of exactly representable values, kept for the double → float step.
    EXPECT_VEC3_NEAR(scene_.materials[3].emission, vec3(4, 2, 1), 1e-6f);
    EXPECT_VEC3_NEAR(scene_.materials[0].emission, vec3(0), 0.0f);
    const auto warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("BLEND"), std::string::npos);
}

TEST_F(GltfLoader, EmbeddedPngTexture) {
    // 2×2 RGBA, distinct texels, top row first.
    const std::vector<uint8_t> pixels{255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0, 10, 20, 30, 40};
    const std::vector<uint8_t> png = encodePng(2, 2, 4, pixels);
    ASSERT_FALSE(png.empty());
    for (bool glb : {false, true}) {
        SCOPED_TRACE(glb ? "glb, image in a bufferView" : "gltf, image as a data URI");
        scene_ = Scene{};
        GltfBuilder b;
        if (glb)
            b.doc["images"] = json::array(
                    {{{"bufferView", b.addView(png.data(), png.size())}, {"mimeType", "image/png"}}});
        else
            b.doc["images"] = json::array({{{"uri", "data:image/png;base64," + base64(png)}}});
        b.doc["textures"] = json::array({{{"source", 0}}});
        // One image as colour (sRGB) and as data (linear) twice: two textures, not three.
        b.doc["materials"] = json::array(
                {{{"pbrMetallicRoughness",
                   {{"baseColorTexture", {{"index", 0}}}, {"metallicRoughnessTexture", {{"index", 0}}}}},
                  {"normalTexture", {{"index", 0}, {"scale", 0.5}}},
                  {"alphaMode", "MASK"}}});
        b.addNode({{"mesh", b.addQuadMesh(0)}});
        ASSERT_TRUE(glb ? load(b.writeGlb(dir_, "tex.glb")).ok()
                        : load(b.writeEmbedded(dir_, "tex.gltf")).ok());
        ASSERT_EQ(scene_.materials.size(), 1u);
        const Material& m = scene_.materials[0];
        ASSERT_GE(m.albedoTexture, 0);
        ASSERT_GE(m.metallicRoughnessTexture, 0);
        EXPECT_NE(m.albedoTexture, m.metallicRoughnessTexture);
        EXPECT_EQ(m.normalTexture, m.metallicRoughnessTexture);
        EXPECT_EQ(m.alphaTexture, m.albedoTexture);
        EXPECT_EQ(m.normalScale, 0.5f);  // exact: 0.5 is representable
        ASSERT_EQ(scene_.textures.size(), 2u);
        const Texture& colour = scene_.textures[size_t(m.albedoTexture)];
        EXPECT_TRUE(colour.srgb);
        EXPECT_FALSE(scene_.textures[size_t(m.metallicRoughnessTexture)].srgb);
        EXPECT_EQ(colour.width(), 2);
        EXPECT_EQ(colour.height(), 2);
        // Exact: PNG is lossless and level 0 holds the decoded bytes.
        EXPECT_EQ(colour.levels.at(0).rgba, pixels);
        EXPECT_TRUE(takeWarnings().empty());
    }
}

TEST_F(GltfLoader, MissingImageWarnsOnceAndFallsBack) {
    GltfBuilder b;
    b.doc["images"] = json::array({{{"uri", "missing.png"}}, {{"uri", "data:image/png;base64,AAAAAAAA"}}});
    b.doc["textures"] = json::array({{{"source", 0}}, {{"source", 1}}});
    b.doc["materials"] =
            json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}},
                         {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 1}}}}}},
                         {{"name", "secondSet"}, {"emissiveTexture", {{"index", 0}, {"texCoord", 1}}}}});
    b.addNode({{"mesh", b.addQuadMesh(0)}});
    b.addNode({{"mesh", b.addQuadMesh(1)}});
    b.addNode({{"mesh", b.addQuadMesh(2)}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "missing.gltf")).ok());
    EXPECT_EQ(triangles(), 6u);
    ASSERT_EQ(scene_.materials.size(), 3u);
    EXPECT_EQ(scene_.materials[0].albedoTexture, -1);
    EXPECT_EQ(scene_.materials[1].albedoTexture, -1) << "undecodable bytes: constant factor too";
    EXPECT_EQ(scene_.materials[2].emissionTexture, -1) << "only TEXCOORD_0 is supported";
    EXPECT_TRUE(scene_.textures.empty());
    const auto warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 3u) << "one per unreadable image, one for the TEXCOORD_1 texture";
    auto said = [&](const std::string& text) {
        return std::count_if(warnings.begin(), warnings.end(),
                             [&](const std::string& w) { return w.find(text) != std::string::npos; });
    };
    EXPECT_EQ(said("image 0 'missing.png' cannot be read"), 1);
    EXPECT_EQ(said("image 1 'data URI' cannot be read"), 1);
    EXPECT_EQ(said("TEXCOORD_1"), 1);
}

// ---- lights and camera --------------------------------------------------------------------------

TEST_F(GltfLoader, PunctualLightsAndCamera) {
    GltfBuilder b;
    b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
    b.doc["extensions"]["KHR_lights_punctual"]["lights"] =
            json::array({{{"type", "point"}, {"color", {1, 0.5, 0}}, {"intensity", 683}, {"range", 10}},
                         {{"type", "spot"},
                          {"intensity", 1366},
                          {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.4}}}},
                         {{"type", "directional"}, {"intensity", 68.3}}});
    b.doc["cameras"] =
            json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}}});
    const float h = std::sqrt(0.5f);
    b.addNode({{"mesh", b.addQuadMesh()}});
    b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}, {"translation", {1, 2, 3}}});
    // Spot at the origin, rotated −90° about X: −Z turns to −Y (pointing down).
    b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}, {"rotation", {-h, 0, 0, h}}});
    b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
    // Camera at (0, 1, 5) rotated +90° about Y: looks along −X, up stays +Y.
    b.addNode({{"camera", 0}, {"translation", {0, 1, 5}}, {"rotation", {0, h, 0, h}}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "lights.gltf")).ok());

    ASSERT_TRUE(scene_.hasLights);
    ASSERT_EQ(scene_.lights.size(), 3u);
    const Light& point = scene_.lights[0];
    EXPECT_EQ(point.type, LightType::Point);
    // 1e-6: one division by 683 in float.
    EXPECT_VEC3_NEAR(point.intensity, vec3(1, 0.5f, 0), 1e-6f);
    EXPECT_VEC3_NEAR(point.position, vec3(1, 2, 3), 0.0f);  // exact: whole-number translation
    const Light& spot = scene_.lights[1];
    EXPECT_EQ(spot.type, LightType::Spot);
    EXPECT_VEC3_NEAR(spot.intensity, vec3(2), 1e-6f);  // colour defaults to white
    // 1e-6: float cosines of double angles; the rotation from a rounded sin/cos 45°.
    EXPECT_NEAR(spot.cosInner, std::cos(0.2f), 1e-6f);
    EXPECT_NEAR(spot.cosOuter, std::cos(0.4f), 1e-6f);
    EXPECT_VEC3_NEAR(spot.direction, vec3(0, -1, 0), 1e-6f);
    const Light& sun = scene_.lights[2];
    EXPECT_EQ(sun.type, LightType::Directional);
    EXPECT_VEC3_NEAR(sun.irradiance, vec3(0.1f), 1e-6f);    // 68.3 lx / 683
    EXPECT_VEC3_NEAR(sun.direction, vec3(0, 0, -1), 0.0f);  // exact: identity node
    const auto warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("range"), std::string::npos);

    ASSERT_TRUE(scene_.hasCamera);
    // 1e-5: the rotation matrix from a rounded sin/cos 45°, applied at unit distance.
    EXPECT_VEC3_NEAR(scene_.camera.position, vec3(0, 1, 5), 1e-5f);
    EXPECT_VEC3_NEAR(scene_.camera.target, vec3(-1, 1, 5), 1e-5f);
    EXPECT_VEC3_NEAR(scene_.camera.up, vec3(0, 1, 0), 1e-5f);
    // 1e-4 degrees: float conversion of 0.5 rad (28.6479°).
    EXPECT_NEAR(scene_.camera.fovYDeg, 0.5f * 180.0f / kPi, 1e-4f);
}

TEST_F(GltfLoader, KeepsTheScenesOwnLightsAndCamera) {
    GltfBuilder b;
    b.doc["extensions"]["KHR_lights_punctual"]["lights"] = json::array({{{"type", "point"}}});
    b.doc["cameras"] =
            json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}}});
    b.addNode({{"mesh", b.addQuadMesh()}});
    b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}, {"camera", 0}});
    scene_.hasLights = true;
    scene_.hasCamera = true;
    const Camera before = scene_.camera;
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "keep.gltf")).ok());
    EXPECT_TRUE(scene_.lights.empty());
    EXPECT_EQ(scene_.camera.fovYDeg, before.fovYDeg);
}

// ---- errors -------------------------------------------------------------------------------------

TEST_F(GltfLoader, MissingFile) {
    const std::string message = loadError((dir_ / "nothere.gltf").string());
    EXPECT_NE(message.find("cannot open"), std::string::npos) << message;
}

TEST_F(GltfLoader, MissingBin) {
    GltfBuilder b;
    b.addNode({{"mesh", b.addQuadMesh()}});
    const std::string path = b.writeWithBin(dir_, "nobin.gltf");
    fs::remove(dir_ / "nobin.bin");
    const std::string message = loadError(path);
    EXPECT_NE(message.find("nobin.bin"), std::string::npos)
            << "tinygltf's text names the buffer: " << message;
}

TEST_F(GltfLoader, TruncatedJsonAndGlb) {
    GltfBuilder b;
    b.addNode({{"mesh", b.addQuadMesh()}});
    const std::string text = b.doc.dump();
    loadError(GltfBuilder::writeText(dir_ / "truncated.gltf", text.substr(0, text.size() / 2)));

    const std::string glb = b.writeGlb(dir_, "truncated.glb");
    fs::resize_file(glb, fs::file_size(glb) - 20);
    loadError(glb);
    loadError(GltfBuilder::writeText(dir_ / "empty.gltf", ""));
}

TEST_F(GltfLoader, IndexOutOfRange) {
    GltfBuilder b;
    const int positions = b.addVec3(GltfBuilder::quadPositions());
    const int indices = b.addIndices<uint16_t>({0, 1, 2, 0, 2, 7}, kShort);
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", positions}}}, {"indices", indices}})}});
    const std::string message = loadError(b.writeEmbedded(dir_, "badindex.gltf"));
    EXPECT_NE(message.find("accessor 1"), std::string::npos) << message;
    EXPECT_NE(message.find("index 7"), std::string::npos) << message;
}

TEST_F(GltfLoader, AccessorTypeMismatch) {
    GltfBuilder b;
    const std::vector<uint16_t> shorts(12, 0);
    const int positions = b.addAccessor(b.addView(shorts.data(), shorts.size() * 2), kShort, 4, "VEC3");
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", positions}}}})}});
    const std::string message = loadError(b.writeEmbedded(dir_, "badtype.gltf"));
    EXPECT_NE(message.find("accessor 0 (POSITION of mesh 0 primitive 0): expected FLOAT VEC3, got "
                           "UNSIGNED_SHORT VEC3"),
              std::string::npos)
            << message;
}

TEST_F(GltfLoader, AccessorOutsideItsBuffer) {
    GltfBuilder b;
    const std::vector<vec3> positions = GltfBuilder::quadPositions();
    const int view = b.addView(positions.data(), positions.size() * sizeof(vec3));
    // Five elements in a view of four.
    const int accessor = b.addAccessor(view, kFloat, 5, "VEC3");
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", accessor}}}})}});
    const std::string message = loadError(b.writeEmbedded(dir_, "overrun.gltf"));
    EXPECT_NE(message.find("accessor 0"), std::string::npos) << message;

    // A view that claims more bytes than its buffer holds.
    b.doc["accessors"][0]["count"] = 4;
    b.doc["bufferViews"][0]["byteLength"] = 4096;
    const std::string message2 = loadError(b.writeGlb(dir_, "bigview.glb"));
    EXPECT_NE(message2.find("bufferView 0"), std::string::npos) << message2;
}

TEST_F(GltfLoader, NanPosition) {
    GltfBuilder b;
    std::vector<vec3> positions = GltfBuilder::quadPositions();
    positions[2].y = std::numeric_limits<float>::quiet_NaN();
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", b.addVec3(positions)}}},
                                   {"indices", b.addIndices<uint8_t>({0, 1, 2, 0, 2, 3}, kByte)}})}});
    const std::string message = loadError(b.writeEmbedded(dir_, "nan.gltf"));
    EXPECT_NE(message.find("mesh 0 primitive 0"), std::string::npos) << message;
    EXPECT_NE(message.find("vertex 2"), std::string::npos) << message;
}

TEST_F(GltfLoader, NodeCycleAndDepth) {
    GltfBuilder b;
    const int mesh = b.addQuadMesh();
    b.addNode({{"mesh", mesh}, {"children", {1}}});
    b.addNode({{"children", {0}}}, false);
    const std::string message = loadError(b.writeEmbedded(dir_, "cycle.gltf"));
    EXPECT_NE(message.find("node 0"), std::string::npos) << message;
    EXPECT_NE(message.find("cycle"), std::string::npos) << message;

    // A chain of 1002 nodes: deeper than the 1000 levels allowed.
    GltfBuilder deep;
    const int quad = deep.addQuadMesh();
    for (int i = 0; i < 1002; ++i) {
        json node = {{"mesh", quad}};
        if (i + 1 < 1002) node["children"] = {i + 1};
        deep.addNode(node, i == 0);
    }
    const std::string message2 = loadError(deep.writeEmbedded(dir_, "deep.gltf"));
    EXPECT_NE(message2.find("node 1001"), std::string::npos) << message2;
}

// ---- animations ---------------------------------------------------------------------------------

/// Where object point p of an animated mesh is at time t.
vec3 worldAt(const Mesh& mesh, float t, vec3 p) {
    return vec3(animatedWorldFromObject(mesh.placement, *mesh.animation, t) * vec4(p, 1.0f));
}

// A quaternion (x, y, z, w) for a rotation of `deg` about +Y.
std::vector<float> yRotation(float deg) {
    const float h = glm::radians(deg) / 2.0f;
    return {0.0f, std::sin(h), 0.0f, std::cos(h)};
}

// p rotated by `deg` about +Y (right-handed: +X towards −Z), in double precision.
glm::dvec3 rotateY(double deg, glm::dvec3 p) {
    const double r = glm::radians(deg), c = std::cos(r), s = std::sin(r);
    return {c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
}

TEST_F(GltfLoader, TranslationIsPlayedLinearlyAndClamped) {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}, {"translation", {9, 9, 9}}});
    // Keys at 1 s and 3 s: (0, 0, 0) → (4, 2, −2).
    b.animate(node, "translation", {1.0f, 3.0f}, {0, 0, 0, 4, 2, -2});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "move.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 1u);
    const Mesh& mesh = scene_.meshes[0];
    EXPECT_TRUE(mesh.dynamic);
    ASSERT_NE(mesh.animation, nullptr);
    EXPECT_FALSE(mesh.animation->loop) << "glTF animations do not loop";
    // A linear translation of one node is reproduced by its two keyframes alone.
    EXPECT_EQ(mesh.animation->keys.size(), 2u);
    const vec3 corner(1, 1, 0);
    // At the key times exactly the keyframe values (small integers: exact in float).
    EXPECT_EQ(worldAt(mesh, 1.0f, corner), vec3(1, 1, 0));
    EXPECT_EQ(worldAt(mesh, 3.0f, corner), vec3(5, 3, -2));
    // In between the lerp; 1e-5 m: float rounding of the interpolation at magnitudes ≤ 5.
    EXPECT_VEC3_NEAR(worldAt(mesh, 2.0f, corner), vec3(3, 2, -1), 1e-5f);
    EXPECT_VEC3_NEAR(worldAt(mesh, 1.5f, corner), vec3(2, 1.5f, -0.5f), 1e-5f);
    // Clamped outside the keys (the node's own translation is replaced by the channel).
    EXPECT_EQ(worldAt(mesh, 0.0f, corner), vec3(1, 1, 0));
    EXPECT_EQ(worldAt(mesh, 10.0f, corner), vec3(5, 3, -2));
    // Loaded at its pose at t = 0, as a single frame is rendered.
    EXPECT_EQ(vec3(mesh.worldFromObject * vec4(corner, 1.0f)), vec3(1, 1, 0));
    EXPECT_TRUE(takeWarnings().empty());
}

TEST_F(GltfLoader, RotationIsSlerpedTheShortWay) {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}});
    std::vector<float> q = yRotation(0.0f);
    for (float v : yRotation(90.0f)) q.push_back(v);
    b.animate(node, "rotation", {0.0f, 1.0f}, q);
    // The same two orientations with the second quaternion negated (dot < 0): the spec's slerp
    // still takes the 90° arc, not the 270° one.
    const int flipped = b.addNode({{"mesh", b.addQuadMesh()}});
    std::vector<float> qn = yRotation(0.0f);
    for (float v : yRotation(90.0f)) qn.push_back(-v);
    b.animate(flipped, "rotation", {0.0f, 1.0f}, qn);
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "spin.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 2u);
    for (const Mesh& mesh : scene_.meshes) {
        ASSERT_NE(mesh.animation, nullptr);
        // 1e-4: float sines and cosines, the quaternion ↔ matrix conversions and the polar split
        // of the interpolation, at unit magnitude.
        for (const float t : {0.0f, 0.25f, 0.5f, 0.8f, 1.0f})
            EXPECT_VEC3_NEAR(worldAt(mesh, t, vec3(1, 0, 0)), vec3(rotateY(90.0 * t, glm::dvec3(1, 0, 0))),
                             1e-4f);
        // A rotation of one node is reproduced by its keyframes alone.
        EXPECT_EQ(mesh.animation->keys.size(), 2u);
    }
}

TEST_F(GltfLoader, ParentRotationMovesTheOffsetChild) {
    GltfBuilder b;
    // Child: 2 m along +X from its parent, scaled by ½, holding the unit quad.
    const int child = b.addNode(
            {{"mesh", b.addQuadMesh()}, {"translation", {2, 0, 0}}, {"scale", {0.5, 0.5, 0.5}}}, false);
    // Parent: turns about +Y by 90° per second for 2 s (3 keys) while rising 1 m.
    const int parent = b.addNode({{"children", {child}}});
    std::vector<float> q;
    for (const float deg : {0.0f, 90.0f, 180.0f})
        for (float v : yRotation(deg)) q.push_back(v);
    b.animate(parent, "rotation", {0.0f, 1.0f, 2.0f}, q);
    b.animate(parent, "translation", {0.0f, 2.0f}, {0, 0, 0, 0, 1, 0});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "orbit.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 1u);
    const Mesh& mesh = scene_.meshes[0];
    EXPECT_TRUE(mesh.dynamic);
    ASSERT_NE(mesh.animation, nullptr);
    // The child's corners move on circles: resampled, yet far from one key per frame of 240 Hz.
    EXPECT_GT(mesh.animation->keys.size(), 3u);
    EXPECT_LT(mesh.animation->keys.size(), 481u);
    // Exact: parent T(t)·R(t) applied to the child's T·S, in double precision. The loader
    // resamples until the chord error is below 1e-4 of the reach (≤ 2.6 m here) at ¼, ½, ¾ of
    // every interval; 1e-3 m leaves room for the error between those points.
    auto exact = [](double t, vec3 p) {
        const double c = std::clamp(t, 0.0, 2.0);
        const glm::dvec3 local = glm::dvec3(2, 0, 0) + 0.5 * glm::dvec3(p);
        return vec3(rotateY(90.0 * c, local) + glm::dvec3(0, c / 2.0, 0));
    };
    double worst = 0.0;
    for (int i = -2; i <= 90; ++i) {
        const float t = float(i) / 40.0f;
        for (const vec3 p : GltfBuilder::quadPositions()) {
            const vec3 got = worldAt(mesh, t, p);
            EXPECT_VEC3_NEAR(got, exact(t, p), 1e-3f);
            worst = std::max(worst, double(glm::length(got - exact(t, p))));
        }
    }
    // At the keyframe times exactly the product of the key values (1e-5: float rounding).
    for (const float t : {0.0f, 1.0f, 2.0f})
        for (const vec3 p : GltfBuilder::quadPositions())
            EXPECT_VEC3_NEAR(worldAt(mesh, t, p), exact(t, p), 1e-5f);
    RecordProperty("worst_error_m", std::to_string(worst));
    RecordProperty("keys", int(mesh.animation->keys.size()));

    // The voxel region's bounds cover every instant (to the same tolerance).
    Scene scene;
    scene.meshes = scene_.meshes;
    const Bounds all = animatedWorldBounds(scene);
    for (int i = 0; i <= 200; ++i)
        for (const vec3 p : GltfBuilder::quadPositions()) {
            const vec3 e = exact(i / 100.0, p);
            for (int a = 0; a < 3; ++a) {
                EXPECT_GE(e[a], all.min[a] - 1e-3f);
                EXPECT_LE(e[a], all.max[a] + 1e-3f);
            }
        }
}

TEST_F(GltfLoader, StepHoldsEachValueUntilTheNextKey) {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}});
    b.animate(node, "translation", {0.0f, 1.0f, 2.0f}, {0, 0, 0, 1, 0, 0, 3, 0, 0}, "STEP");
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "step.gltf")).ok());
    const Mesh& mesh = scene_.meshes.at(0);
    ASSERT_NE(mesh.animation, nullptr);
    // Exact: a held value is a key's matrix (or the same matrix twice, interpolated).
    EXPECT_EQ(worldAt(mesh, 0.0f, vec3(0)), vec3(0, 0, 0));
    EXPECT_EQ(worldAt(mesh, 0.5f, vec3(0)), vec3(0, 0, 0));
    EXPECT_EQ(worldAt(mesh, 0.999f, vec3(0)), vec3(0, 0, 0));
    EXPECT_EQ(worldAt(mesh, 1.0f, vec3(0)), vec3(1, 0, 0));
    EXPECT_EQ(worldAt(mesh, 1.7f, vec3(0)), vec3(1, 0, 0));
    EXPECT_EQ(worldAt(mesh, 2.0f, vec3(0)), vec3(3, 0, 0));
    EXPECT_EQ(worldAt(mesh, 5.0f, vec3(0)), vec3(3, 0, 0));
}

TEST_F(GltfLoader, CubicSplineFollowsTheHermiteCurve) {
    GltfBuilder b;
    // Keys (0, 0, 0) at 0 s and (1, 2, 0) at 2 s; per key: in-tangent, value, out-tangent.
    const int flat = b.addNode({{"mesh", b.addQuadMesh()}});
    b.animate(flat, "translation", {0.0f, 2.0f}, {0, 0, 0, 0, 0, 0, 0, 0, 0, /**/ 0, 0, 0, 1, 2, 0, 0, 0, 0},
              "CUBICSPLINE");
    // The same with an out-tangent of (1, 0, 0) m/s at the first key.
    const int bent = b.addNode({{"mesh", b.addQuadMesh()}});
    b.animate(bent, "translation", {0.0f, 2.0f}, {9, 9, 9, 0, 0, 0, 1, 0, 0, /**/ 0, 0, 0, 1, 2, 0, 9, 9, 9},
              "CUBICSPLINE");
    // A rotation spline from 0° to 90° about +Y with zero tangents, normalized after interpolating.
    const int turn = b.addNode({{"mesh", b.addQuadMesh()}});
    std::vector<float> q(4, 0.0f);
    for (float v : yRotation(0.0f)) q.push_back(v);
    q.insert(q.end(), 8, 0.0f);
    for (float v : yRotation(90.0f)) q.push_back(v);
    q.insert(q.end(), 4, 0.0f);
    b.animate(turn, "rotation", {0.0f, 1.0f}, q, "CUBICSPLINE");
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "spline.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 3u);
    const Mesh &m0 = scene_.meshes[0], &m1 = scene_.meshes[1], &m2 = scene_.meshes[2];
    // Hermite: p(s) = h00·v0 + td·h10·b0 + h01·v1 + td·h11·a1, s = t / td, td = 2 s.
    auto hermite = [](double s, glm::dvec3 b0) {
        const double h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s;
        return vec3(2.0 * h10 * b0 + h01 * glm::dvec3(1, 2, 0));
    };
    // The middle (t = 1 s) is where the resampling bisects first: a key, exact to float rounding
    // (1e-5 m). Zero tangents there give ½(v0 + v1).
    EXPECT_VEC3_NEAR(worldAt(m0, 1.0f, vec3(0)), vec3(0.5f, 1.0f, 0.0f), 1e-5f);
    EXPECT_VEC3_NEAR(worldAt(m1, 1.0f, vec3(0)), hermite(0.5, glm::dvec3(1, 0, 0)), 1e-5f);
    // Elsewhere the resampled curve: within 1e-4 of the reach (≤ 3.2 m) at the points the loader
    // checks, 1e-3 m in between.
    for (int i = 0; i <= 40; ++i) {
        const double t = i / 20.0;
        EXPECT_VEC3_NEAR(worldAt(m0, float(t), vec3(0)), hermite(t / 2.0, glm::dvec3(0)), 1e-3f);
        EXPECT_VEC3_NEAR(worldAt(m1, float(t), vec3(0)), hermite(t / 2.0, glm::dvec3(1, 0, 0)), 1e-3f);
    }
    EXPECT_EQ(worldAt(m1, 2.0f, vec3(0)), vec3(1, 2, 0)) << "the last key's value as is";
    // Rotation: at s = ½ the spline is ½(q0 + q1), normalized: the 45° orientation (1e-4: float
    // trigonometry and the polar split at unit magnitude), and the matrix stays a rotation.
    EXPECT_VEC3_NEAR(worldAt(m2, 0.5f, vec3(1, 0, 0)), vec3(rotateY(45.0, glm::dvec3(1, 0, 0))), 1e-4f);
    const mat4 w = animatedWorldFromObject(m2.placement, *m2.animation, 0.3f);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(glm::length(vec3(w[c])), 1.0f, 1e-4f);
}

TEST_F(GltfLoader, NormalizedIntegerRotations) {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}});
    // BYTE normalized: (0, 0, 0, 127) = identity, (0, 127, 0, 0) = 180° about +Y.
    const std::vector<int8_t> q{0, 0, 0, 127, 0, 127, 0, 0};
    const int output = b.addAccessor(b.addView(q.data(), q.size()), 5120, 2, "VEC4", 0, true);
    const int input = b.addFloats({0.0f, 1.0f}, "SCALAR");
    b.doc["animations"] = json::array(
            {{{"samplers", {{{"input", input}, {"output", output}, {"interpolation", "STEP"}}}},
              {"channels", {{{"sampler", 0}, {"target", {{"node", node}, {"path", "rotation"}}}}}}}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "bytes.gltf")).ok());
    // 1e-6: 127/127 is exactly 1; the rest is float rounding of the matrix.
    EXPECT_VEC3_NEAR(worldAt(scene_.meshes.at(0), 1.0f, vec3(1, 0, 0)), vec3(-1, 0, 0), 1e-6f);
    EXPECT_VEC3_NEAR(worldAt(scene_.meshes.at(0), 0.5f, vec3(1, 0, 0)), vec3(1, 0, 0), 1e-6f);
}

TEST_F(GltfLoader, SceneFileTransformAppliesOnTopOfTheAnimation) {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}});
    b.animate(node, "translation", {0.0f, 1.0f}, {0, 0, 0, 2, 0, 0});
    // A sibling without channels stays static.
    b.addNode({{"mesh", b.addQuadMesh()}, {"translation", {0, 5, 0}}});
    b.writeEmbedded(dir_, "anim.gltf");
    // A scene file: 90° about +Y, then up 1 m.
    const fs::path scenePath = dir_ / "scene.json";
    const std::string text =
            R"({"meshes": [{"file": "anim.gltf", "translate": [0, 1, 0], "rotate_deg": [0, 90, 0]}]})";
    GltfBuilder::writeText(scenePath, text);
    Result<Scene> scene = parseSceneJson(text, scenePath.string());
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    ASSERT_EQ(scene->meshes.size(), 2u);
    const Mesh& moving = scene->meshes[0];
    const Mesh& still = scene->meshes[1];
    EXPECT_TRUE(moving.dynamic) << "animated by its file: dynamic without \"dynamic\": true";
    EXPECT_FALSE(still.dynamic);
    EXPECT_EQ(still.animation, nullptr);
    // world = sceneTRS · glTF(t): the file's +X motion becomes −Z. Exact in float: quarter turns
    // and small integers.
    for (const float t : {0.0f, 0.5f, 1.0f}) {
        const vec3 p = worldAt(moving, t, vec3(1, 0, 0));
        EXPECT_VEC3_NEAR(p, vec3(0, 1, -(1.0f + 2.0f * t)), 1e-6f);
    }
    Scene now = *scene;
    applyAnimation(*scene, 0.5f, now);
    EXPECT_VEC3_NEAR(vec3(now.meshes[0].worldFromObject * vec4(1, 0, 0, 1)), vec3(0, 1, -2), 1e-6f);
    EXPECT_VEC3_NEAR(vec3(still.worldFromObject * vec4(1, 0, 0, 1)), vec3(0, 6, -1), 1e-6f);

    // A scene-file animation replaces the file's: the file is posed at t = 0 (here the origin),
    // and the JSON keys move it (exact: small integers).
    const std::string keyed = R"({"meshes": [{"file": "anim.gltf", "dynamic": true, "animation":
        {"keys": [{"t": 0, "translate": [0, 0, 0]}, {"t": 1, "translate": [0, 3, 0]}]}}]})";
    Result<Scene> withKeys = parseSceneJson(keyed, scenePath.string());
    ASSERT_TRUE(withKeys.ok()) << withKeys.error().message;
    EXPECT_EQ(worldAt(withKeys->meshes.at(0), 1.0f, vec3(0)), vec3(0, 3, 0));

    // Loaded directly with an import transform, it applies on top the same way.
    MeshImport import;
    import.worldFromFile = glm::translate(mat4(1.0f), vec3(0, 0, 10));
    ASSERT_TRUE(load((dir_ / "anim.gltf").string(), import).ok());
    EXPECT_EQ(worldAt(scene_.meshes.at(0), 1.0f, vec3(0)), vec3(2, 0, 10));
}

TEST_F(GltfLoader, AFileWithoutAnimationsIsStatic) {
    GltfBuilder b;
    b.addNode({{"mesh", b.addQuadMesh()}, {"translation", {1, 2, 3}}});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "still.gltf")).ok());
    ASSERT_EQ(scene_.meshes.size(), 1u);
    EXPECT_FALSE(scene_.meshes[0].dynamic);
    EXPECT_EQ(scene_.meshes[0].animation, nullptr);
    EXPECT_EQ(scene_.meshes[0].worldFromObject, glm::translate(mat4(1.0f), vec3(1, 2, 3)));
    EXPECT_FALSE(hasAnimation(scene_));
    EXPECT_TRUE(takeWarnings().empty());
}

TEST_F(GltfLoader, WeightsAndFurtherAnimationsAreIgnoredWithAWarning) {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}});
    b.animate(node, "weights", {0.0f, 1.0f}, {0.0f, 1.0f});
    // Animation 1 moves the node and is malformed (time decreases): neither is looked at.
    b.animate(node, "translation", {1.0f, 0.0f}, {0, 0, 0, 1, 0, 0}, "LINEAR", 1);
    b.animate(node, "scale", {0.0f, 1.0f}, {1, 1, 1, 2, 2, 2}, "LINEAR", 2);
    b.doc["animations"][0]["name"] = "wave";
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "weights.gltf")).ok());
    EXPECT_FALSE(scene_.meshes.at(0).dynamic) << "only weights in animation 0: nothing moves";
    const std::vector<std::string> warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 2u);
    EXPECT_NE(warnings[0].find("3 animations; only animation 0 'wave' is played, the other 2 are ignored"),
              std::string::npos)
            << warnings[0];
    EXPECT_NE(warnings[1].find("morph target weights"), std::string::npos) << warnings[1];
}

TEST_F(GltfLoader, LightsUnderAnimatedNodesTakeTheirPoseAtZero) {
    GltfBuilder b;
    b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
    b.doc["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "point"}, {"intensity", 683.0}}};
    const int lamp = b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}}, false);
    const int node = b.addNode({{"mesh", b.addQuadMesh()}, {"children", {lamp}}, {"translation", {7, 7, 7}}});
    b.animate(node, "translation", {0.0f, 1.0f}, {1, 0, 0, 2, 0, 0});
    ASSERT_TRUE(load(b.writeEmbedded(dir_, "lamp.gltf")).ok());
    ASSERT_EQ(scene_.lights.size(), 1u);
    EXPECT_EQ(scene_.lights[0].position, vec3(1, 0, 0)) << "the animation at t = 0, not the node's (7, 7, 7)";
    const std::vector<std::string> warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("not animated"), std::string::npos) << warnings[0];
}

/// A quad on node 0 with one channel (translation unless `path` says otherwise).
std::string animatedFile(const fs::path& dir, const std::string& name, const std::vector<float>& times,
                         const std::vector<float>& values, const std::string& interpolation = "LINEAR",
                         const std::string& path = "translation") {
    GltfBuilder b;
    const int node = b.addNode({{"mesh", b.addQuadMesh()}});
    b.animate(node, path, times, values, interpolation);
    return b.writeEmbedded(dir, name);
}

TEST_F(GltfLoader, MalformedAnimationsAreErrorsNamingThePlace) {
    auto expectError = [&](const std::string& path, const std::string& expected) {
        const std::string message = loadError(path);
        EXPECT_NE(message.find(expected), std::string::npos)
                << "expected \"" << expected << "\" in: " << message;
    };
    const float nan = std::numeric_limits<float>::quiet_NaN();
    // Accessors: 0 POSITION, 1 indices, 2 input, 3 output.
    expectError(animatedFile(dir_, "repeat.gltf", {0, 1, 1}, std::vector<float>(9, 0.0f)),
                "accessor 2 (input of animation 0 sampler 0): time 2 (1 s) is not greater than time 1 (1 s)");
    expectError(animatedFile(dir_, "back.gltf", {0, 2, 1}, std::vector<float>(9, 0.0f)),
                "accessor 2 (input of animation 0 sampler 0): time 2 (1 s) is not greater than time 1 (2 s)");
    expectError(animatedFile(dir_, "nantime.gltf", {0, nan}, std::vector<float>(6, 0.0f)),
                "accessor 2 (input of animation 0 sampler 0): time 1 is not finite");
    expectError(animatedFile(dir_, "negative.gltf", {-1, 1}, std::vector<float>(6, 0.0f)),
                "accessor 2 (input of animation 0 sampler 0): time 0 is -1 s, before 0");
    expectError(animatedFile(dir_, "count.gltf", {0, 1}, std::vector<float>(9, 0.0f)),
                "accessor 3 (output of animation 0 sampler 0 (translation)): count 3 does not match the 2 "
                "keyframes of accessor 2");
    expectError(animatedFile(dir_, "cubiccount.gltf", {0, 1}, std::vector<float>(6, 0.0f), "CUBICSPLINE"),
                "accessor 3 (output of animation 0 sampler 0 (translation)): count 2 does not match the 2 "
                "keyframes of accessor 2 (3 values each: in-tangent, value, out-tangent for CUBICSPLINE)");
    expectError(animatedFile(dir_, "nanvalue.gltf", {0, 1}, {0, 0, 0, 1, nan, 0}),
                "accessor 3 (output of animation 0 sampler 0 (translation)): element 1 is not finite");
    expectError(
            animatedFile(dir_, "zeroquat.gltf", {0, 1}, {0, 0, 0, 1, 0, 0, 0, 0}, "LINEAR", "rotation"),
            "accessor 3 (output of animation 0 sampler 0 (rotation)): keyframe 1: the rotation quaternion "
            "has zero length");
    expectError(animatedFile(dir_, "interp.gltf", {0, 1}, std::vector<float>(6, 0.0f), "SMOOTH"),
                "animation 0 sampler 0: unknown interpolation 'SMOOTH'");

    // Wrong accessor types: a VEC4 translation, a VEC3 rotation, VEC3 times.
    {
        GltfBuilder b;
        const int node = b.addNode({{"mesh", b.addQuadMesh()}});
        b.animate(node, "translation", {0, 1}, std::vector<float>(6, 0.0f));
        b.doc["accessors"][3]["type"] = "VEC4";
        b.doc["accessors"][3]["count"] = 1;
        expectError(b.writeEmbedded(dir_, "vec4.gltf"),
                    "accessor 3 (output of animation 0 sampler 0 (translation)): expected FLOAT VEC3, got "
                    "FLOAT VEC4");
        b.doc["accessors"][3]["type"] = "VEC3";
        b.doc["accessors"][3]["count"] = 2;
        b.doc["animations"][0]["channels"][0]["target"]["path"] = "rotation";
        expectError(b.writeEmbedded(dir_, "vec3rot.gltf"),
                    "accessor 3 (output of animation 0 sampler 0 (rotation)): expected FLOAT or normalized "
                    "BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT VEC4, got FLOAT VEC3");
        b.doc["animations"][0]["channels"][0]["target"]["path"] = "translation";
        b.doc["animations"][0]["samplers"][0]["input"] = 3;
        expectError(b.writeEmbedded(dir_, "vec3time.gltf"),
                    "accessor 3 (input of animation 0 sampler 0): expected FLOAT SCALAR, got FLOAT VEC3");
        // A channel targeting a node that does not exist, or a sampler that does not.
        b.doc["animations"][0]["samplers"][0]["input"] = 2;
        b.doc["animations"][0]["channels"][0]["target"]["node"] = 7;
        expectError(b.writeEmbedded(dir_, "nonode.gltf"),
                    "animation 0 channel 0: target node 7 does not exist");
        b.doc["animations"][0]["channels"][0]["target"]["node"] = 0;
        b.doc["animations"][0]["channels"][0]["sampler"] = 3;
        expectError(b.writeEmbedded(dir_, "nosampler.gltf"),
                    "animation 0 channel 0: sampler 3 does not exist");
        // The same property animated twice.
        b.doc["animations"][0]["channels"][0]["sampler"] = 0;
        b.doc["animations"][0]["channels"].push_back(b.doc["animations"][0]["channels"][0]);
        expectError(b.writeEmbedded(dir_, "twice.gltf"),
                    "animation 0 channel 1: the translation of node 0 is animated by an earlier channel too");
        // An animated node with a matrix.
        b.doc["animations"][0]["channels"].erase(1);
        b.doc["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
        expectError(b.writeEmbedded(dir_, "matrix.gltf"),
                    "animation 0 channel 0: target node 0 has a matrix");
    }
}

TEST_F(GltfLoader, NoTriangles) {
    GltfBuilder b;
    b.addNode({{"mesh", b.addMesh({{"attributes", {{"POSITION", b.addVec3(GltfBuilder::quadPositions())}}},
                                   {"mode", 0}})}});
    const std::string message = loadError(b.writeEmbedded(dir_, "points.gltf"));
    EXPECT_NE(message.find("points.gltf: no triangles"), std::string::npos) << message;
}

}  // namespace
}  // namespace vct
