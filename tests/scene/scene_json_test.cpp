// Tests of the scene JSON format (src/vct/scene/scene_json.cpp, docs/scene-format.md):
// parseSceneJson, loadScene and applyBareModelDefaults. Meshes come from a one-triangle OBJ
// written into a temporary folder, and from tests/data/json/triangle_camera_light.gltf.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "vct/core/log.h"
#include "vct/image/image.h"
#include "vct/scene/load.h"
#include "vct/scene/scene.h"

namespace vct {
namespace {

namespace fs = std::filesystem;

// Decimal literals go through double → float once: equal to the float literal within 1 ulp, so
// EXPECT_FLOAT_EQ (4 ulp) is the right comparison for values copied from the document.
// Computed values (normalized directions, cosines, transformed points) are compared at 1e-6,
// a few ulp of the unit-sized results.
constexpr float kComputedTolerance = 1e-6f;

constexpr const char* kTriangleObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
// One vertex on each axis, so that a rotation's effect on every axis can be read off.
constexpr const char* kAxesObj = "v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n";

void writeFile(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    ASSERT_TRUE(out.good()) << path;
}

/// A fresh folder under the system temp dir holding tri.obj and axes.obj; removed afterwards.
class TempDir {
  public:
    TempDir() {
        static std::atomic<int> counter{0};
        path_ = fs::temp_directory_path() /
                ("vct_scene_json_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
        fs::create_directories(path_);
        writeFile(path_ / "tri.obj", kTriangleObj);
        writeFile(path_ / "axes.obj", kAxesObj);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    std::string file(const std::string& name) const { return (path_ / name).string(); }
    std::string jsonPath() const { return file("scene.json"); }
    /// Parses `text` as if it were <dir>/scene.json.
    Result<Scene> parse(const std::string& text) const { return parseSceneJson(text, jsonPath()); }

  private:
    fs::path path_;
};

/// The error message of a document that must fail; validation happens before any file is
/// read, so these documents need no files and are named plainly "scene.json".
std::string errorOf(const std::string& text) {
    const Result<Scene> result = parseSceneJson(text, "scene.json");
    if (result.ok()) return "(parsed without error)";
    return result.error().message;
}

/// Wraps the given top-level members with a valid mesh list, so only they can be wrong.
std::string withMesh(const std::string& members) {
    return "{\"meshes\": [{\"file\": \"tri.obj\"}]" + (members.empty() ? "" : ", " + members) + "}";
}

vec3 transformPoint(const mat4& m, vec3 p) {
    return vec3(m * vec4(p, 1.0f));
}

/// World positions of the corners of triangle `t` of `mesh`, in the file's corner order.
std::vector<vec3> worldCorners(const Mesh& mesh, size_t t = 0) {
    std::vector<vec3> corners;
    for (size_t k = 0; k < 3; ++k) {
        corners.push_back(transformPoint(mesh.worldFromObject, mesh.positions[mesh.indices[3 * t + k]]));
    }
    return corners;
}

void expectNear(vec3 actual, vec3 expected, float tolerance, const std::string& what) {
    EXPECT_NEAR(actual.x, expected.x, tolerance) << what;
    EXPECT_NEAR(actual.y, expected.y, tolerance) << what;
    EXPECT_NEAR(actual.z, expected.z, tolerance) << what;
}

void expectFloatEq(vec3 actual, vec3 expected, const std::string& what) {
    EXPECT_FLOAT_EQ(actual.x, expected.x) << what;
    EXPECT_FLOAT_EQ(actual.y, expected.y) << what;
    EXPECT_FLOAT_EQ(actual.z, expected.z) << what;
}

float cosDeg(double deg) {
    return float(std::cos(deg * 3.14159265358979323846 / 180.0));
}

TEST(SceneJson, ParsesEveryKey) {
    TempDir dir;
    writeFile(dir.file("second.OBJ"), kTriangleObj);  // the extension is case-insensitive
    const Result<Scene> result = dir.parse(R"({
      "camera": {"position": [1, 2, 3], "target": [0, 1, 0], "up": [0, 2, 0], "fov_y_deg": 55},
      "environment": {"radiance": [0.1, 0.2, 0.3]},
      "lights": [
        {"type": "directional", "direction": [0.2, -1, 0.1], "irradiance": [5, 6, 7]},
        {"type": "point", "position": [0, 1.9, 0], "intensity": [3, 3.5, 4]},
        {"type": "spot", "position": [0, 2, 0], "direction": [0, -2, 0], "intensity": [10, 11, 12],
         "inner_deg": 20, "outer_deg": 30}
      ],
      "meshes": [
        {"file": "tri.obj", "translate": [1, 2, 3], "rotate_deg": [0, 90, 0], "scale": 2,
         "dynamic": true,
         "material": {"albedo": [0.5, 0.6, 0.7], "specular": 0.25, "exponent": 50,
                      "emission": [1, 2, 3]}},
        {"file": "second.OBJ", "scale": [1, 2, 3], "dynamic": false,
         "material": {"specular": [0.1, 0.2, 0.3]}}
      ],
      "render": {"width": 320, "height": 200, "voxel_resolution": 128, "bounces": 3}
    })");
    ASSERT_TRUE(result.ok()) << result.error().message;
    const Scene& scene = result.value();

    EXPECT_EQ(scene.sourcePath, dir.jsonPath());

    EXPECT_TRUE(scene.hasCamera);
    expectFloatEq(scene.camera.position, vec3(1, 2, 3), "camera.position");
    expectFloatEq(scene.camera.target, vec3(0, 1, 0), "camera.target");
    expectNear(scene.camera.up, vec3(0, 1, 0), kComputedTolerance, "camera.up (normalized)");
    EXPECT_FLOAT_EQ(scene.camera.fovYDeg, 55.0f);

    expectFloatEq(scene.environment.radiance, vec3(0.1f, 0.2f, 0.3f), "environment.radiance");
    EXPECT_EQ(scene.environment.map, nullptr);
    EXPECT_EQ(scene.environment.mapPath, "");
    EXPECT_FLOAT_EQ(scene.environment.scale, 1.0f);

    EXPECT_TRUE(scene.hasLights);
    ASSERT_EQ(scene.lights.size(), 3u);
    const Light& sun = scene.lights[0];
    EXPECT_EQ(sun.type, LightType::Directional);
    expectNear(sun.direction, glm::normalize(vec3(0.2f, -1.0f, 0.1f)), kComputedTolerance, "sun.direction");
    expectFloatEq(sun.irradiance, vec3(5, 6, 7), "sun.irradiance");
    const Light& point = scene.lights[1];
    EXPECT_EQ(point.type, LightType::Point);
    expectFloatEq(point.position, vec3(0, 1.9f, 0), "point.position");
    expectFloatEq(point.intensity, vec3(3, 3.5f, 4), "point.intensity");
    const Light& spot = scene.lights[2];
    EXPECT_EQ(spot.type, LightType::Spot);
    expectFloatEq(spot.position, vec3(0, 2, 0), "spot.position");
    expectNear(spot.direction, vec3(0, -1, 0), kComputedTolerance, "spot.direction (normalized)");
    expectFloatEq(spot.intensity, vec3(10, 11, 12), "spot.intensity");
    EXPECT_NEAR(spot.cosInner, cosDeg(20), kComputedTolerance);
    EXPECT_NEAR(spot.cosOuter, cosDeg(30), kComputedTolerance);

    ASSERT_EQ(scene.meshes.size(), 2u);
    const Mesh& first = scene.meshes[0];
    EXPECT_TRUE(first.dynamic);
    // T·R·S with S = 2, R = 90° about Y (+X → −Z, +Y stays), T = (1, 2, 3).
    const std::vector<vec3> firstCorners = worldCorners(first);
    expectNear(firstCorners[0], vec3(1, 2, 3), kComputedTolerance, "mesh 0 corner (0,0,0)");
    expectNear(firstCorners[1], vec3(1, 2, 1), kComputedTolerance, "mesh 0 corner (1,0,0)");
    expectNear(firstCorners[2], vec3(1, 4, 3), kComputedTolerance, "mesh 0 corner (0,1,0)");
    const Mesh& second = scene.meshes[1];
    EXPECT_FALSE(second.dynamic);
    const std::vector<vec3> secondCorners = worldCorners(second);
    expectNear(secondCorners[1], vec3(1, 0, 0), kComputedTolerance, "mesh 1 corner (1,0,0)");
    expectNear(secondCorners[2], vec3(0, 2, 0), kComputedTolerance, "mesh 1 corner (0,1,0)");

    // Each overriding mesh file gets exactly one new material; the files' own ones are dropped.
    ASSERT_EQ(scene.materials.size(), 2u);
    ASSERT_EQ(first.materialIds.size(), first.triangleCount());
    for (const uint32_t id : first.materialIds) EXPECT_EQ(id, 0u);
    for (const uint32_t id : second.materialIds) EXPECT_EQ(id, 1u);
    const Material& m0 = scene.materials[0];
    EXPECT_EQ(m0.name, dir.jsonPath() + ":/meshes/0/material");
    expectFloatEq(m0.albedo, vec3(0.5f, 0.6f, 0.7f), "material 0 albedo");
    expectFloatEq(m0.specular, vec3(0.25f), "material 0 specular (a number is grey)");
    EXPECT_FLOAT_EQ(m0.exponent, 50.0f);
    expectFloatEq(m0.emission, vec3(1, 2, 3), "material 0 emission");
    EXPECT_EQ(m0.albedoTexture, -1);
    EXPECT_EQ(m0.emissionTexture, -1);
    EXPECT_EQ(m0.normalTexture, -1);
    EXPECT_FALSE(m0.alphaMask);
    EXPECT_FALSE(m0.metallicWorkflow);
    const Material& m1 = scene.materials[1];
    expectFloatEq(m1.albedo, vec3(0.8f), "material 1 albedo default");
    expectFloatEq(m1.specular, vec3(0.1f, 0.2f, 0.3f), "material 1 specular");
    EXPECT_FLOAT_EQ(m1.exponent, 1.0f);
    expectFloatEq(m1.emission, vec3(0.0f), "material 1 emission default");

    EXPECT_EQ(scene.render.width, 320);
    EXPECT_EQ(scene.render.height, 200);
    EXPECT_EQ(scene.render.voxelResolution, 128);
    EXPECT_EQ(scene.render.bounces, 3);
}

TEST(SceneJson, EnvironmentMapIsReadRelativeToTheJson) {
    TempDir dir;
    Image sky(4, 2, vec3(0.5f));
    sky.at(1, 0) = vec3(1.0f, 2.0f, 3.0f);
    ASSERT_TRUE(writeImage(dir.file("sky.exr"), sky).ok());
    const Result<Scene> result = dir.parse(withMesh(R"("environment": {"map": "sky.exr", "scale": 2})"));
    ASSERT_TRUE(result.ok()) << result.error().message;
    const Environment& environment = result->environment;
    ASSERT_NE(environment.map, nullptr);
    EXPECT_EQ(environment.map->width, 4);
    EXPECT_EQ(environment.map->height, 2);
    // EXR is float32 and linear: the values come back exactly.
    expectFloatEq(environment.map->at(1, 0), vec3(1, 2, 3), "map texel (1, 0)");
    expectFloatEq(environment.map->at(0, 1), vec3(0.5f), "map texel (0, 1)");
    EXPECT_FLOAT_EQ(environment.scale, 2.0f);
    EXPECT_EQ(fs::path(environment.mapPath), fs::path(dir.file("sky.exr")));
    expectFloatEq(environment.radiance, vec3(0.0f), "radiance unused with a map");
}

TEST(SceneJson, UnreadableEnvironmentMapNamesJsonPointerAndImageError) {
    TempDir dir;
    const Result<Scene> result = dir.parse(withMesh(R"("environment": {"map": "missing.exr"})"));
    ASSERT_FALSE(result.ok());
    const Result<Image> direct = readImage(dir.file("missing.exr"));
    ASSERT_FALSE(direct.ok());
    EXPECT_EQ(result.error().message, dir.jsonPath() + ": /environment/map: " + direct.error().message);
}

TEST(SceneJson, RotationConvention) {
    TempDir dir;
    auto corners = [&](const std::string& meshMembers) {
        const Result<Scene> result = dir.parse(R"({"meshes": [{"file": "axes.obj", )" + meshMembers + "}]}");
        EXPECT_TRUE(result.ok()) << result.error().message;
        return result.ok() ? worldCorners(result->meshes[0]) : std::vector<vec3>(3, vec3(NAN));
    };
    // Corners are +X, +Y, +Z.
    {
        const auto c = corners(R"("rotate_deg": [90, 0, 0])");
        expectNear(c[1], vec3(0, 0, 1), kComputedTolerance, "[90,0,0] maps +Y to +Z");
        expectNear(c[0], vec3(1, 0, 0), kComputedTolerance, "[90,0,0] keeps +X");
    }
    {
        const auto c = corners(R"("rotate_deg": [0, 90, 0])");
        expectNear(c[2], vec3(1, 0, 0), kComputedTolerance, "[0,90,0] maps +Z to +X");
        expectNear(c[1], vec3(0, 1, 0), kComputedTolerance, "[0,90,0] keeps +Y");
    }
    {
        const auto c = corners(R"("rotate_deg": [0, 0, 90])");
        expectNear(c[0], vec3(0, 1, 0), kComputedTolerance, "[0,0,90] maps +X to +Y");
    }
    {
        // Combined: R = Rz·Ry·Rx, built here independently with glm::rotate.
        const float x = glm::radians(30.0f), y = glm::radians(45.0f), z = glm::radians(60.0f);
        const mat4 rx = glm::rotate(mat4(1.0f), x, vec3(1, 0, 0));
        const mat4 ry = glm::rotate(mat4(1.0f), y, vec3(0, 1, 0));
        const mat4 rz = glm::rotate(mat4(1.0f), z, vec3(0, 0, 1));
        writeFile(dir.file("point.obj"), "v 1 2 3\nv 0 0 0\nv 1 0 0\nf 1 2 3\n");
        const Result<Scene> result =
                dir.parse(R"({"meshes": [{"file": "point.obj", "rotate_deg": [30, 45, 60]}]})");
        ASSERT_TRUE(result.ok()) << result.error().message;
        const vec3 actual = worldCorners(result->meshes[0])[0];
        const vec3 expected = transformPoint(rz * ry * rx, vec3(1, 2, 3));
        expectNear(actual, expected, 1e-5f, "Rz·Ry·Rx (1,2,3)");
        // The other order gives a clearly different point, so the check above discriminates.
        const vec3 wrongOrder = transformPoint(rx * ry * rz, vec3(1, 2, 3));
        EXPECT_GT(glm::length(wrongOrder - expected), 0.5f);
    }
    {
        // Scale before translate: (1,0,0)·2 + (1,0,0) = (3,0,0), not (1+1)·2 = (4,0,0).
        const auto c = corners(R"("scale": 2, "translate": [1, 0, 0])");
        expectNear(c[0], vec3(3, 0, 0), kComputedTolerance, "scale then translate");
    }
    {
        // Scale before rotate: +X scaled by 2 then turned onto +Y gives (0,2,0); rotating first
        // would give (0,1,0), the Y scale being 1.
        const auto c = corners(R"("scale": [2, 1, 1], "rotate_deg": [0, 0, 90])");
        expectNear(c[0], vec3(0, 2, 0), kComputedTolerance, "scale then rotate");
    }
}

TEST(SceneJson, UnknownKeyNamesItsPointer) {
    const std::vector<std::pair<std::string, std::string>> cases = {
            {withMesh(R"("extra": 1)"), "scene.json: /extra: unknown key"},
            {withMesh(R"("camera": {"fov": 40})"), "scene.json: /camera/fov: unknown key"},
            {withMesh(R"("environment": {"sky": [1, 1, 1]})"), "scene.json: /environment/sky: unknown key"},
            {withMesh(R"("lights": [{"type": "point", "position": [0, 0, 0], "intensity": [1, 1, 1]},
                                  {"type": "point", "position": [0, 0, 0], "intensty": [1, 1, 1]}])"),
             "scene.json: /lights/1/intensty: unknown key"},
            // A key of another light type is unknown for this one.
            {withMesh(R"("lights": [{"type": "directional", "position": [0, 0, 0]}])"),
             "scene.json: /lights/0/position: unknown key"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"albdo": [1, 1, 1]}}]})",
             "scene.json: /meshes/0/material/albdo: unknown key"},
            {R"({"meshes": [{"file": "tri.obj"}, {"file": "tri.obj", "rotate": [0, 0, 0]}]})",
             "scene.json: /meshes/1/rotate: unknown key"},
            {withMesh(R"("render": {"samples": 4})"), "scene.json: /render/samples: unknown key"},
            // RFC 6901 escaping of '/' and '~'.
            {withMesh(R"("a/b~c": 1)"), "scene.json: /a~1b~0c: unknown key"},
    };
    for (const auto& [text, expected] : cases) EXPECT_EQ(errorOf(text), expected) << text;
}

