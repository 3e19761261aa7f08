// Small analytic scenes built in code for the tests.
#pragma once

#include <filesystem>
#include <string>

#include "vct/scene/scene.h"

namespace vct::test {

/// Adds a quad (two triangles) with the given corners (counter-clockwise) and material.
void addQuad(Scene& scene, vec3 a, vec3 b, vec3 c, vec3 d, uint32_t material, vec2 uvScale = vec2(1.0f));

/// A cube (6 quads, one mesh each) of half-size `half` about `centre`, dynamic, translated by
/// `offset` from t = 0 to t = `duration` (s); returns the index of its first mesh.
uint32_t addMovingCube(Scene& scene, vec3 centre, float half, vec3 offset, float duration, uint32_t material);

/// A horizontal square of half-size `half` at height y, albedo rho; camera `height` above its
/// centre looking straight down with a narrow field of view (1°), so every pixel sees a point
/// within a few centimetres of the centre.
Scene makeLitPlane(float rho, float half = 50.0f, float height = 5.0f);

/// A closed, flat-shaded icosphere (subdivided `level` times) of radius r with the given
/// albedo and emission on the inside, camera at the centre.
Scene makeFurnaceSphere(float albedo, vec3 emission, int level = 2, float r = 1.0f);

/// A fresh empty directory under the system temp directory, removed by the destructor.
struct TempDir {
    std::filesystem::path path;
    TempDir();
    ~TempDir();
    std::string file(const std::string& name) const { return (path / name).string(); }
};

/// Writes text to a file (for OBJ/MTL/JSON fixtures).
void writeText(const std::string& path, const std::string& text);

/// Writes an image of a failed test to VCT_TEST_OUTPUT_DIR (build/…/test-output) and says where.
void writeFailureImage(const std::string& name, const struct Image& image);

/// Mean of all pixels.
vec3 meanPixel(const struct Image& image);

}  // namespace vct::test
