#include "vct/render/renderer.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include "vct/reference/path_tracer.h"
#include "vct/render/camera.h"
#include "vct/render/direct.h"
#include "vct/render/gbuffer.h"
#include "vct/render/vct.h"
#include "vct/render/voxel_view.h"

namespace vct {

int defaultSpp(RenderMode mode) {
    return mode == RenderMode::Reference ? 64 : 16;
}

namespace {

Status checkOptions(const Scene& scene, const RenderOptions& options) {
    if (scene.triangleCount() == 0) return Error{"the scene has no triangles"};
    if (options.spp < 0) return Error{fmt::format("--spp {} is negative", options.spp)};
    if (options.aa < 1 || options.aa > 4096)
        return Error{fmt::format("--aa {} is outside 1..4096", options.aa)};
    if (options.bounces < 0 || options.bounces > 64)
        return Error{fmt::format("--bounces {} is outside 0..64", options.bounces)};
    return Ok{};
}

}  // namespace

VctOptions vctOptions(const RenderOptions& options) {
    VctOptions vo;
    vo.voxelResolution = options.voxelResolution;
    vo.bounces = options.bounces;
    vo.cones = options.cones;
    vo.aoOnly = options.mode == RenderMode::Ao;
    vo.lightSamples = options.spp > 0 ? options.spp : defaultSpp(options.mode);
    vo.seed = options.seed;
    vo.maxMemoryBytes = options.maxMemoryBytes;
    return vo;
}

namespace {

double msSince(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Result<Image> renderImage(const Scene& scene, const RenderOptions& options, RenderStats* stats) {
    if (Status s = checkOptions(scene, options); !s) return s.error();
    Result<CameraFrame> camera = makeCameraFrame(scene.camera, options.width, options.height);
    if (!camera) return camera.error();

    const auto start = std::chrono::steady_clock::now();
    const RayScene rays(scene);
    const LightSampler lights(rays);
    const int spp = options.spp > 0 ? options.spp : defaultSpp(options.mode);
    Image image;
    RenderStats local;
    if (options.mode == RenderMode::Vct || options.mode == RenderMode::Ao) {
        const auto g0 = std::chrono::steady_clock::now();
        const GBuffer g = renderGBuffer(rays, *camera, options.aa, options.seed);
        StageTimes times;
        times["gbuffer"] = msSince(g0);
        Result<Image> img = renderVct(scene, rays, lights, g, vctOptions(options), &times);
        if (!img) return img.error();
        image = std::move(img).value();
        local.samplesPerPixel = options.aa;
        local.stageMs = times;
    } else if (options.mode == RenderMode::Direct) {
        const GBuffer g = renderGBuffer(rays, *camera, options.aa, options.seed);
        image = shadeDirect(rays, lights, g, spp, options.seed);
        local.samplesPerPixel = options.aa;
    } else if (options.mode == RenderMode::Voxels) {
        OctreeOptions oo;
        oo.anisotropic = options.cones.anisotropic;
        oo.maxBytes = options.maxMemoryBytes;
        oo.color = true;  // the view shows the colour seen along each ray
        Result<Octree> octree = buildSceneOctree(scene, options.voxelResolution, oo);
        if (!octree) return octree.error();
        const int level = options.level < 0 ? octree->leafLevel : options.level;
        if (level > octree->leafLevel)
            return Error{fmt::format("--level {} is deeper than the leaf level {} (R = {})", level,
                                     octree->leafLevel, options.voxelResolution)};
        image = renderVoxelView(*octree, *camera, level, options.cones.anisotropic);
        local.samplesPerPixel = 1;
    } else {
        PathTracerOptions pt;
        pt.spp = spp;
        pt.bounces = options.bounces;
        pt.seed = options.seed;
        pt.timeLimitS = options.timeLimitS;
        pt.progress = options.progress;
        PathTracerResult r = renderReference(rays, lights, *camera, pt);
        image = std::move(r.image);
        local.samplesPerPixel = r.samplesPerPixel;
        local.rays = r.rays;
    }
    local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = local;
    return image;
}

void sceneAtTime(const Scene& scene, double t, Scene& out) {
    out = scene;
    applyAnimation(scene, float(t), out);
}

Status renderFrames(const Scene& scene, const RenderOptions& options, const FrameRange& range,
                    const FrameSink& sink) {
    if (Status s = checkOptions(scene, options); !s) return s;
    if (!(range.fps > 0.0) || !std::isfinite(range.fps))
        return Error{fmt::format("--fps {} is not a positive number", range.fps)};
    if (range.last < range.first)
        return Error{
                fmt::format("--frames {}:{}: the last frame is before the first", range.first, range.last)};
    const bool dynamicMeshes = scene.hasDynamicMeshes();
    // One octree for the whole sequence: static, or with a dynamic part updated every frame.
    const bool shareOctree = options.mode == RenderMode::Vct || options.mode == RenderMode::Ao;
    Scene now = scene;  // the instant's scene, updated in place (its address stays: rays refers to it)
    std::optional<VctState> state;
    // While the geometry holds still, so do the BVH and the emitter tables: built once. Delta
    // lights are read from `now` when sampled, so their animation shows.
    std::unique_ptr<const RayScene> rays;
    std::unique_ptr<const LightSampler> lights;
    GBuffer g;  // its memory re-used from frame to frame
    for (int frame = range.first; frame <= range.last; ++frame) {
        const auto start = std::chrono::steady_clock::now();
        applyAnimation(scene, float(double(frame) / range.fps), now);
        RenderStats stats;
        Image image;
        if (!shareOctree) {
            Result<Image> img = renderImage(now, options, &stats);
            if (!img) return Error{fmt::format("frame {}: {}", frame, img.error().message)};
            image = std::move(img).value();
        } else {
            Result<CameraFrame> camera = makeCameraFrame(now.camera, options.width, options.height);
            if (!camera) return Error{fmt::format("frame {}: {}", frame, camera.error().message)};
            StageTimes times;
            auto t0 = std::chrono::steady_clock::now();
            bool newGeometry = false;
            if (!rays || dynamicMeshes) {
                // Moving meshes: the BVH and the emitter tables of this instant.
                lights.reset();
                rays = std::make_unique<const RayScene>(now);
                lights = std::make_unique<const LightSampler>(*rays);
                times["rays"] = msSince(t0);
                t0 = std::chrono::steady_clock::now();
                newGeometry = true;
            }
            // A still camera over still geometry sees what it saw: the last frame's G-buffer.
            if (newGeometry || !g.holds(*camera, options.aa, options.seed)) {
                renderGBuffer(*rays, *camera, options.aa, options.seed, g);
                times["gbuffer"] = msSince(t0);
            }
            if (!state) {
                Result<VctState> built = buildVctState(now, vctOptions(options), &times);
                if (!built) return built.error();
                state = std::move(built).value();
            } else if (Status s = updateVctState(*state, now, &times); !s) {
                return Error{fmt::format("frame {}: {}", frame, s.error().message)};
            }
            Result<Image> img = renderVctFrame(*state, *rays, *lights, g, &times);
            if (!img) return Error{fmt::format("frame {}: {}", frame, img.error().message)};
            image = std::move(img).value();
            stats.samplesPerPixel = options.aa;
            stats.stageMs = times;
        }
        stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (Status s = sink(frame, image, stats); !s) return s;
    }
    return Ok{};
}

}  // namespace vct
