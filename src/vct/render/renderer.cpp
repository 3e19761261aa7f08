#include "vct/render/renderer.h"

#include <chrono>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include "vct/reference/path_tracer.h"
#include "vct/render/direct.h"
#include "vct/render/gbuffer.h"
#include "vct/render/vct.h"
#include "vct/render/voxel_view.h"

namespace vct {

int defaultSpp(RenderMode mode) {
    return mode == RenderMode::Reference ? 64 : 16;
}

Result<Image> renderImage(const Scene& scene, const RenderOptions& options, RenderStats* stats) {
    if (scene.triangleCount() == 0) return Error{"the scene has no triangles"};
    Result<CameraFrame> camera = makeCameraFrame(scene.camera, options.width, options.height);
    if (!camera) return camera.error();
    if (options.spp < 0) return Error{fmt::format("--spp {} is negative", options.spp)};
    if (options.aa < 1 || options.aa > 4096)
        return Error{fmt::format("--aa {} is outside 1..4096", options.aa)};
    if (options.bounces < 0 || options.bounces > 64)
        return Error{fmt::format("--bounces {} is outside 0..64", options.bounces)};

    const auto start = std::chrono::steady_clock::now();
    const RayScene rays(scene);
    const LightSampler lights(rays);
    const int spp = options.spp > 0 ? options.spp : defaultSpp(options.mode);
    Image image;
    RenderStats local;
    if (options.mode == RenderMode::Vct || options.mode == RenderMode::Ao) {
        const auto g0 = std::chrono::steady_clock::now();
        const GBuffer g = renderGBuffer(rays, *camera, options.aa, options.seed);
        VctOptions vo;
        vo.voxelResolution = options.voxelResolution;
        vo.bounces = options.bounces;
        vo.cones = options.cones;
        vo.aoOnly = options.mode == RenderMode::Ao;
        vo.lightSamples = spp;
        vo.seed = options.seed;
        vo.maxMemoryBytes = options.maxMemoryBytes;
        StageTimes times;
        times["gbuffer"] =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - g0).count();
        Result<Image> img = renderVct(scene, rays, lights, g, vo, &times);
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

}  // namespace vct