TEST(SceneJson, WrongTypeNamesItsPointer) {
    const std::vector<std::pair<std::string, std::string>> cases = {
            {"[]", "scene.json: expected an object, got an array"},
            {withMesh(R"("render": {"width": "640"})"),
             "scene.json: /render/width: expected an integer, got a string"},
            {withMesh(R"("render": {"width": 640.5})"),
             "scene.json: /render/width: expected an integer, got 640.5"},
            {withMesh(R"("camera": null)"), "scene.json: /camera: expected an object, got null"},
            {withMesh(R"("camera": {"position": [0, "1", 0]})"),
             "scene.json: /camera/position/1: expected a number, got a string"},
            {withMesh(R"("camera": {"position": [0, 1]})"),
             "scene.json: /camera/position: expected an array of 3 numbers, got 2 elements"},
            {withMesh(R"("camera": {"fov_y_deg": true})"),
             "scene.json: /camera/fov_y_deg: expected a number, got a boolean"},
            {withMesh(R"("lights": {})"), "scene.json: /lights: expected an array, got an object"},
            {withMesh(R"("lights": [{"type": 1}])"),
             "scene.json: /lights/0/type: expected a string, got a number"},
            {withMesh(R"("environment": {"map": 5})"),
             "scene.json: /environment/map: expected a string, got a number"},
            {R"({"meshes": {"file": "tri.obj"}})", "scene.json: /meshes: expected an array, got an object"},
            {R"({"meshes": ["tri.obj"]})", "scene.json: /meshes/0: expected an object, got a string"},
            {R"({"meshes": [{"file": 3}]})", "scene.json: /meshes/0/file: expected a string, got a number"},
            {R"({"meshes": [{"file": "tri.obj", "dynamic": "yes"}]})",
             "scene.json: /meshes/0/dynamic: expected true or false, got a string"},
            {R"({"meshes": [{"file": "tri.obj", "scale": "big"}]})",
             "scene.json: /meshes/0/scale: expected a number or an array of 3 numbers, got a string"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"specular": {}}}]})",
             "scene.json: /meshes/0/material/specular: expected a number or an array of 3 numbers, got an "
             "object"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"albedo": 0.5}}]})",
             "scene.json: /meshes/0/material/albedo: expected an array of 3 numbers, got a number"},
    };
    for (const auto& [text, expected] : cases) EXPECT_EQ(errorOf(text), expected) << text;
}

