// vct: render, inspect and compare. Exit codes: 0 success, 1 usage, 2 bad input or failure.
#include <CLI/CLI.hpp>

#include "commands.h"

namespace {

// The scene and the render options that `vct render` and `vct bench` share.
void addSceneOptions(CLI::App* cmd, vct::cli::RenderArgs& r) {
    cmd->add_option("scene", r.scene,
                    "Scene JSON, or a bare .obj/.gltf/.glb (default, or 'cornell': the built-in Cornell "
                    "box)");
    cmd->add_option("--width", r.width, "Image width in pixels (default: the scene's, else 640)");
    cmd->add_option("--height", r.height, "Image height in pixels (default: the scene's, else 360)");
    cmd->add_option("--spp", r.spp, "reference: paths per pixel (64); direct: light samples per pixel (16)");
    cmd->add_option("--aa", r.aa, "direct: jittered primary samples per pixel (1 = the pixel centre)");
    cmd->add_option("--bounces", r.bounces, "Reflections after light leaves its source (default 1)");
    cmd->add_option("--voxel-res", r.voxelRes, "Finest voxel resolution R, a power of two in 16..1024");
    cmd->add_option("--seed", r.seed, "Random seed (renders are deterministic for a seed)");
    cmd->add_option("--anisotropic", r.anisotropic, "true | false: 6 directional values on inner levels")
            ->transform(CLI::CheckedTransformer(std::map<std::string, int>{{"true", 1}, {"false", 0}}));
    cmd->add_option("--max-memory", r.maxMemoryMiB, "Octree pool limit in MiB (default: 3/4 of the RAM)");
    cmd->add_option("--diffuse-cones", r.diffuseCones, "vct: diffuse cones per pixel (default 6)");
    cmd->add_option("--cone-aperture-deg", r.coneApertureDeg,
                    "vct: full angle of the diffuse cones (default 60)");
    cmd->add_option("--step-factor", r.stepFactor, "vct: cone step / cone diameter (default 0.5)");
    cmd->add_option("--max-distance", r.maxDistance,
                    "vct: cone length in metres (default: the region diagonal)");
    cmd->add_option("--ao-strength", r.aoStrength,
                    "vct: 0..1, darken indirect diffuse light by AO (default 0)");
    cmd->add_option("--gather-scale", r.gatherScale,
                    "vct: 1, 2 or 4: the diffuse cones at 1/N of the resolution, upsampled by depth and "
                    "normals (default 1)");
    cmd->add_option("--photon-spacing", r.photonSpacing,
                    "vct: cells between a light view's photons, 0.25..2 (default 0.5; 1 traces a quarter "
                    "of them)");
    cmd->add_option("--sky-light", r.skyLight,
                    "vct: rays (default): the sky's light on surfaces by shadow rays; cones: from the cones' "
                    "unoccluded part")
            ->check(CLI::IsMember({"rays", "cones"}));
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"vct: real-time global illumination by voxel cone tracing (CPU reference backend)", "vct"};
    app.set_version_flag("--version", std::string("vct ") + VCT_VERSION);
    app.require_subcommand(1);

    vct::cli::RenderArgs r;
    CLI::App* render = app.add_subcommand("render", "Render a scene (default: the built-in Cornell box)");
    addSceneOptions(render, r);
    render->add_option("-o,--output", r.output, "Output image (.png or .exr); default out/<scene>.png");
    render->add_option("--mode", r.mode, "vct (default) | ao | direct | reference | voxels")
            ->check(CLI::IsMember({"vct", "ao", "direct", "reference", "voxels"}));
    render->add_option("--exposure", r.exposure, "PNG exposure in EV (pixel × 2^EV)");
    render->add_option("--time-limit", r.timeLimit,
                       "reference: stop after this many seconds with what it has");
    render->add_option("--level", r.level,
                       "voxels: the octree level shown (0 = root; default the leaf level)");
    render->add_flag("--stats", r.stats, "Print milliseconds per stage");
    render->add_option("--stats-json", r.statsJson, "Write per-frame milliseconds per stage as JSON");
    render->add_option("--frames", r.frames,
                       "A:B: render frames A..B of the animation (frame K at t = K / fps) to an output "
                       "name with a %d pattern, e.g. out/frame_%04d.png");
    render->add_option("--frame", r.frame, "Render frame K of the animation alone (t = K / fps)");
    render->add_option("--fps", r.fps, "Frames per second of --frames / --frame (default 24)");

