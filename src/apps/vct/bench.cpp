// `vct bench`: times frames of a scene. The scene and the options are those of `vct render`
// (prepareRender); one untimed warm-up frame, then N timed frames; prints the median milliseconds
// per stage and per frame (text, or JSON with --json).
//
// What a frame is:
//   vct, ao:          a frame of a scene whose geometry holds still (renderFrames' path): the BVH,
//                     the light sampler and the octree (buildVctState: voxelize, build) are made
//                     once, untimed, and reported as "setup"; a frame is the G-buffer +
//                     renderVctFrame (inject, filter, [bounce], direct, gathers). A frame whose
//                     lights and geometry hold still re-uses the last frame's light (no
//                     injection, no filter); so that a frame costs what it costs with a moving
//                     light, the light of the last frame (forgetLastLight) and the lights'
//                     photons (VctState::injectionCache) are forgotten before each frame, and the
//                     frame injects and re-filters all the light.
//                     --static-light keeps it: the frame of a moving camera.
//                     A scene whose lights are animated moves them instead: frame K's lights
//                     are the animation's at t = K / fps, and the light of the last frame is
//                     kept, so that a frame costs what that motion costs (the injection of the
//                     moved lights, and the re-filter of what their light changed, while a
//                     static sky's or emitter's light is not filtered again). The camera and
//                     the meshes hold their t = 0 placement, so the G-buffer of the warm-up
//                     frame is kept, as renderFrames keeps it for a still camera (no "gbuffer"
//                     stage; JSON "gbuffer_kept"). Every other frame traces its G-buffer.
//   direct, reference: renderImage per frame (BVH included); stage "total" is its own time, plus
//                     whatever RenderStats::stageMs holds.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

#include <fmt/format.h>
#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "vct/core/simd.h"
#include "vct/render/camera.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"
#include "vct/render/ray_scene.h"
#include "vct/render/vct.h"
#include "vct/scene/animation.h"