TEST(SceneJson, BoundsNameTheirPointer) {
    const std::string point = R"("type": "point", "position": [0, 0, 0])";
    const std::string spot =
            R"("type": "spot", "position": [0, 0, 0], "direction": [0, -1, 0], "intensity": [1, 1, 1])";
    const std::vector<std::pair<std::string, std::string>> cases = {
            {withMesh(R"("render": {"width": 0})"), "scene.json: /render/width: 0 is not in 1..16384"},
            {withMesh(R"("render": {"height": 16385})"),
             "scene.json: /render/height: 16385 is not in 1..16384"},
            {withMesh(R"("render": {"voxel_resolution": 3})"),
             "scene.json: /render/voxel_resolution: 3 is not a power of two in 16..1024"},
            {withMesh(R"("render": {"voxel_resolution": 300})"),
             "scene.json: /render/voxel_resolution: 300 is not a power of two in 16..1024"},
            {withMesh(R"("render": {"voxel_resolution": 8})"),
             "scene.json: /render/voxel_resolution: 8 is not a power of two in 16..1024"},
            {withMesh(R"("render": {"voxel_resolution": 2048})"),
             "scene.json: /render/voxel_resolution: 2048 is not a power of two in 16..1024"},
            {withMesh(R"("render": {"bounces": -1})"), "scene.json: /render/bounces: -1 is not in 0..64"},
            {withMesh(R"("render": {"bounces": 65})"), "scene.json: /render/bounces: 65 is not in 0..64"},
            {withMesh(R"("lights": [{)" + point + R"(, "intensity": [3, -1, 3]}])"),
             "scene.json: /lights/0/intensity/1: -1 is negative"},
            {withMesh(
                     R"("lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": [-5, 5, 5]}])"),
             "scene.json: /lights/0/irradiance/0: -5 is negative"},
            {withMesh(R"("environment": {"radiance": [0, 0, -0.5]})"),
             "scene.json: /environment/radiance/2: -0.5 is negative"},
            // Finite in double, infinite as a float.
            {withMesh(R"("lights": [{)" + point + R"(, "intensity": [1e300, 1, 1]}])"),
             "scene.json: /lights/0/intensity/0: 1e+300 does not fit a 32-bit float"},
            {withMesh(R"("lights": [{)" + spot + R"(, "inner_deg": 40, "outer_deg": 30}])"),
             "scene.json: /lights/0/inner_deg: 40 is greater than outer_deg 30"},
            {withMesh(R"("lights": [{)" + spot + R"(, "outer_deg": 0}])"),
             "scene.json: /lights/0/outer_deg: 0 is not in (0, 90]"},
            {withMesh(R"("lights": [{)" + spot + R"(, "outer_deg": 90.5}])"),
             "scene.json: /lights/0/outer_deg: 90.5 is not in (0, 90]"},
            {withMesh(R"("lights": [{)" + spot + R"(, "inner_deg": -1, "outer_deg": 30}])"),
             "scene.json: /lights/0/inner_deg: -1 is negative"},
            {withMesh(
                     R"("lights": [{"type": "directional", "direction": [0, 0, 0], "irradiance": [1, 1, 1]}])"),
             "scene.json: /lights/0/direction: has zero length"},
            {withMesh(R"("lights": [{"type": "spot", "position": [0, 0, 0], "direction": [0, 0, 0],
                                   "intensity": [1, 1, 1], "outer_deg": 30}])"),
             "scene.json: /lights/0/direction: has zero length"},
            {withMesh(R"("lights": [{"type": "area"}])"),
             "scene.json: /lights/0/type: unknown light type \"area\" (expected directional, point or spot)"},
            {withMesh(R"("lights": [{"type": "point", "position": [0, 0, 0]}])"),
             "scene.json: /lights/0: missing key \"intensity\" (required for a point light)"},
            {withMesh(R"("lights": [{"position": [0, 0, 0]}])"),
             "scene.json: /lights/0: missing key \"type\""},
            {withMesh(R"("camera": {"fov_y_deg": 0})"),
             "scene.json: /camera/fov_y_deg: 0 is not in (0, 180)"},
            {withMesh(R"("camera": {"fov_y_deg": 180})"),
             "scene.json: /camera/fov_y_deg: 180 is not in (0, 180)"},
            {withMesh(R"("camera": {"position": [0, 1, 0], "target": [0, 1, 0]})"),
             "scene.json: /camera/target: is the camera position"},
            {withMesh(R"("camera": {"position": [0, 0, 0], "target": [0, 5, 0]})"),
             "scene.json: /camera/up: is parallel to the view direction (target - position)"},
            {withMesh(R"("camera": {"up": [0, 0, 0]})"), "scene.json: /camera/up: has zero length"},
            {withMesh(R"("environment": {"radiance": [1, 1, 1], "map": "sky.exr"})"),
             "scene.json: /environment/map: excludes radiance: give one of them"},
            {withMesh(R"("environment": {"radiance": [1, 1, 1], "scale": 2})"),
             "scene.json: /environment/scale: applies only to a map"},
            {withMesh(R"("environment": {"map": "sky.exr", "scale": -1})"),
             "scene.json: /environment/scale: -1 is negative"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"albedo": [1.5, 0, 0]}}]})",
             "scene.json: /meshes/0/material/albedo/0: 1.5 is not in 0..1"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"specular": -0.1}}]})",
             "scene.json: /meshes/0/material/specular: -0.1 is not in 0..1"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"exponent": -1}}]})",
             "scene.json: /meshes/0/material/exponent: -1 is not in 0..10000"},
            {R"({"meshes": [{"file": "tri.obj", "material": {"emission": [0, -2, 0]}}]})",
             "scene.json: /meshes/0/material/emission/1: -2 is negative"},
            {R"({"meshes": [{"file": "tri.obj", "scale": 0}]})",
             "scene.json: /meshes/0/scale: 0 is not positive"},
            {R"({"meshes": [{"file": "tri.obj", "scale": [1, -1, 1]}]})",
             "scene.json: /meshes/0/scale/1: -1 is not positive"},
            {R"({"meshes": [{"file": "model.fbx"}]})",
             "scene.json: /meshes/0/file: unsupported mesh file extension \".fbx\" (expected .obj, .gltf or "
             ".glb)"},
            {R"({"meshes": [{"file": ""}]})", "scene.json: /meshes/0/file: is empty"},
            {R"({"meshes": [{"translate": [0, 0, 0]}]})", "scene.json: /meshes/0: missing key \"file\""},
            {R"({"render": {"width": 64}})", "scene.json: /meshes: no meshes"},
            {R"({"meshes": []})", "scene.json: /meshes: no meshes"},
            {withMesh(R"("render": {"width": 64, "width": 65})"), "scene.json: /render/width: duplicate key"},
    };
    for (const auto& [text, expected] : cases) EXPECT_EQ(errorOf(text), expected) << text;
}