    vct::cli::BenchArgs ba;
    CLI::App* bench = app.add_subcommand(
            "bench",
            "Time frames of a scene (default: the built-in Cornell box): one untimed warm-up frame, "
            "then the median milliseconds per stage and per frame");
    addSceneOptions(bench, ba.render);
    bench->add_option("--mode", ba.render.mode, "vct (default) | ao | direct | reference")
            ->check(CLI::IsMember({"vct", "ao", "direct", "reference"}));
    bench->add_option("--frames", ba.frames, "Timed frames after the warm-up frame (default 5)");
    bench->add_flag("--json", ba.json,
                    "Print {frame_ms, stages, frames, threads, mode, width, height, voxel_res, ...} "
                    "as JSON");
    bench->add_flag("--static-light", ba.staticLight,
                    "vct, ao: keep the light between frames (re-filter only what it changed); by default "
                    "every frame re-filters the light as after a moving light");
    bench->add_option(
            "--fps", ba.render.fps,
            "vct, ao: a scene with animated lights moves them, frame K at t = K / fps (default 24), "
            "and each frame re-filters what their motion changed");

    vct::cli::InfoArgs ia;
    CLI::App* info = app.add_subcommand("info", "Print facts about a scene as JSON");
    info->add_option("scene", ia.scene, "Scene JSON, or a bare .obj/.gltf/.glb")->required();
    info->add_flag("--octree", ia.octree, "Build the sparse voxel octree and report it");
    info->add_option("--voxel-res", ia.voxelRes, "Finest voxel resolution R (default: the scene's)");
    info->add_option("--anisotropic", ia.anisotropic, "true | false");
    info->add_option("--max-memory", ia.maxMemoryMiB, "Octree pool limit in MiB (default: 3/4 of the RAM)");

    vct::cli::CompareArgs ca;
    CLI::App* compare = app.add_subcommand("compare", "Compare image A against reference B (JSON)");
    compare->add_option("a", ca.a, "Image under test (.exr for linear radiance)")->required();
    compare->add_option("b", ca.b, "Reference image")->required();
    compare->add_option("--direct", ca.direct,
                        "DA DB: also compare the indirect parts A−DA against B−DB, and report the grain of "
                        "each")
            ->expected(2);
    CLI::Option* diffImage =
            compare->add_option("--diff-image", ca.diffImage, "Write |A − B| per pixel (.png or .exr)");
    compare->add_flag("--diff-signed", ca.diffSigned,
                      "--diff-image writes the signed difference of the indirect parts (of A − B without "
                      "--direct): red where A is brighter, blue where darker, saturated at B's mean")
            ->needs(diffImage);
    compare->add_option("--diff-scale", ca.diffScale,
                        "The signed difference's saturation in W/(m²·sr) (default: B's mean of what it "
                        "shows; for a black reference)");
    compare->add_option("--strip", ca.strip,
                        "Write A | B | the signed difference side by side (.png or .exr)");
    compare->add_option("--exposure", ca.exposure, "--strip: A and B multiplied by 2^EV (default 0)");
    compare->add_option("--block", ca.block,
                        "With --direct: compare the indirect parts as means of N×N pixel blocks (a noisy "
                        "reference's per-pixel noise averages out)");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 1;
    }
    try {
        if (*render) return vct::cli::runRender(r);
        if (*bench) return vct::cli::runBench(ba);
        if (*info) return vct::cli::runInfo(ia);
        if (*compare) return vct::cli::runCompare(ca);
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "vct: error: out of memory\n");
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "vct: error: %s\n", e.what());
        return 2;
    }
    return 1;
}