namespace vct::cli {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

double msSince(Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct FrameTimes {
    double frameMs = 0.0;
    StageTimes stages;
};

}  // namespace

int runBench(const BenchArgs& args) {
    const RenderArgs& ra = args.render;
    const bool coneMode = ra.mode == "vct" || ra.mode == "ao";
    if (args.staticLight && !coneMode) return usage("--static-light applies to --mode vct and ao only");
    if (args.frames < 1 || args.frames > 10000)
        return fail(fmt::format("--frames {} is outside 1..10000", args.frames));
    if (!(ra.fps > 0.0) || !std::isfinite(ra.fps))
        return fail(fmt::format("--fps {} is not positive", ra.fps));
    Scene scene;
    RenderOptions options;
    if (const int code = prepareRender(ra, scene, options); code != 0) return code;
    options.progress = false;
    const std::string sceneName = isBuiltInScene(ra.scene) ? std::string("built-in scene") : ra.scene;
    if (scene.triangleCount() == 0) return fail(sceneName + ": the scene has no triangles");
    if (options.aa < 1 || options.aa > 4096)
        return fail(fmt::format("--aa {} is outside 1..4096", options.aa));

    StageTimes setup;
    std::vector<FrameTimes> frames;
    uint64_t coneLookups = 0, gatheredSamples = 0;  // the last frame's (the same every frame)
    uint64_t refilteredNodes = 0, octreeNodes = 0;  // the last frame's (VctState::refilteredNodes)
    bool animatedLights = false;
    if (coneMode) {
        Result<CameraFrame> camera = makeCameraFrame(scene.camera, options.width, options.height);
        if (!camera) return fail(sceneName + ": " + camera.error().message);
        // Frame K's lights at t = K / fps where they are animated (and --static-light is not set).
        animatedLights =
                !args.staticLight && std::any_of(scene.lights.begin(), scene.lights.end(),
                                                 [](const Light& l) { return l.animation != nullptr; });
        const std::vector<Light> baseLights = scene.lights;
        auto t0 = Clock::now();
        const RayScene rays(scene);  // reads scene.lights as they are when it injects
        const LightSampler lights(rays);
        setup["bvh"] = msSince(t0);
        Result<VctState> state = buildVctState(scene, vctOptions(options), &setup);
        if (!state) return fail(sceneName + ": " + state.error().message);
        octreeNodes = state->octree.nodes.size();
        GBuffer g;                                // re-used, as an interactive renderer would
        for (int k = 0; k <= args.frames; ++k) {  // frame 0: the warm-up
            if (animatedLights) {
                applyLightAnimation(baseLights, float(double(k) / ra.fps), scene.lights);
            } else if (!args.staticLight) {  // as if every light had moved
                forgetLastLight(*state);
                state->injectionCache.forgetLights();
            }
            FrameTimes f;
            t0 = Clock::now();
            if (!animatedLights || !g.holds(*camera, options.aa, options.seed)) {
                renderGBuffer(rays, *camera, options.aa, options.seed, g);
                f.stages["gbuffer"] = msSince(t0);
            }
            Result<Image> image = renderVctFrame(*state, rays, lights, g, &f.stages);
            f.frameMs = msSince(t0);
            if (!image) return fail(sceneName + ": " + image.error().message);
            // What the warm-up frame does once for the whole sequence (the emitter and sky gather
            // into the static voxels) is setup; the timed frames reuse it.
            if (k == 0 && f.stages.count("inject_emitters_sky"))
                setup["inject_emitters_sky"] = f.stages["inject_emitters_sky"];
            if (k > 0) frames.push_back(std::move(f));
            refilteredNodes = state->refilteredNodes;
            coneLookups = state->coneLookups;
            gatheredSamples = state->gatheredSamples;
        }
    } else {
        for (int k = 0; k <= args.frames; ++k) {
            FrameTimes f;
            RenderStats stats;
            const auto t0 = Clock::now();
            Result<Image> image = renderImage(scene, options, &stats);
            f.frameMs = msSince(t0);
            if (!image) return fail(sceneName + ": " + image.error().message);
            f.stages = stats.stageMs;
            f.stages["total"] = stats.seconds * 1e3;
            if (k > 0) frames.push_back(std::move(f));
        }
    }

    // Medians over the timed frames; a stage missing from a frame counts as 0 ms there.
    std::set<std::string> names;
    for (const FrameTimes& f : frames)
        for (const auto& [stage, ms] : f.stages) names.insert(stage);
    std::vector<double> frameMs;
    for (const FrameTimes& f : frames) frameMs.push_back(f.frameMs);
    json stages = json::object();
    for (const std::string& name : names) {
        std::vector<double> v;
        for (const FrameTimes& f : frames) {
            const auto it = f.stages.find(name);
            v.push_back(it == f.stages.end() ? 0.0 : it->second);
        }
        stages[name] = median(v);
    }
    const double frameMedian = median(frameMs);
    const int threads = tbb::this_task_arena::max_concurrency();

    if (args.json) {
        json j = {{"frame_ms", frameMedian},
                  {"stages", stages},
                  {"frames", args.frames},
                  {"threads", threads},
                  {"simd", simdPathName(activeSimdPath())},
                  {"mode", ra.mode},
                  {"width", options.width},
                  {"height", options.height},
                  {"voxel_res", coneMode ? json(options.voxelResolution) : json(nullptr)},
                  {"bounces", options.bounces},
                  {"scene", isBuiltInScene(ra.scene) ? std::string(kBuiltInSceneName) : ra.scene},
                  {"setup", setup}};
        if (coneMode) {
            j["static_light"] = args.staticLight;
            j["light_animation"] = animatedLights;
            if (animatedLights) j["fps"] = ra.fps;
            j["gbuffer_kept"] = animatedLights;
            j["refiltered_nodes"] = refilteredNodes;
            j["octree_nodes"] = octreeNodes;
            j["gather_scale"] = options.cones.gatherScale;
            j["photon_spacing"] = options.cones.photonSpacing;
            j["sky_light"] = options.cones.skyFromCones ? "cones" : "rays";
            j["cone_lookups"] = coneLookups;
            j["gathered_samples"] = gatheredSamples;
        } else
            j["spp"] = options.spp > 0 ? options.spp : defaultSpp(options.mode);
        std::printf("%s\n", j.dump(2, ' ', false, json::error_handler_t::replace).c_str());
        return 0;
    }
    const std::string res = coneMode ? fmt::format(", R = {}", options.voxelResolution) : std::string();
    std::printf(
            "vct bench: %s, --mode %s, %dx%d%s, %d bounce(s), %d timed frame(s) after 1 warm-up, "
            "%d threads, %s kernels\n",
            sceneName.c_str(), ra.mode.c_str(), options.width, options.height, res.c_str(), options.bounces,
            args.frames, threads, simdPathName(activeSimdPath()));
    if (animatedLights)
        std::printf(
                "vct bench: the lights move as animated, at %g frames/s; the still camera's G-buffer is "
                "kept\n",
                ra.fps);
    for (const auto& [stage, ms] : setup) std::printf("vct: setup  %-20s %10.1f ms\n", stage.c_str(), ms);
    for (const auto& [stage, ms] : stages.items())
        std::printf("vct: median %-20s %10.1f ms\n", stage.c_str(), ms.get<double>());
    if (coneMode && gatheredSamples > 0)
        std::printf("vct: gather: %llu surface samples, %.1f octree lookups each\n",
                    static_cast<unsigned long long>(gatheredSamples),
                    double(coneLookups) / double(gatheredSamples));
    std::printf("vct: median %-20s %10.1f ms (min %.1f, max %.1f)\n", "frame", frameMedian,
                *std::min_element(frameMs.begin(), frameMs.end()),
                *std::max_element(frameMs.begin(), frameMs.end()));
    return 0;
}

}  // namespace vct::cli
