#include "commands.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <span>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include "vct/image/metrics.h"
#include "vct/octree/octree.h"
#include "vct/scene/load.h"

namespace vct::cli {

int fail(const std::string& message) {
    std::fprintf(stderr, "vct: error: %s\n", message.c_str());
    return 2;
}

int usage(const std::string& message) {
    std::fprintf(stderr, "vct: usage error: %s\n", message.c_str());
    return 1;
}

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string lowerExtension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

// File names need not be UTF-8 (nor mesh or material names); JSON must be, so invalid bytes
// are printed as U+FFFD instead of failing the command.
void printJson(const json& j) {
    std::printf("%s\n", j.dump(2, ' ', false, json::error_handler_t::replace).c_str());
}

json vec3Json(vec3 v) {
    return json::array({v.x, v.y, v.z});
}

bool isPowerOfTwoInRange(int r) {
    return r >= 16 && r <= 1024 && (r & (r - 1)) == 0;
}

// --max-memory in MiB: positive and finite, and less than 2^44 MiB so that its bytes fit 64 bits.
Status checkMaxMemory(std::optional<double> mib) {
    if (mib && !(*mib > 0.0 && *mib < 0x1p44))
        return Error{fmt::format("--max-memory {} is not a positive number of MiB below 2^44", *mib)};
    return Ok{};
}

// --max-memory in bytes; left out, 3/4 of the machine's physical memory.
uint64_t memoryLimitBytes(std::optional<double> mib) {
    if (mib) return uint64_t(*mib * 1048576.0);
    const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && pageSize > 0 ? uint64_t(pages) * uint64_t(pageSize) / 4 * 3 : 0;
}

json octreeJson(const Octree& o, const OctreeTimings& t) {
    json perLevel = json::array();
    size_t bricks = 0;
    for (int l = 0; l < o.levels(); ++l) {
        const uint32_t b = o.levelBrickStart[size_t(l) + 1] - o.levelBrickStart[size_t(l)];
        perLevel.push_back({{"level", l}, {"nodes", o.levelNodeCount(l)}, {"bricks", b}});
        bricks += b;
    }
    const BrickPool& b = o.bricks;
    const size_t samples = b.surface.size();
    json attributes = {{"surface", samples * sizeof(svo::SurfaceRecord)},
                       {"light", samples * sizeof(svo::LightRecord)},
                       {"color", b.color.size() * sizeof(Half3)},
                       {"lit", b.lit.size()},
                       {"directional", o.directional.bytes()}};
    // A dense R³ grid of the same records (one sample per cell) with its mip pyramid (×8/7), plus
    // for anisotropic octrees 6 directional values per inner-level sample.
    const double r3 = std::pow(double(o.grid.resolution), 3.0);
    const double colorBytes = b.hasColor() ? double(svo::kColorBytes) : 0.0;
    double dense = r3 * (double(svo::kSampleBytes) + colorBytes) * 8.0 / 7.0;
    if (o.anisotropic) dense += r3 / 7.0 * svo::kFaces * (double(svo::kDirectionalSampleBytes) + colorBytes);
    const size_t brickBytes = b.bytes() + o.directional.bytes();
    return {{"resolution", o.grid.resolution},
            {"levels", o.levels()},
            {"anisotropic", o.anisotropic},
            {"region", {{"min", vec3Json(o.grid.origin)}, {"size", o.grid.size}}},
            {"fragments", o.fragments},
            {"nodes", o.nodes.size()},
            {"bricks", bricks},
            {"per_level", perLevel},
            {"bytes",
             {{"node_pool", o.nodeBytes()},
              {"brick_pool", brickBytes},
              {"total", o.nodeBytes() + brickBytes},
              {"per_attribute", attributes}}},
            {"dense_bytes", dense},
            {"ms", {{"voxelize", t.voxelizeMs}, {"build", t.buildMs}, {"filter", t.filterMs}}}};
}

// The one printf-style integer conversion of an output name ("%d", "%04d"), as [begin, end) and
// its zero-padded width; nullopt when there is none.
struct FramePattern {
    size_t begin = 0, end = 0;
    int width = 0;
};
std::optional<FramePattern> findFramePattern(const std::string& name) {
    for (size_t i = name.find('%'); i != std::string::npos; i = name.find('%', i + 1)) {
        size_t j = i + 1;
        int width = 0;
        while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j])) && width < 100)
            width = width * 10 + (name[j++] - '0');
        if (j < name.size() && name[j] == 'd') return FramePattern{i, j + 1, width};
    }
    return std::nullopt;
}

