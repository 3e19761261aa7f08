#include "support/test_scenes.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>

#include "vct/image/image.h"

namespace vct::test {

void addQuad(Scene& scene, vec3 a, vec3 b, vec3 c, vec3 d, uint32_t material, vec2 uvScale) {
    Mesh m;
    m.name = "quad";
    m.positions = {a, b, c, d};
    m.uvs = {vec2(0.0f, 0.0f), vec2(uvScale.x, 0.0f), uvScale, vec2(0.0f, uvScale.y)};
    m.indices = {0, 1, 2, 0, 2, 3};
    m.materialIds = {material, material};
    scene.meshes.push_back(std::move(m));
}

uint32_t addMovingCube(Scene& s, vec3 centre, float half, vec3 offset, float duration, uint32_t material) {
    auto animation = std::make_shared<Animation>();
    animation->keys = {{.t = 0.0f, .translate = centre}, {.t = duration, .translate = centre + offset}};
    const auto first = uint32_t(s.meshes.size());
    const float h = half;
    const vec3 p[8] = {{-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h},
                       {-h, -h, h},  {h, -h, h},  {h, h, h},  {-h, h, h}};
    const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                             {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}};
    for (const auto& f : faces) addQuad(s, p[f[0]], p[f[1]], p[f[2]], p[f[3]], material);
    for (size_t m = first; m < s.meshes.size(); ++m) {
        s.meshes[m].dynamic = true;
        s.meshes[m].placement.translate = centre;
        s.meshes[m].animation = animation;
        s.meshes[m].worldFromObject = placementMatrix(s.meshes[m].placement);
    }
    return first;
}

Scene makeLitPlane(float rho, float half, float height) {
    Scene s;
    s.materials.push_back(Material{.name = "plane", .albedo = vec3(rho)});
    addQuad(s, vec3(-half, 0, -half), vec3(-half, 0, half), vec3(half, 0, half), vec3(half, 0, -half), 0);
    s.camera = Camera{
            .position = vec3(0, height, 0), .target = vec3(0, 0, 0), .up = vec3(0, 0, -1), .fovYDeg = 1.0f};
    s.hasCamera = true;
    s.hasLights = true;
    s.render.width = 8;
    s.render.height = 8;
    return s;
}

Scene makeFurnaceSphere(float albedo, vec3 emission, int level, float r) {
    // Icosahedron, subdivided; vertices pushed onto the sphere.
    const float t = (1.0f + std::sqrt(5.0f)) * 0.5f;
    std::vector<vec3> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                           {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
    std::vector<uint32_t> f = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                               4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                               6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
    for (vec3& p : v) p = glm::normalize(p);
    for (int l = 0; l < level; ++l) {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const auto key = std::minmax(a, b);
            auto [it, inserted] = mid.try_emplace(key, uint32_t(v.size()));
            if (inserted) v.push_back(glm::normalize(v[a] + v[b]));
            return it->second;
        };
        std::vector<uint32_t> nf;
        for (size_t i = 0; i < f.size(); i += 3) {
            const uint32_t a = f[i], b = f[i + 1], c = f[i + 2];
            const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            nf.insert(nf.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
        }
        f = std::move(nf);
    }
    Scene s;
    s.materials.push_back(Material{.name = "furnace", .albedo = vec3(albedo), .emission = emission});
    Mesh m;
    m.name = "sphere";
    for (vec3 p : v) m.positions.push_back(p * r);
    m.indices = f;
    m.materialIds.assign(f.size() / 3, 0);
    s.meshes.push_back(std::move(m));
    s.camera =
            Camera{.position = vec3(0.0f), .target = vec3(0, 0, -1), .up = vec3(0, 1, 0), .fovYDeg = 90.0f};
    s.hasCamera = true;
    s.hasLights = true;
    s.render.width = 16;
    s.render.height = 16;
    return s;
}

TempDir::TempDir() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() /
           ("vct-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path);
}

TempDir::~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
}

void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

void writeFailureImage(const std::string& name, const Image& image) {
    const std::filesystem::path dir = VCT_TEST_OUTPUT_DIR;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    const std::string path = (dir / name).string();
    if (writeImage(path, image).ok()) std::fprintf(stderr, "test image written: %s\n", path.c_str());
    // A PNG beside the EXR, for a person to look at.
    const std::string png = (dir / std::filesystem::path(name).replace_extension(".png")).string();
    (void)writeImage(png, image);
}

vec3 meanPixel(const Image& image) {
    glm::dvec3 sum(0.0);
    for (const vec3& p : image.pixels) sum += glm::dvec3(p);
    return vec3(sum / double(std::max<size_t>(1, image.pixels.size())));
}

}  // namespace vct::test