TEST(SceneJson, VoxelRegion) {
    TempDir dir;
    const Result<Scene> result =
            dir.parse(withMesh(R"("render": {"voxel_region": {"min": [-1, 0, 2.5], "max": [3, 4.25, 3]}})"));
    ASSERT_TRUE(result.ok()) << result.error().message;
    ASSERT_TRUE(result->render.voxelRegion.has_value());
    expectFloatEq(result->render.voxelRegion->min, vec3(-1, 0, 2.5f), "voxel_region.min");
    expectFloatEq(result->render.voxelRegion->max, vec3(3, 4.25f, 3), "voxel_region.max");
    // Absent: fitted to the scene.
    const Result<Scene> fitted = dir.parse(withMesh(R"("render": {"width": 64})"));
    ASSERT_TRUE(fitted.ok()) << fitted.error().message;
    EXPECT_FALSE(fitted->render.voxelRegion.has_value());

    const std::vector<std::pair<std::string, std::string>> cases = {
            {withMesh(R"("render": {"voxel_region": {"min": [0, 0, 0], "max": [1, 1, 1], "size": 2}})"),
             "scene.json: /render/voxel_region/size: unknown key"},
            {withMesh(R"("render": {"voxel_region": {"min": [0, 0, 0], "max": [1, 0, 1]}})"),
             "scene.json: /render/voxel_region/max/1: 0 is not greater than min 0"},
            {withMesh(R"("render": {"voxel_region": {"min": [0, 0, 0], "max": [1, 1, -2.5]}})"),
             "scene.json: /render/voxel_region/max/2: -2.5 is not greater than min 0"},
            {withMesh(R"("render": {"voxel_region": {"max": [1, 1, 1]}})"),
             "scene.json: /render/voxel_region: missing key \"min\""},
            {withMesh(R"("render": {"voxel_region": {"min": [0, 0, 0]}})"),
             "scene.json: /render/voxel_region: missing key \"max\""},
            {withMesh(R"("render": {"voxel_region": [0, 0, 0, 1, 1, 1]})"),
             "scene.json: /render/voxel_region: expected an object, got an array"},
            {withMesh(R"("render": {"voxel_region": {"min": [0, 0], "max": [1, 1, 1]}})"),
             "scene.json: /render/voxel_region/min: expected an array of 3 numbers, got 2 elements"},
            {withMesh(R"("render": {"voxel_region": {"min": [0, 0, 0], "max": [1, "1", 1]}})"),
             "scene.json: /render/voxel_region/max/1: expected a number, got a string"},
            {withMesh(R"("render": {"voxel_region": {"min": [-3e38, 0, 0], "max": [3e38, 1, 1]}})"),
             "scene.json: /render/voxel_region: its extent does not fit a 32-bit float"},
    };
    for (const auto& [text, expected] : cases) EXPECT_EQ(errorOf(text), expected) << text;
}