std::string frameName(const std::string& name, const FramePattern& p, int frame) {
    return name.substr(0, p.begin) + fmt::format("{:0{}d}", frame, p.width) + name.substr(p.end);
}

// One frame's record of --stats-json: the stages as named in the code, plus the issue's
// aggregates: octree (voxelize + build; 0 when the frame reused the octree) and gather (the
// per-pixel cones: their plan, diffuse + glossy, or AO).
json frameStatsJson(int frame, const RenderStats& stats) {
    json ms = json::object();
    double octree = 0.0, gather = 0.0;
    for (const auto& [stage, v] : stats.stageMs) {
        ms[stage] = v;
        if (stage == "voxelize" || stage == "build") octree += v;
        if (stage == "gather_plan" || stage == "gather_diffuse" || stage == "gather_glossy" || stage == "ao")
            gather += v;
    }
    ms["octree"] = octree;
    ms["gather"] = gather;
    return {{"frame", frame}, {"ms", ms}, {"total_ms", stats.seconds * 1e3}};
}

}  // namespace

bool isBuiltInScene(const std::string& scene) {
    std::error_code ec;
    return scene.empty() || (scene == kBuiltInSceneName && !fs::exists(scene, ec));
}

int prepareRender(const RenderArgs& args, Scene& scene, RenderOptions& options) {
    if (isBuiltInScene(args.scene)) {
        scene = makeCornellBox();
    } else {
        Result<Scene> loaded = loadScene(args.scene);
        if (!loaded) return fail(loaded.error().message);
        scene = std::move(loaded).value();
    }
    // Command-line overrides, validated like the scene file's values.
    scene.render.width = args.width.value_or(scene.render.width);
    scene.render.height = args.height.value_or(scene.render.height);
    scene.render.bounces = args.bounces.value_or(scene.render.bounces);
    scene.render.voxelResolution = args.voxelRes.value_or(scene.render.voxelResolution);
    const RenderSettings& rs = scene.render;
    if (rs.width < 1 || rs.width > 16384 || rs.height < 1 || rs.height > 16384)
        return fail(fmt::format("--width/--height {}x{}: each must be in 1..16384", rs.width, rs.height));
    if (rs.bounces < 0 || rs.bounces > 64)
        return fail(fmt::format("--bounces {} is outside 0..64", rs.bounces));
    if (!isPowerOfTwoInRange(rs.voxelResolution))
        return fail(fmt::format("--voxel-res {} is not a power of two in 16..1024", rs.voxelResolution));
    if (args.spp < 0) return fail(fmt::format("--spp {} is negative", args.spp));
    if (!(args.timeLimit >= 0.0)) return fail(fmt::format("--time-limit {} is negative", args.timeLimit));
    if (!std::isfinite(args.exposure)) return fail("--exposure is not finite");

    const std::map<std::string, RenderMode> modes = {{"vct", RenderMode::Vct},
                                                     {"ao", RenderMode::Ao},
                                                     {"direct", RenderMode::Direct},
                                                     {"reference", RenderMode::Reference},
                                                     {"voxels", RenderMode::Voxels}};
    options.mode = modes.at(args.mode);
    // Cone options: the scene's render block (validated when read), then the flags, validated alike.
    if (args.diffuseCones && (*args.diffuseCones < 1 || *args.diffuseCones > 64))
        return fail(fmt::format("--diffuse-cones {} is outside 1..64", *args.diffuseCones));
    if (args.coneApertureDeg && !(*args.coneApertureDeg > 0.0f && *args.coneApertureDeg < 180.0f))
        return fail(fmt::format("--cone-aperture-deg {} is outside (0, 180)", *args.coneApertureDeg));
    if (args.stepFactor && !(*args.stepFactor >= 0.05f && *args.stepFactor <= 4.0f))
        return fail(fmt::format("--step-factor {} is outside 0.05..4", *args.stepFactor));
    if (args.maxDistance && (!(*args.maxDistance >= 0.0f) || !std::isfinite(*args.maxDistance)))
        return fail(fmt::format("--max-distance {} is negative or not finite", *args.maxDistance));
    if (args.aoStrength && !(*args.aoStrength >= 0.0f && *args.aoStrength <= 1.0f))
        return fail(fmt::format("--ao-strength {} is outside 0..1", *args.aoStrength));
    if (args.gatherScale && *args.gatherScale != 1 && *args.gatherScale != 2 && *args.gatherScale != 4)
        return fail(fmt::format("--gather-scale {} is not 1, 2 or 4", *args.gatherScale));
    if (args.photonSpacing &&
        !(*args.photonSpacing >= kMinPhotonSpacing && *args.photonSpacing <= kMaxPhotonSpacing))
        return fail(fmt::format("--photon-spacing {} is outside {}..{}", *args.photonSpacing,
                                kMinPhotonSpacing, kMaxPhotonSpacing));
    if (args.level && *args.level < 0) return fail(fmt::format("--level {} is negative", *args.level));
    if (Status s = checkMaxMemory(args.maxMemoryMiB); !s) return fail(s.error().message);
    options.cones = rs.cones;
    options.cones.diffuseCones = args.diffuseCones.value_or(options.cones.diffuseCones);
    options.cones.apertureDeg = args.coneApertureDeg.value_or(options.cones.apertureDeg);
    options.cones.stepFactor = args.stepFactor.value_or(options.cones.stepFactor);
    options.cones.maxDistance = args.maxDistance.value_or(options.cones.maxDistance);
    options.cones.aoStrength = args.aoStrength.value_or(options.cones.aoStrength);
    options.cones.gatherScale = args.gatherScale.value_or(options.cones.gatherScale);
    options.cones.photonSpacing = args.photonSpacing.value_or(options.cones.photonSpacing);
    if (args.skyLight) options.cones.skyFromCones = *args.skyLight == "cones";
    if (args.anisotropic) options.cones.anisotropic = *args.anisotropic == 1;
    options.voxelResolution = rs.voxelResolution;
    options.level = args.level.value_or(-1);  // -1: the leaf level
    options.maxMemoryBytes = memoryLimitBytes(args.maxMemoryMiB);
    options.width = rs.width;
    options.height = rs.height;
    options.bounces = rs.bounces;
    options.spp = args.spp;
    options.aa = args.aa;
    options.seed = args.seed;
    options.timeLimitS = args.timeLimit;
    return 0;
}

