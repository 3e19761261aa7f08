// The subcommands of the `vct` command line. Each returns the process exit code: 0 success,
// 2 bad input or runtime failure (the message on stderr names the file and the place).
#pragma once

#include <string>
#include <vector>

#include "vct/render/renderer.h"

namespace vct::cli {

struct RenderArgs {
    std::string scene;  // empty = the built-in Cornell box
    std::string output;
    std::string mode = "vct";
    int width = -1, height = -1, bounces = -1, voxelRes = -1;  // -1 = from the scene
    int spp = 0;
    int aa = 1;
    uint64_t seed = 1;
    float exposure = 0.0f;
    double timeLimit = 0.0;
    int level = -1;
    int anisotropic = -1;       // -1 = the scene's (default true); 0 / 1 from --anisotropic false / true
    double maxMemoryMiB = 0.0;  // 0 = the default: 3/4 of the machine's RAM
    int diffuseCones = -1;      // -1 = the default of RenderOptions
    float coneApertureDeg = -1.0f, stepFactor = -1.0f, maxDistance = -1.0f, aoStrength = -1.0f;
    bool stats = false;
};

struct InfoArgs {
    std::string scene;
    bool octree = false;
    int voxelRes = -1;
    bool anisotropic = true;
    double maxMemoryMiB = 0.0;
};

int runRender(const RenderArgs& args);
int runInfo(const InfoArgs& args);
int runCompare(const std::string& a, const std::string& b, const std::vector<std::string>& direct,
               const std::string& diffImage);

}  // namespace vct::cli