TEST(SceneJson, ConeOptions) {
    TempDir dir;
    const Result<Scene> result = dir.parse(withMesh(
            R"("render": {"diffuse_cones": 9, "cone_aperture_deg": 45, "step_factor": 0.25, "max_distance": 12.5,
                          "anisotropic": false, "ao_strength": 0.75, "photon_spacing": 1.5})"));
    ASSERT_TRUE(result.ok()) << result.error().message;
    const ConeSettings& c = result->render.cones;
    // Exact: the values are binary fractions, copied from the document.
    EXPECT_EQ(c.diffuseCones, 9);
    EXPECT_EQ(c.apertureDeg, 45.0f);
    EXPECT_EQ(c.stepFactor, 0.25f);
    EXPECT_EQ(c.maxDistance, 12.5f);
    EXPECT_FALSE(c.anisotropic);
    EXPECT_EQ(c.aoStrength, 0.75f);
    EXPECT_EQ(c.photonSpacing, 1.5f);
    // Absent: the documented defaults.
    const Result<Scene> defaults = dir.parse(withMesh(""));
    ASSERT_TRUE(defaults.ok()) << defaults.error().message;
    EXPECT_EQ(defaults->render.cones.diffuseCones, 6);
    EXPECT_EQ(defaults->render.cones.apertureDeg, 60.0f);
    EXPECT_TRUE(defaults->render.cones.anisotropic);
    EXPECT_EQ(defaults->render.cones.aoStrength, 0.0f);
    EXPECT_EQ(defaults->render.cones.photonSpacing, 0.5f);

    const std::vector<std::pair<std::string, std::string>> cases = {
            {withMesh(R"("render": {"diffuse_cones": 0})"), "/render/diffuse_cones"},
            {withMesh(R"("render": {"cone_aperture_deg": 180})"), "/render/cone_aperture_deg"},
            {withMesh(R"("render": {"step_factor": 0.01})"), "/render/step_factor"},
            {withMesh(R"("render": {"max_distance": -1})"), "/render/max_distance"},
            {withMesh(R"("render": {"anisotropic": 1})"), "/render/anisotropic"},
            {withMesh(R"("render": {"ao_strength": 2})"), "/render/ao_strength"},
            {withMesh(R"("render": {"photon_spacing": 3})"), "/render/photon_spacing"},
    };
    for (const auto& [text, pointer] : cases)
        EXPECT_NE(errorOf(text).find(pointer), std::string::npos) << text << ": " << errorOf(text);
}

TEST(SceneJson, NumberOverflowNamesItsPointer) {
    // JSON has no NaN or infinity; a literal beyond the double range is the closest to them.
    const std::string text =
            "{\"meshes\": [{\"file\": \"tri.obj\"}],\n"
            " \"lights\": [{\"type\": \"point\", \"position\": [0, 0, 0], \"intensity\": [1e999, 1, 1]}]}";
    EXPECT_EQ(errorOf(text), "scene.json: /lights/0/intensity/0: 1e999 is out of range (line 2, column 68)");
    EXPECT_EQ(errorOf(R"({"render": {"width": -1e400}})"),
              "scene.json: /render/width: -1e400 is out of range (line 1, column 22)");
}

TEST(SceneJson, SyntaxErrorGivesLineAndColumn) {
    const std::string text =
            "{\n"
            "  \"render\": {\n"
            "    \"width\": 640,,\n"
            "  }\n"
            "}\n";
    const std::string message = errorOf(text);
    EXPECT_EQ(message.rfind("scene.json:3:18: syntax error", 0), 0u) << message;
    // The input is not echoed back.
    EXPECT_EQ(message.find("last read"), std::string::npos) << message;

    // Columns count characters, not bytes: "é" is two bytes, one column.
    const std::string accented = "{\"é\": tru}";
    EXPECT_EQ(errorOf(accented).rfind("scene.json:1:10: syntax error", 0), 0u) << errorOf(accented);

    EXPECT_EQ(errorOf("").rfind("scene.json:1:1: syntax error", 0), 0u) << errorOf("");
    EXPECT_EQ(errorOf("{\n  \"meshes\": [\n").rfind("scene.json:3:1: syntax error", 0), 0u)
            << errorOf("{\n  \"meshes\": [\n");
    const std::string trailing = withMesh("") + " x";
    EXPECT_EQ(errorOf(trailing).rfind("scene.json:1:", 0), 0u) << errorOf(trailing);
}

