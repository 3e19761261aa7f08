// The render modes behind `vct render`. Each mode is a list of passes over plain data:
//   direct:    G-buffer → direct light (exact delta lights; emitters and sky sampled)
//   reference: the unidirectional path tracer (reference/path_tracer.h)
//   vct:       G-buffer → the voxel cone tracing pipeline of render/vct.h (the default)
//   ao:        G-buffer → octree → ambient occlusion from the diffuse cones
//   voxels:    voxelize → octree → filter → a ray-marched view of one level (debug)
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "vct/core/result.h"
#include "vct/image/image.h"
#include "vct/scene/scene.h"

namespace vct {

enum class RenderMode { Vct, Ao, Direct, Reference, Voxels };

struct RenderOptions {
    RenderMode mode = RenderMode::Vct;
    int width = 640;
    int height = 360;
    int bounces = 1;  // reflections after light leaves its source (reference mode)
    int spp = 0;      // 0 = the mode's default (direct: 16 light samples, reference: 64 paths)
    int aa = 1;       // primary samples per pixel in direct mode (1 = the pixel centre)
    uint64_t seed = 1;
    double timeLimitS = 0;        // reference: stop after the pass that crosses it (0 = none)
    bool progress = false;        // progress on stderr
    int voxelResolution = 256;    // R for the modes that build an octree
    int level = -1;               // voxels: the level shown (-1 = the leaf level)
    uint64_t maxMemoryBytes = 0;  // octree pools limit (0 = none)
    ConeSettings cones;           // vct, ao (and anisotropic for voxels); see render/vct.h
};

int defaultSpp(RenderMode mode);

struct VctOptions;
/// The cone tracer's options (render/vct.h) for these render options: what renderImage and the
/// frame loop give buildVctState.
VctOptions vctOptions(const RenderOptions& options);

struct RenderStats {
    int samplesPerPixel = 0;  // reference: completed paths per pixel
    double seconds = 0.0;
    uint64_t rays = 0;  // reference: primary + secondary + shadow rays traced (approximate)
    std::map<std::string, double> stageMs;  // vct, ao: milliseconds per stage
};

/// Renders the scene; errors for a degenerate camera, an empty scene or bad sizes.
Result<Image> renderImage(const Scene& scene, const RenderOptions& options, RenderStats* stats = nullptr);

/// The scene at the instant t (seconds) of its animation (scene/animation.h), into `out`.
void sceneAtTime(const Scene& scene, double t, Scene& out);

/// Frames first..last of an animated scene; frame K is the instant K / fps.
struct FrameRange {
    int first = 0;
    int last = 0;
    double fps = 24.0;
};

/// Receives each finished frame in order; an error stops the sequence.
using FrameSink = std::function<Status(int frame, const Image& image, const RenderStats& stats)>;

/// Renders the frames in order. In --mode vct and ao one octree serves the whole sequence: each
/// frame re-injects the light and re-filters only what changed (render/vct.h VctState), so moving
/// lights and a moving camera cost a frame's light and gather only; dynamic meshes are voxelized
/// again and replace the octree's dynamic part (octree/dynamic.h), and the BVH is rebuilt for
/// them. Other modes render each instant on its own. A frame equals renderImage of sceneAtTime at
/// its instant (within float rounding where dynamic and static geometry share voxel cells).
Status renderFrames(const Scene& scene, const RenderOptions& options, const FrameRange& range,
                    const FrameSink& sink);

}  // namespace vct
