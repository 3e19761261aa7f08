// The subcommands of the `vct` command line. Each returns the process exit code: 0 success,
// 2 bad input or runtime failure (the message on stderr names the file and the place).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "vct/render/renderer.h"

namespace vct::cli {

// An option left out is empty (std::nullopt) rather than a sentinel value, so that no value a
// user types (--bounces -1) can silently mean "the default".
struct RenderArgs {
    std::string scene;  // empty = the built-in Cornell box
    std::string output;
    std::string mode = "vct";
    std::optional<int> width, height, bounces, voxelRes;  // default: the scene's
    int spp = 0;
    int aa = 1;
    uint64_t seed = 1;
    float exposure = 0.0f;
    double timeLimit = 0.0;
    std::optional<int> level;            // default: the leaf level
    std::optional<int> anisotropic;      // default: the scene's (true); 0 / 1 from --anisotropic false / true
    std::optional<double> maxMemoryMiB;  // default: 3/4 of the machine's RAM
    std::optional<int> diffuseCones;     // default: the scene's, else RenderOptions'
    std::optional<int> gatherScale;      // 1, 2, 4 (ConeSettings::gatherScale)
    std::optional<float> photonSpacing;  // cells (ConeSettings::photonSpacing)
    std::optional<std::string> skyLight;  // rays | cones (ConeSettings::skyFromCones)
    std::optional<float> coneApertureDeg, stepFactor, maxDistance, aoStrength;
    bool stats = false;
    // Animation (docs/scene-format.md): --frames A:B renders frames A..B into an output name with a
    // %d pattern (frame K is the instant K / fps); --frame K renders frame K alone, from scratch.
    std::string frames;
    std::optional<int> frame;
    double fps = 24.0;
    std::string statsJson;  // per-frame stage times as JSON
};

// `vct bench`: the scene and render options of `vct render` (the subset that makes sense for a
// timed run), the frames timed after one untimed warm-up frame, and the output format.
struct BenchArgs {
    RenderArgs render;  // scene, mode (vct | ao | direct | reference), size, cones, ...
    int frames = 5;
    bool json = false;
    // --mode vct: keep the light from frame to frame (a frame then re-filters only what its light
    // changed: nothing). Without it, every timed frame re-filters as after a moving light.
    bool staticLight = false;
};

struct InfoArgs {
    std::string scene;
    bool octree = false;
    std::optional<int> voxelRes;  // default: the scene's
    bool anisotropic = true;
    std::optional<double> maxMemoryMiB;
};

/// The name of the built-in Cornell box on the command line (as is an empty scene), unless a file
/// of that name exists.
inline constexpr const char* kBuiltInSceneName = "cornell";
/// An input error: "vct: error: MESSAGE" on stderr, exit code 2.
int fail(const std::string& message);
/// A usage error: "vct: usage error: MESSAGE" on stderr, exit code 1.
int usage(const std::string& message);

bool isBuiltInScene(const std::string& scene);

/// What `vct render` and `vct bench` share: loads the scene of `args` (or the built-in box) and
/// applies and validates the command-line overrides into `options`. Returns 0, or the exit code
/// after printing the message (2: bad input).
int prepareRender(const RenderArgs& args, Scene& scene, RenderOptions& options);

int runRender(const RenderArgs& args);
int runBench(const BenchArgs& args);
int runInfo(const InfoArgs& args);
// `vct compare A B`: A the image under test, B the reference.
struct CompareArgs {
    std::string a, b;
    std::vector<std::string> direct;  // DA DB: also compare the indirect parts A − DA, B − DB
    std::string diffImage;            // |A − B|, or with diffSigned the signed picture
    bool diffSigned = false;  // signedDifferenceImage of the indirect parts (of A − B without --direct)
    std::optional<double> diffScale;  // the signed picture's saturation, W/(m²·sr); default B's mean
    std::string strip;                // A | B | the signed picture, one PNG or EXR
    float exposure = 0.0f;            // EV for A and B in the strip (a PNG)
    int block = 1;                    // the indirect metrics on N×N block means
};

int runCompare(const CompareArgs& args);

}  // namespace vct::cli