TEST(SceneJson, HostileInputIsAnErrorNotACrash) {
    const std::string deepArrays(100000, '[');
    EXPECT_NE(errorOf(deepArrays).find("nested deeper than 64 levels"), std::string::npos);
    std::string deepObjects;
    for (int i = 0; i < 100000; ++i) deepObjects += "{\"a\":";
    EXPECT_NE(errorOf(deepObjects).find("nested deeper than 64 levels"), std::string::npos);
    // A complete, deeply nested document is rejected the same way.
    EXPECT_NE(errorOf(std::string(1000, '[') + std::string(1000, ']')).find("nested deeper"),
              std::string::npos);

    const std::string badUtf8 = "{\"meshes\": [{\"file\": \"tri\xff\xfe.obj\"}]}";
    EXPECT_NE(errorOf(badUtf8).find("ill-formed UTF-8"), std::string::npos) << errorOf(badUtf8);
    // No raw input bytes come back in the message.
    EXPECT_EQ(errorOf(badUtf8).find('\xff'), std::string::npos);

    EXPECT_EQ(errorOf(withMesh(R"("render": {"width": 1e30})")),
              "scene.json: /render/width: 1e+30 is not in 1..16384");
    // Beyond 64 bits an integer literal becomes a double; still just out of range.
    EXPECT_NE(errorOf(withMesh(R"("render": {"width": 99999999999999999999999})")).find("is not in 1..16384"),
              std::string::npos);
    EXPECT_EQ(errorOf(withMesh(R"("render": {"bounces": -9223372036854775808})")),
              "scene.json: /render/bounces: -9223372036854775808 is not in 0..64");
    // A control character in a key (escaped, as JSON requires) is shown escaped in the message.
    EXPECT_EQ(errorOf(R"({"\u0001": 1})"), "scene.json: /\\u0001: unknown key");

    // Random mutations of a valid document: whatever comes out, it is a Result.
    TempDir dir;
    const std::string valid = R"({"camera": {"position": [0, 1, 3], "fov_y_deg": 40},
        "lights": [{"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "intensity": [1, 1, 1],
                    "outer_deg": 30}],
        "meshes": [{"file": "tri.obj", "scale": [1, 2, 3], "material": {"albedo": [0.5, 0.5, 0.5]}}],
        "render": {"width": 64, "height": 32, "voxel_resolution": 16, "bounces": 0}})";
    ASSERT_TRUE(dir.parse(valid).ok()) << dir.parse(valid).error().message;
    std::mt19937 rng(12345);
    const std::string alphabet = "{}[]:,\"-+.eE0123456789 \n\\/tfnul\xff\x80";
    int failures = 0;
    for (int i = 0; i < 3000; ++i) {
        std::string text = valid;
        const int edits = 1 + int(rng() % 4);
        for (int e = 0; e < edits; ++e) {
            const size_t at = rng() % text.size();
            switch (rng() % 3) {
                case 0:
                    text[at] = alphabet[rng() % alphabet.size()];
                    break;
                case 1:
                    text.erase(at, 1 + rng() % 8);
                    break;
                default:
                    text.insert(at, 1, alphabet[rng() % alphabet.size()]);
                    break;
            }
            if (text.empty()) text = "{";
        }
        const Result<Scene> result = dir.parse(text);
        if (!result.ok()) {
            ++failures;
            EXPECT_FALSE(result.error().message.empty());
        }
    }
    EXPECT_GT(failures, 0);
}

TEST(SceneJson, DefaultsWhenKeysAreAbsent) {
    TempDir dir;
    const Result<Scene> result = dir.parse(R"({"meshes": [{"file": "tri.obj"}]})");
    ASSERT_TRUE(result.ok()) << result.error().message;
    const Scene& scene = result.value();
    const RenderSettings defaults;
    EXPECT_EQ(scene.render.width, 640);
    EXPECT_EQ(scene.render.height, 360);
    EXPECT_EQ(scene.render.voxelResolution, 256);
    EXPECT_EQ(scene.render.bounces, 1);
    EXPECT_EQ(scene.render.width, defaults.width);
    // No environment: black, no map.
    expectFloatEq(scene.environment.radiance, vec3(0.0f), "environment.radiance");
    EXPECT_EQ(scene.environment.map, nullptr);
    // No lights key and no glTF: no lights, and none invented.
    EXPECT_FALSE(scene.hasLights);
    EXPECT_TRUE(scene.lights.empty());
    // No camera anywhere: framed as for a bare model (bounds (0,0,0)..(1,1,0)).
    EXPECT_TRUE(scene.hasCamera);
    EXPECT_FLOAT_EQ(scene.camera.fovYDeg, 40.0f);
    expectNear(scene.camera.target, vec3(0.5f, 0.5f, 0.0f), kComputedTolerance, "framing target");
    const float r = 0.5f * std::sqrt(2.0f);
    expectNear(scene.camera.position, vec3(0.5f, 0.5f, r / std::sin(glm::radians(20.0f))), 1e-5f,
               "framing position");
    // Mesh: identity transform, static, the file's own material.
    ASSERT_EQ(scene.meshes.size(), 1u);
    const std::vector<vec3> corners = worldCorners(scene.meshes[0]);
    expectNear(corners[1], vec3(1, 0, 0), 0.0f, "identity transform");
    expectNear(corners[2], vec3(0, 1, 0), 0.0f, "identity transform");
    EXPECT_FALSE(scene.meshes[0].dynamic);
    ASSERT_FALSE(scene.materials.empty());
    for (const uint32_t id : scene.meshes[0].materialIds) EXPECT_LT(id, scene.materials.size());

    // Partial objects: each missing member keeps its default.
    const Result<Scene> partial = dir.parse(withMesh(R"("camera": {"fov_y_deg": 60}, "render": {"width": 100},
        "lights": [{"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "intensity": [1, 1, 1],
                    "outer_deg": 25}], "environment": {})"));
    ASSERT_TRUE(partial.ok()) << partial.error().message;
    const Camera defaultCamera;
    expectFloatEq(partial->camera.position, defaultCamera.position, "camera.position default");
    expectFloatEq(partial->camera.target, defaultCamera.target, "camera.target default");
    expectFloatEq(partial->camera.up, defaultCamera.up, "camera.up default");
    EXPECT_FLOAT_EQ(partial->camera.fovYDeg, 60.0f);
    EXPECT_EQ(partial->render.width, 100);
    EXPECT_EQ(partial->render.height, 360);
    // inner_deg defaults to outer_deg: a hard-edged cone.
    ASSERT_EQ(partial->lights.size(), 1u);
    EXPECT_EQ(partial->lights[0].cosInner, partial->lights[0].cosOuter);
    EXPECT_NEAR(partial->lights[0].cosOuter, cosDeg(25), kComputedTolerance);
    expectFloatEq(partial->environment.radiance, vec3(0.0f), "empty environment is black");
    EXPECT_FLOAT_EQ(partial->environment.scale, 1.0f);
    // 640.0 is an integer.
    const Result<Scene> floats =
            dir.parse(withMesh(R"("render": {"width": 640.0, "voxel_resolution": 64.0})"));
    ASSERT_TRUE(floats.ok()) << floats.error().message;
    EXPECT_EQ(floats->render.width, 640);
    EXPECT_EQ(floats->render.voxelResolution, 64);
}

TEST(SceneJson, EmptyLightsDisablesLights) {
    TempDir dir;
    const Result<Scene> result = dir.parse(withMesh(R"("lights": [])"));
    ASSERT_TRUE(result.ok()) << result.error().message;
    EXPECT_TRUE(result->hasLights);
    EXPECT_TRUE(result->lights.empty());
}

TEST(SceneJson, JsonCameraAndLightsReplaceThoseOfGltf) {
    TempDir dir;
    const std::string gltf = std::string(VCT_TEST_DATA_DIR) + "/json/triangle_camera_light.gltf";
    // An absolute mesh path is used as it is.
    const std::string meshes = R"("meshes": [{"file": ")" + gltf + R"("}])";

    const Result<Scene> own = dir.parse("{" + meshes + "}");
    ASSERT_TRUE(own.ok()) << own.error().message;
    EXPECT_TRUE(own->hasCamera);
    expectNear(own->camera.position, vec3(0, 0, 5), 1e-5f, "glTF camera node");
    EXPECT_TRUE(own->hasLights);
    ASSERT_EQ(own->lights.size(), 1u);
    EXPECT_EQ(own->lights[0].type, LightType::Point);
    expectNear(own->lights[0].position, vec3(0, 3, 0), 1e-5f, "glTF light node");
    // 683 cd ÷ 683 lm/W = 1 W/sr.
    expectNear(own->lights[0].intensity, vec3(1.0f), 1e-4f, "glTF light intensity");

    const Result<Scene> replaced = dir.parse(
            "{" + meshes + R"(, "lights": [], "camera": {"position": [7, 8, 9], "target": [0, 0, 0]}})");
    ASSERT_TRUE(replaced.ok()) << replaced.error().message;
    EXPECT_TRUE(replaced->hasLights);
    EXPECT_TRUE(replaced->lights.empty());
    expectFloatEq(replaced->camera.position, vec3(7, 8, 9), "JSON camera wins");
}

TEST(SceneJson, MeshFileProblemsNameThePointer) {
    TempDir dir;
    const Result<Scene> missing = dir.parse(R"({"meshes": [{"file": "tri.obj"}, {"file": "nope.obj"}]})");
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().message.rfind(dir.jsonPath() + ": /meshes/1/file: ", 0), 0u)
            << missing.error().message;
    EXPECT_NE(missing.error().message.find("nope.obj"), std::string::npos) << missing.error().message;
    // Extensions are case-insensitive.
    writeFile(dir.file("upper.GLTF"), "");
    const Result<Scene> upper = dir.parse(R"({"meshes": [{"file": "upper.GLTF"}]})");
    ASSERT_FALSE(upper.ok());  // an empty file, but it went to the glTF loader, not the extension check
    EXPECT_EQ(upper.error().message.find("unsupported"), std::string::npos) << upper.error().message;
}

