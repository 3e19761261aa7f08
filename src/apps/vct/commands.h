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
    std::optional<float> coneApertureDeg, stepFactor, maxDistance, aoStrength;
    bool stats = false;
    // Animation (docs/scene-format.md): --frames A:B renders frames A..B into an output name with a
    // %d pattern (frame K is the instant K / fps); --frame K renders frame K alone, from scratch.
    std::string frames;
    std::optional<int> frame;
    double fps = 24.0;
    std::string statsJson;  // per-frame stage times as JSON
};

struct InfoArgs {
    std::string scene;
    bool octree = false;
    std::optional<int> voxelRes;  // default: the scene's
    bool anisotropic = true;
    std::optional<double> maxMemoryMiB;
};

int runRender(const RenderArgs& args);
int runInfo(const InfoArgs& args);
int runCompare(const std::string& a, const std::string& b, const std::vector<std::string>& direct,
               const std::string& diffImage, int block = 1);

}  // namespace vct::cli