int runRender(const RenderArgs& args) {
    std::string output = args.output;
    if (output.empty())
        output = "out/" + (args.scene.empty() ? std::string("demo") : fs::path(args.scene).stem().string()) +
                 ".png";
    const std::string ext = lowerExtension(output);
    if (ext != ".png" && ext != ".exr")
        return fail(fmt::format("{}: unsupported output format '{}' (use .png or .exr)", output, ext));

    Scene scene;
    RenderOptions options;
    if (const int code = prepareRender(args, scene, options); code != 0) return code;
    const RenderSettings& rs = scene.render;
    options.progress = true;
    const std::string sceneName = isBuiltInScene(args.scene) ? std::string("built-in scene") : args.scene;

    // Which instants: one still (t = 0, or frame K at K / fps) or a sequence.
    const std::optional<FramePattern> pattern = findFramePattern(output);
    if (!(args.fps > 0.0) || !std::isfinite(args.fps))
        return fail(fmt::format("--fps {} is not positive", args.fps));
    if (!args.frames.empty() && args.frame) return usage("--frames and --frame exclude each other");
    FrameRange range;
    range.fps = args.fps;
    if (!args.frames.empty()) {
        int a = 0, b = 0;
        char colon = 0, rest = 0;
        if (std::sscanf(args.frames.c_str(), "%d%c%d%c", &a, &colon, &b, &rest) != 3 || colon != ':')
            return usage(fmt::format("--frames {}: expected A:B, two frame numbers", args.frames));
        if (a < 0 || b < a || b - a > 1000000)
            return usage(
                    fmt::format("--frames {}: need 0 <= A <= B (at most a million frames)", args.frames));
        if (!pattern)
            return usage(
                    fmt::format("--frames: the output name {} has no %d pattern for the frame number "
                                "(e.g. out/frame_%04d.png)",
                                output));
        range.first = a;
        range.last = b;
    } else if (args.frame) {
        if (*args.frame < 0) return usage(fmt::format("--frame {} is negative", *args.frame));
        range.first = range.last = *args.frame;
    }
    const bool sequence = !args.frames.empty();
    const fs::path parent = fs::path(output).parent_path();
    std::error_code ec;
    if (!parent.empty()) fs::create_directories(parent, ec);

    json frames = json::array();
    auto writeFrame = [&](int frame, const Image& image, const RenderStats& stats) -> Status {
        const std::string name =
                pattern && (sequence || args.frame) ? frameName(output, *pattern, frame) : output;
        if (Status s = writeImage(name, image, WriteOptions{.exposureEv = args.exposure}); !s) return s;
        if (args.stats) {
            if (sequence) std::printf("vct: frame %d\n", frame);
            for (const auto& [stage, ms] : stats.stageMs)
                std::printf("vct: %-20s %9.1f ms\n", stage.c_str(), ms);
        }
        std::string rate;
        if (stats.rays > 0 && stats.seconds > 0.0)
            rate = fmt::format(", {:.2f} Mrays/s", double(stats.rays) / stats.seconds * 1e-6);
        std::printf("vct: wrote %s (%dx%d, %s, %d spp, %.2f s%s)\n", name.c_str(), rs.width, rs.height,
                    args.mode.c_str(), stats.samplesPerPixel, stats.seconds, rate.c_str());
        std::fflush(stdout);
        frames.push_back(frameStatsJson(frame, stats));
        return Ok{};
    };
    if (sequence) {
        options.progress = false;
        if (Status s = renderFrames(scene, options, range, writeFrame); !s)
            return fail(sceneName + ": " + s.error().message);
    } else {
        Scene at;
        const Scene* still = &scene;
        if (args.frame) {
            // From scratch, for the instant alone (a sequence's frame K gives the same image).
            sceneAtTime(scene, double(*args.frame) / args.fps, at);
            still = &at;
        }
        RenderStats stats;
        Result<Image> image = renderImage(*still, options, &stats);
        if (!image) return fail(sceneName + ": " + image.error().message);
        if (Status s = writeFrame(range.first, *image, stats); !s) return fail(s.error().message);
    }
    if (!args.statsJson.empty()) {
        const std::string text = json{{"frames", frames}}.dump(2) + "\n";
        if (const fs::path dir = fs::path(args.statsJson).parent_path(); !dir.empty())
            fs::create_directories(dir, ec);
        const std::span bytes(reinterpret_cast<const unsigned char*>(text.data()), text.size());
        if (Status s = writeFileAtomically(args.statsJson, bytes); !s) return fail(s.error().message);
    }
    return 0;
}