TEST(SceneJson, LoadSceneDispatchesOnExtension) {
    TempDir dir;
    EXPECT_EQ(loadScene(dir.file("absent.json")).error().message, dir.file("absent.json") + ": cannot open");
    EXPECT_EQ(loadScene(dir.file("absent.obj")).error().message, dir.file("absent.obj") + ": cannot open");

    writeFile(dir.jsonPath(), R"({"meshes": [{"file": "tri.obj"}], "render": {"bounces": 2}})");
    const Result<Scene> json = loadScene(dir.jsonPath());
    ASSERT_TRUE(json.ok()) << json.error().message;
    EXPECT_EQ(json->sourcePath, dir.jsonPath());
    EXPECT_EQ(json->render.bounces, 2);
    EXPECT_FALSE(json->hasLights);  // a scene file is not a bare model

    writeFile(dir.file("bad.json"), "{\"meshes\": [{\"file\": \"tri.obj\", \"x\": 1}]}");
    EXPECT_EQ(loadScene(dir.file("bad.json")).error().message,
              dir.file("bad.json") + ": /meshes/0/x: unknown key");

    const Result<Scene> bare = loadScene(dir.file("tri.obj"));
    ASSERT_TRUE(bare.ok()) << bare.error().message;
    EXPECT_EQ(bare->sourcePath, dir.file("tri.obj"));
    EXPECT_TRUE(bare->hasCamera);
    EXPECT_TRUE(bare->hasLights);
    ASSERT_EQ(bare->lights.size(), 1u);
    expectFloatEq(bare->environment.radiance, vec3(0.3f), "bare model sky");

    writeFile(dir.file("TRI.OBJ"), kTriangleObj);
    EXPECT_TRUE(loadScene(dir.file("TRI.OBJ")).ok());

    writeFile(dir.file("model.fbx"), "x");
    EXPECT_EQ(loadScene(dir.file("model.fbx")).error().message,
              dir.file("model.fbx") +
                      ": unsupported scene file extension \".fbx\" (expected .json, .obj, .gltf or .glb)");
    writeFile(dir.file("noext"), "x");
    EXPECT_EQ(loadScene(dir.file("noext")).error().message,
              dir.file("noext") + ": no file extension (expected .json, .obj, .gltf or .glb)");
}

TEST(SceneJson, BareModelDefaultsFrameTheBoundingSphere) {
    Scene scene;
    Mesh mesh;
    mesh.positions = {vec3(-1, 0, 0), vec3(3, 2, 0), vec3(1, 0, 4)};
    mesh.indices = {0, 1, 2};
    mesh.materialIds = {0};
    scene.meshes.push_back(mesh);
    scene.materials.emplace_back();
    applyBareModelDefaults(scene);

    // Bounds (−1,0,0)..(3,2,4): centre (1,1,2), diagonal √(16+4+16) = 6, r = 3, d = r / sin 20°.
    const vec3 centre(1, 1, 2);
    const float distance = 3.0f / std::sin(glm::radians(20.0f));
    EXPECT_TRUE(scene.hasCamera);
    EXPECT_FLOAT_EQ(scene.camera.fovYDeg, 40.0f);
    expectNear(scene.camera.target, centre, kComputedTolerance, "target = centre");
    expectNear(scene.camera.position, centre + vec3(0, 0, distance), 1e-5f, "position on +Z at d");
    expectFloatEq(scene.camera.up, vec3(0, 1, 0), "up");
    // The sphere touches the frustum: its angular radius seen from the camera is fov/2.
    const float angularRadius = std::asin(3.0f / glm::length(scene.camera.position - centre));
    EXPECT_NEAR(glm::degrees(angularRadius), 20.0f, 1e-4f);

    EXPECT_TRUE(scene.hasLights);
    ASSERT_EQ(scene.lights.size(), 1u);
    EXPECT_EQ(scene.lights[0].type, LightType::Directional);
    expectNear(scene.lights[0].direction, glm::normalize(vec3(-0.3f, -1.0f, -0.5f)), kComputedTolerance,
               "sun");
    expectFloatEq(scene.lights[0].irradiance, vec3(3.0f), "sun irradiance");
    expectFloatEq(scene.environment.radiance, vec3(0.3f), "sky");

    // What a file brought is kept.
    Scene own;
    own.meshes.push_back(mesh);
    own.materials.emplace_back();
    own.hasCamera = true;
    own.camera.position = vec3(9, 9, 9);
    own.hasLights = true;  // e.g. a glTF whose light list was empty
    own.environment.radiance = vec3(0.05f);
    applyBareModelDefaults(own);
    expectFloatEq(own.camera.position, vec3(9, 9, 9), "own camera kept");
    EXPECT_TRUE(own.lights.empty());
    expectFloatEq(own.environment.radiance, vec3(0.05f), "own sky kept");

    Scene mapped;
    mapped.meshes.push_back(mesh);
    mapped.environment.map = std::make_shared<const Image>(2, 1, vec3(1.0f));
    applyBareModelDefaults(mapped);
    expectFloatEq(mapped.environment.radiance, vec3(0.0f), "a map is not black");
}

TEST(SceneJson, AnimationOfMeshesLightsAndCamera) {
    const TempDir dir;
    Result<Scene> scene = dir.parse(R"({
        "camera": {"position": [0, 0, 5], "target": [0, 0, 0],
                   "animation": {"keys": [{"t": 0}, {"t": 2, "position": [0, 2, 5]}]}},
        "lights": [{"type": "point", "position": [0, 3, 0], "intensity": [1, 1, 1],
                    "animation": {"keys": [{"t": 0, "intensity": [0, 0, 0]}, {"t": 1}], "loop": true}}],
        "meshes": [{"file": "axes.obj", "translate": [0, 1, 0], "scale": 2, "dynamic": true,
                    "animation": {"keys": [{"t": 0}, {"t": 1, "translate": [4, 1, 0], "rotate_deg": [0, 0, 90]}]}},
                   {"file": "tri.obj"}]})");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    ASSERT_EQ(scene->meshes.size(), 2u);
    const Mesh& m = scene->meshes[0];
    ASSERT_TRUE(m.animation);
    EXPECT_TRUE(m.dynamic);
    EXPECT_FALSE(scene->meshes[1].animation);
    // At load (t = 0, the first key has no channels): the mesh's own placement.
    expectFloatEq(transformPoint(m.worldFromObject, vec3(1, 0, 0)), vec3(2, 1, 0), "t = 0");
    Scene at = *scene;
    applyAnimation(*scene, 1.0f, at);
    // t = 1: +X turned to +Y by the quarter turn about Z, scaled 2, then moved to (4, 1, 0).
    expectNear(transformPoint(at.meshes[0].worldFromObject, vec3(1, 0, 0)), vec3(4, 3, 0),
               kComputedTolerance * 8, "t = 1");
    applyAnimation(*scene, 1.0f, at);
    expectNear(at.camera.position, vec3(0, 1, 5), kComputedTolerance, "camera t = 1");
    // The light loops over [0, 1]: t = 1.25 is t = 0.25 of its ramp from 0 to its own intensity.
    applyAnimation(*scene, 1.25f, at);
    expectNear(at.lights[0].intensity, vec3(0.25f), kComputedTolerance, "light t = 1.25");
    // The voxel region's bounds cover the path (x up to 4, y up to 1 + 2).
    const Bounds b = animatedWorldBounds(*scene);
    EXPECT_GE(b.max.x, 4.0f);
    EXPECT_GE(b.max.y, 3.0f - kComputedTolerance);
}

TEST(SceneJson, AnimationErrorsNameTheirPointer) {
    const std::vector<std::pair<std::string, std::string>> cases = {
            {R"({"meshes": [{"file": "tri.obj", "animation": {"keys": [{"t": 0}]}}]})",
             "scene.json: /meshes/0/animation: animates a mesh that is not dynamic: add \"dynamic\": true "
             "(dynamic meshes are voxelized every frame)"},
            {R"({"meshes": [{"file": "tri.obj", "dynamic": true, "animation": {"keys": [{"t": 1}, {"t": 1}]}}]})",
             "scene.json: /meshes/0/animation/keys/1/t: 1 is not after the previous key's t 1"},
            {R"({"meshes": [{"file": "tri.obj", "dynamic": true, "animation": {"keys": []}}]})",
             "scene.json: /meshes/0/animation/keys: has no keys"},
            {R"({"meshes": [{"file": "tri.obj", "dynamic": true, "animation": {"keys": [{"translate": [0, 0, 0]}]}}]})",
             "scene.json: /meshes/0/animation/keys/0: missing key \"t\" (seconds)"},
            {R"({"meshes": [{"file": "tri.obj", "dynamic": true, "animation": {"keys": [{"t": 0, "scale": 0}]}}]})",
             "scene.json: /meshes/0/animation/keys/0/scale: 0 is not positive"},
            // A channel of another owner is an unknown key.
            {withMesh(R"("lights": [{"type": "point", "position": [0, 0, 0], "intensity": [1, 1, 1],
                                    "animation": {"keys": [{"t": 0, "direction": [0, -1, 0]}]}}])"),
             "scene.json: /lights/0/animation/keys/0/direction: unknown key"},
            {withMesh(R"("camera": {"position": [0, 0, 5], "target": [0, 0, 0],
                                    "animation": {"keys": [{"t": 0}, {"t": 1, "position": [0, 0, 0]}]}})"),
             "scene.json: /camera/animation/keys/1: puts the camera target at its position"},
            {withMesh(R"("camera": {"position": [0, 0, 5], "target": [0, 0, 0],
                                    "animation": {"keys": [{"t": 0, "target": [0, 9, 5]}]}})"),
             "scene.json: /camera/animation/keys/0: makes the view direction parallel to up"},
            {withMesh(R"("camera": {"position": [0, 0, 5], "animation": {"loop": 1, "keys": [{"t": 0}]}})"),
             "scene.json: /camera/animation/loop: expected true or false, got a number"},
    };
    for (const auto& [text, expected] : cases) EXPECT_EQ(errorOf(text), expected) << text;
}

}  // namespace
}  // namespace vct