int runInfo(const InfoArgs& args) {
    const std::string& path = args.scene;
    Result<Scene> loaded = loadScene(path);
    if (!loaded) return fail(loaded.error().message);
    const Scene& scene = *loaded;
    json j;
    j["file"] = path;
    j["triangles"] = scene.triangleCount();
    j["degenerate_triangles"] = countDegenerateTriangles(scene);
    j["vertices"] = scene.vertexCount();
    j["meshes"] = scene.meshes.size();
    j["materials"] = scene.materials.size();
    j["textures"] = scene.textures.size();
    const Bounds b = scene.worldBounds();
    j["bounds"] = {{"min", vec3Json(b.min)}, {"max", vec3Json(b.max)}};
    json lights = json::array();
    for (const Light& l : scene.lights) {
        json lj;
        switch (l.type) {
            case LightType::Directional:
                lj = {{"type", "directional"},
                      {"direction", vec3Json(l.direction)},
                      {"irradiance", vec3Json(l.irradiance)}};
                break;
            case LightType::Point:
                lj = {{"type", "point"},
                      {"position", vec3Json(l.position)},
                      {"intensity", vec3Json(l.intensity)}};
                break;
            case LightType::Spot:
                lj = {{"type", "spot"},
                      {"position", vec3Json(l.position)},
                      {"direction", vec3Json(l.direction)},
                      {"intensity", vec3Json(l.intensity)},
                      {"inner_deg", glm::degrees(std::acos(l.cosInner))},
                      {"outer_deg", glm::degrees(std::acos(l.cosOuter))}};
                break;
        }
        lights.push_back(lj);
    }
    j["lights"] = lights;
    size_t emissive = 0;
    for (const Mesh& m : scene.meshes)
        for (uint32_t id : m.materialIds) emissive += maxComponent(scene.materials[id].emission) > 0.0f;
    j["emissive_triangles"] = emissive;
    j["camera"] = {{"position", vec3Json(scene.camera.position)},
                   {"target", vec3Json(scene.camera.target)},
                   {"up", vec3Json(scene.camera.up)},
                   {"fov_y_deg", scene.camera.fovYDeg}};
    j["environment"] = scene.environment.map
                               ? json{{"map", scene.environment.mapPath}, {"scale", scene.environment.scale}}
                               : json{{"radiance", vec3Json(scene.environment.radiance)}};
    j["render"] = {{"width", scene.render.width},
                   {"height", scene.render.height},
                   {"voxel_resolution", scene.render.voxelResolution},
                   {"bounces", scene.render.bounces}};
    if (args.octree) {
        const int r = args.voxelRes.value_or(scene.render.voxelResolution);
        if (!isPowerOfTwoInRange(r))
            return fail(fmt::format("--voxel-res {} is not a power of two in 16..1024", r));
        OctreeOptions oo;
        oo.anisotropic = args.anisotropic;
        if (Status s = checkMaxMemory(args.maxMemoryMiB); !s) return fail(s.error().message);
        oo.maxBytes = memoryLimitBytes(args.maxMemoryMiB);
        OctreeTimings timings;
        Result<Octree> octree = buildSceneOctree(scene, r, oo, &timings);
        if (!octree) return fail(path + ": " + octree.error().message);
        j["octree"] = octreeJson(*octree, timings);
        j["octree"]["bytes"]["limit"] = oo.maxBytes;  // --max-memory, or its default from the RAM
    }
    printJson(j);
    return 0;
}

int runCompare(const CompareArgs& args) {
    if (!std::isfinite(args.exposure)) return fail("--exposure is not finite");
    auto load = [](const std::string& p) { return readImage(p); };
    Result<Image> ia = load(args.a), ib = load(args.b);
    if (!ia) return fail(ia.error().message);
    if (!ib) return fail(ib.error().message);
    auto toJson = [](const ImageMetrics& m) {
        return json{{"energy_ratio", m.energyRatio},
                    {"mae_rel", m.maeRel},
                    {"relmse", m.relMse},
                    {"rmse", m.rmse},
                    {"ssim", m.ssim},
                    {"mean", m.meanA},
                    {"reference_mean", m.meanB}};
    };
    Result<ImageMetrics> m = compareImages(*ia, *ib);
    if (!m) return fail(fmt::format("{} vs {}: {}", args.a, args.b, m.error().message));
    json j = toJson(*m);
    // The light the pictures show: the indirect parts with --direct, else the whole images.
    Image shownA = *ia, shownB = *ib;
    if (args.direct.size() == 2) {
        Result<Image> da = load(args.direct[0]), db = load(args.direct[1]);
        if (!da) return fail(da.error().message);
        if (!db) return fail(db.error().message);
        if (da->width != ia->width || da->height != ia->height || db->width != ib->width ||
            db->height != ib->height)
            return fail("--direct images must have the sizes of A and B");
        const int block = args.block;
        if (block < 1 || block > std::min(ia->width, ia->height))
            return fail(fmt::format("--block {} is outside 1..{}", block, std::min(ia->width, ia->height)));
        shownA = subtract(*ia, *da);
        shownB = subtract(*ib, *db);
        Result<ImageMetrics> mi = compareImages(boxDownsample(shownA, block), boxDownsample(shownB, block));
        if (!mi) return fail(mi.error().message);
        j["indirect"] = toJson(*mi);
        if (block > 1) j["indirect"]["block"] = block;
        // Grain per pixel (never on blocks, which would average it away); each side's smooth
        // pixels are those of its own direct image.
        const Grain ga = indirectGrain(shownA, *da), gb = indirectGrain(shownB, *db);
        j["indirect_grain"] = ga.grain;
        j["indirect_grain_pixels"] = ga.pixels;
        j["reference_indirect_grain"] = gb.grain;
        j["reference_indirect_grain_pixels"] = gb.pixels;
    }
    // The signed picture's scale: --diff-scale, else the reference's mean luminance of what it
    // shows.
    double scale = 0.0;
    if (args.diffScale) {
        scale = *args.diffScale;
    } else {
        for (const vec3& p : shownB.pixels) scale += double(luminance(p));
        scale /= double(shownB.pixels.size());
    }
    const std::string scaleName = args.diffScale            ? "--diff-scale"
                                  : args.direct.size() == 2 ? "the reference's mean indirect light"
                                                            : "the reference's mean luminance";
    const auto signedPicture = [&]() -> Result<Image> {
        if (!(scale > 0.0) || !std::isfinite(scale))
            return Error{
                    fmt::format("{} is {}: no scale for the signed difference (need > 0; see --diff-scale)",
                                scaleName, scale)};
        return signedDifferenceImage(subtract(shownA, shownB), scale);
    };
    if (!args.diffImage.empty()) {
        Image d;
        if (args.diffSigned) {
            Result<Image> s = signedPicture();
            if (!s) return fail(s.error().message);
            d = std::move(s).value();
        } else {
            d = subtract(*ia, *ib);
            for (vec3& p : d.pixels) p = glm::abs(p);
        }
        if (Status s = writeImage(args.diffImage, d); !s) return fail(s.error().message);
    }
    if (!args.strip.empty()) {
        Result<Image> s = signedPicture();
        if (!s) return fail(s.error().message);
        const float k = std::exp2(args.exposure);  // A and B as `vct render --exposure` shows them
        Image ea = *ia, eb = *ib;
        for (vec3& p : ea.pixels) p *= k;
        for (vec3& p : eb.pixels) p *= k;
        const Image panels[] = {ea, eb, *s};
        if (Status w = writeImage(args.strip, sideBySide(panels, std::max(2, ia->width / 100))); !w)
            return fail(w.error().message);
    }
    printJson(j);
    return 0;
}

}  // namespace vct::cli
