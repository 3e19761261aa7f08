// End to end through the `vct` binary: exit codes (0 ok, 1 usage, 2 bad input), messages that
// name the file and the place, and no output file left behind by a failed render.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run.h"
#include "support/test_scenes.h"
#include "vct/image/image.h"

namespace vct {
namespace {

using test::runVct;
using test::TempDir;
using test::writeText;
namespace fs = std::filesystem;

TEST(Cli, RendersTheBuiltInDemo) {
    TempDir dir;
    const std::string out = dir.file("demo.png");
    const auto r = runVct("render --width 48 --height 48 --voxel-res 32 -o " + out);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find(out), std::string::npos);  // says where it wrote
    Result<Image> img = readImage(out);
    ASSERT_TRUE(img.ok());
    EXPECT_EQ(img->width, 48);
    EXPECT_GT(luminance(test::meanPixel(*img)), 0.01f);
}

TEST(Cli, ExrOutputIsLinearRadiance) {
    TempDir dir;
    const auto r =
            runVct("render --width 16 --height 16 --voxel-res 32 --exposure 3 -o " + dir.file("a.exr"));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto r2 = runVct("render --width 16 --height 16 --voxel-res 32 -o " + dir.file("b.exr"));
    ASSERT_EQ(r2.exitCode, 0) << r2.err;
    // Exposure applies to PNG only: both EXRs hold the same radiance.
    const auto c = runVct("compare " + dir.file("a.exr") + " " + dir.file("b.exr"));
    ASSERT_EQ(c.exitCode, 0) << c.err;
    const auto j = nlohmann::json::parse(c.out);
    EXPECT_DOUBLE_EQ(j["energy_ratio"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["rmse"].get<double>(), 0.0);
    EXPECT_NEAR(j["ssim"].get<double>(), 1.0, 1e-9);
}

TEST(Cli, CompareWithDirectPartsReportsIndirect) {
    TempDir dir;
    ASSERT_EQ(runVct("render --width 16 --height 16 --mode reference --spp 4 --bounces 1 -o " +
                     dir.file("r1.exr"))
                      .exitCode,
              0);
    ASSERT_EQ(runVct("render --width 16 --height 16 --mode reference --spp 4 --bounces 0 -o " +
                     dir.file("r0.exr"))
                      .exitCode,
              0);
    const auto c = runVct("compare " + dir.file("r1.exr") + " " + dir.file("r1.exr") + " --direct " +
                          dir.file("r0.exr") + " " + dir.file("r0.exr"));
    ASSERT_EQ(c.exitCode, 0) << c.err;
    const auto j = nlohmann::json::parse(c.out);
    EXPECT_DOUBLE_EQ(j["indirect"]["energy_ratio"].get<double>(), 1.0);
    // One bounce adds light to the closed-ish box: the 1-bounce image is brighter.
    const auto c2 = runVct("compare " + dir.file("r1.exr") + " " + dir.file("r0.exr"));
    EXPECT_GT(nlohmann::json::parse(c2.out)["energy_ratio"].get<double>(), 1.05);
}

// Writes a w×h EXR of one grey value, with the pixel (px, py) set to `spot`.
void writeGrey(const std::string& path, int w, int h, float v, int px = -1, int py = -1, float spot = 0.0f) {
    Image image(w, h, vec3(v));
    if (px >= 0) image.at(px, py) = vec3(spot);
    ASSERT_TRUE(writeImage(path, image).ok()) << path;
}

TEST(Cli, CompareReportsMeansAndTheGrainOfBothIndirectParts) {
    // A = 0.5 with an indirect part 0.5 − 0.2 = 0.3; B = 0.6 − 0.2 = 0.4: constant, so both grains
    // are 0 over the 12×12 pixels at least 2 from the borders of 16×16 (to rounding).
    TempDir dir;
    writeGrey(dir.file("a.exr"), 16, 16, 0.5f);
    writeGrey(dir.file("b.exr"), 16, 16, 0.6f);
    writeGrey(dir.file("d.exr"), 16, 16, 0.2f);
    const auto c = runVct("compare " + dir.file("a.exr") + " " + dir.file("b.exr") + " --direct " +
                          dir.file("d.exr") + " " + dir.file("d.exr"));
    ASSERT_EQ(c.exitCode, 0) << c.err;
    const auto j = nlohmann::json::parse(c.out);
    EXPECT_NEAR(j["mean"].get<double>(), 0.5, 1e-6);
    EXPECT_NEAR(j["reference_mean"].get<double>(), 0.6, 1e-6);
    EXPECT_NEAR(j["indirect"]["mean"].get<double>(), 0.3, 1e-6);
    EXPECT_NEAR(j["indirect"]["reference_mean"].get<double>(), 0.4, 1e-6);
    EXPECT_NEAR(j["indirect_grain"].get<double>(), 0.0, 1e-9);
    EXPECT_NEAR(j["reference_indirect_grain"].get<double>(), 0.0, 1e-9);
    EXPECT_EQ(j["indirect_grain_pixels"].get<int>(), 144);
    EXPECT_EQ(j["reference_indirect_grain_pixels"].get<int>(), 144);
}

TEST(Cli, SignedDiffImageIsRedWhereABrighterAndBlueWhereDarker) {
    // Indirect parts: B's is 0.4 everywhere (the scale); A's is 0.4 but 0.6 at (1, 1) and 0.2 at
    // (2, 2): +0.2 and −0.2, half the scale. The EXR holds the linear picture: 0.5 in red, then in blue.
    TempDir dir;
    Image a(4, 4, vec3(0.6f));
    a.at(1, 1) = vec3(0.8f);
    a.at(2, 2) = vec3(0.4f);
    ASSERT_TRUE(writeImage(dir.file("a.exr"), a).ok());
    writeGrey(dir.file("b.exr"), 4, 4, 0.6f);
    writeGrey(dir.file("d.exr"), 4, 4, 0.2f);
    const std::string direct = " --direct " + dir.file("d.exr") + " " + dir.file("d.exr");
    const auto c =
            runVct("compare " + dir.file("a.exr") + " " + dir.file("b.exr") + direct + " --diff-image " +
                   dir.file("s.exr") + " --diff-signed --strip " + dir.file("strip.exr"));
    ASSERT_EQ(c.exitCode, 0) << c.err;
    Result<Image> s = readImage(dir.file("s.exr"));
    ASSERT_TRUE(s.ok());
    EXPECT_NEAR(s->at(1, 1).x, 0.5f, 1e-5f);
    EXPECT_EQ(s->at(1, 1).z, 0.0f);
    EXPECT_NEAR(s->at(2, 2).z, 0.5f, 1e-5f);
    EXPECT_EQ(s->at(2, 2).x, 0.0f);
    EXPECT_EQ(s->at(0, 0), vec3(0.0f));
    // The strip: A | B | the signed picture, 2-pixel gaps.
    Result<Image> strip = readImage(dir.file("strip.exr"));
    ASSERT_TRUE(strip.ok());
    EXPECT_EQ(strip->width, 3 * 4 + 2 * 2);
    EXPECT_EQ(strip->height, 4);
    EXPECT_EQ(strip->at(1, 1), a.at(1, 1));
    EXPECT_EQ(strip->at(12 + 1, 1), s->at(1, 1));
    // A black reference gives no scale: an error naming --diff-scale, unless it is given.
    writeGrey(dir.file("black.exr"), 4, 4, 0.0f);
    const auto black = runVct("compare " + dir.file("a.exr") + " " + dir.file("black.exr") +
                              " --diff-signed " + "--diff-image " + dir.file("s2.exr"));
    EXPECT_EQ(black.exitCode, 2);
    EXPECT_NE(black.err.find("--diff-scale"), std::string::npos) << black.err;
    EXPECT_FALSE(fs::exists(dir.file("s2.exr")));
    EXPECT_EQ(runVct("compare " + dir.file("a.exr") + " " + dir.file("black.exr") +
                     " --diff-signed --diff-scale 1.2 --diff-image " + dir.file("s2.exr"))
                      .exitCode,
              0);
    Result<Image> s2 = readImage(dir.file("s2.exr"));
    ASSERT_TRUE(s2.ok());
    EXPECT_NEAR(s2->at(0, 0).x, 0.5f, 1e-5f);  // A − 0 = 0.6, half of 1.2
}

TEST(Cli, UsageErrorsExitWithOne) {
    EXPECT_EQ(runVct("").exitCode, 1);
    EXPECT_EQ(runVct("render --no-such-flag").exitCode, 1);
    EXPECT_EQ(runVct("render --mode nonsense").exitCode, 1);
    EXPECT_EQ(runVct("render --sky-light sideways").exitCode, 1);
    EXPECT_EQ(runVct("--help").exitCode, 0);
    const auto v = runVct("--version");
    EXPECT_EQ(v.exitCode, 0);
    EXPECT_NE(v.out.find("vct"), std::string::npos);
}

struct BadRun {
    std::string args;
    std::string expected;  // in stderr
};

TEST(Cli, BadInputExitsWithTwoAndLeavesNoFile) {
    TempDir dir;
    writeText(dir.file("nan.obj"), "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    writeText(dir.file("idx.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    writeText(dir.file("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    writeText(dir.file("key.json"), R"({"meshes": [{"file": "tri.obj"}], "render": {"widht": 4}})");
    writeText(dir.file("cam.json"),
              R"({"camera": {"position": [0,0,1], "target": [0,0,1]}, "meshes": [{"file": "tri.obj"}]})");
    const std::string out = dir.file("out.png");
    const BadRun cases[] = {
            {"render " + dir.file("missing.json") + " -o " + out, "missing.json"},
            {"render " + dir.file("nan.obj") + " -o " + out, "nan.obj:2:"},
            {"render " + dir.file("idx.obj") + " -o " + out, "idx.obj:4:"},
            {"render " + dir.file("key.json") + " -o " + out, "/render/widht"},
            {"render " + dir.file("cam.json") + " -o " + out, "camera"},
            {"render --width 0 -o " + out, "width"},
            {"render --voxel-res 3 -o " + out, "voxel-res"},
            {"render --spp -1 -o " + out, "spp"},
            {"render -o " + dir.file("out.bmp"), "out.bmp"},
            {"info " + dir.file("missing.obj"), "missing.obj"},
            {"compare " + dir.file("none.exr") + " " + dir.file("none2.exr"), "none.exr"},
            // The octree's pools are sized before they are allocated: a limit below the need fails.
            {"info " + dir.file("tri.obj") + " --octree --voxel-res 64 --max-memory 0.001", "--max-memory"},
            {"render " + dir.file("tri.obj") + " --voxel-res 64 --max-memory 0.001 -o " + out,
             "--max-memory"},
            {"info " + dir.file("tri.obj") + " --octree --voxel-res 48", "voxel-res"},
            {"render --mode voxels --level 12 --voxel-res 32 -o " + out, "--level"},
    };
    for (const BadRun& c : cases) {
        const auto r = runVct(c.args);
        EXPECT_EQ(r.exitCode, 2) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_FALSE(fs::exists(out)) << c.args;
    }
}

TEST(Cli, InfoReportsCountsAndBounds) {
    TempDir dir;
    writeText(dir.file("two.obj"), "v 0 0 0\nv 2 0 0\nv 0 3 0\nv 1 1 1\nf 1 2 3\nf 1 2 4\nf 1 1 2\n");
    const auto r = runVct("info " + dir.file("two.obj"));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["triangles"].get<int>(), 3);  // degenerate ones included
    EXPECT_EQ(j["degenerate_triangles"].get<int>(), 1);
    EXPECT_EQ(j["bounds"]["max"][1].get<float>(), 3.0f);
    // A bare model gets the default sun.
    ASSERT_EQ(j["lights"].size(), 1u);
    EXPECT_EQ(j["lights"][0]["type"], "directional");
}

TEST(Cli, ObjAndGltfOfTheSameGeometryAgree) {
    TempDir dir;
    writeText(dir.file("q.obj"), "v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4\n");
    // The same quad as glTF: 4 float positions, 6 ushort indices, in one base64 buffer.
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 2, 0, 0, 2, 0};
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::string bytes(reinterpret_cast<const char*>(pos), sizeof pos);
    bytes += std::string(reinterpret_cast<const char*>(idx), sizeof idx);
    static const char* kB64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        uint32_t n = uint32_t(uint8_t(bytes[i])) << 16;
        if (i + 1 < bytes.size()) n |= uint32_t(uint8_t(bytes[i + 1])) << 8;
        if (i + 2 < bytes.size()) n |= uint32_t(uint8_t(bytes[i + 2]));
        b64 += kB64[(n >> 18) & 63];
        b64 += kB64[(n >> 12) & 63];
        b64 += i + 1 < bytes.size() ? kB64[(n >> 6) & 63] : '=';
        b64 += i + 2 < bytes.size() ? kB64[n & 63] : '=';
    }
    writeText(dir.file("q.gltf"), R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,)" +
                                          b64 + R"("}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,2,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}]})");
    const auto a = runVct("info " + dir.file("q.obj"));
    const auto b = runVct("info " + dir.file("q.gltf"));
    ASSERT_EQ(a.exitCode, 0) << a.err;
    ASSERT_EQ(b.exitCode, 0) << b.err;
    const auto ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
    EXPECT_EQ(ja["triangles"], jb["triangles"]);
    EXPECT_EQ(ja["bounds"], jb["bounds"]);  // exact: the same float values
    EXPECT_EQ(ja["triangles"].get<int>(), 2);
}

// `vct bench`: properties of its JSON, never timings.
void expectBenchJson(const nlohmann::json& j, const std::string& mode, int frames) {
    for (const char* key :
         {"frame_ms", "stages", "frames", "threads", "mode", "width", "height", "voxel_res"})
        EXPECT_TRUE(j.contains(key)) << key << "\n" << j.dump(2);
    EXPECT_EQ(j["mode"], mode);
    EXPECT_EQ(j["frames"].get<int>(), frames);
    EXPECT_GE(j["threads"].get<int>(), 1);
    const double frame = j["frame_ms"].get<double>();
    EXPECT_GT(frame, 0.0);
    EXPECT_TRUE(std::isfinite(frame));
    ASSERT_TRUE(j["stages"].is_object());
    EXPECT_FALSE(j["stages"].empty());
    // The stages make up the frame: none of their medians exceeds the frame's.
    for (const auto& [stage, ms] : j["stages"].items()) {
        EXPECT_GE(ms.get<double>(), 0.0) << stage;
        EXPECT_LE(ms.get<double>(), frame * 1.05 + 1.0) << stage;
    }
}

TEST(Cli, BenchPrintsMedianStageTimesAsJson) {
    const auto r = runVct("bench --width 32 --height 32 --voxel-res 32 --frames 2 --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    expectBenchJson(j, "vct", 2);
    EXPECT_EQ(j["width"].get<int>(), 32);
    EXPECT_EQ(j["height"].get<int>(), 32);
    EXPECT_EQ(j["voxel_res"].get<int>(), 32);
    for (const char* stage : {"gbuffer", "inject", "filter", "direct", "gather_diffuse"})
        EXPECT_TRUE(j["stages"].contains(stage)) << stage;
    // The octree is built once, before the timed frames.
    for (const char* stage : {"voxelize", "build"}) {
        EXPECT_TRUE(j["setup"].contains(stage)) << stage;
        EXPECT_FALSE(j["stages"].contains(stage)) << stage;
    }
    EXPECT_FALSE(j["static_light"].get<bool>());
    EXPECT_EQ(j["gather_scale"].get<int>(), 1);
    EXPECT_EQ(j["sky_light"].get<std::string>(), "rays");
    const std::string simd = j["simd"].get<std::string>();  // the kernels used (core/simd.h)
    EXPECT_TRUE(simd == "avx512" || simd == "avx2" || simd == "scalar") << simd;
    // The gather's octree lookups: every gathered surface sample (at most the 32×32 pixels) costs
    // at least one lookup per cone.
    const auto samples = j["gathered_samples"].get<uint64_t>();
    EXPECT_GT(samples, 0u);
    EXPECT_LE(samples, 32u * 32u);
    EXPECT_GE(j["cone_lookups"].get<uint64_t>(), 6u * samples);

    // The built-in scene by name, a second bounce.
    const auto b =
            runVct("bench cornell --width 16 --height 16 --voxel-res 16 --bounces 2 --frames 1 --json");
    ASSERT_EQ(b.exitCode, 0) << b.err;
    const auto jb = nlohmann::json::parse(b.out);
    expectBenchJson(jb, "vct", 1);
    EXPECT_TRUE(jb["stages"].contains("bounce"));
    // The light kept between frames: a frame whose lights and geometry hold still (a moving
    // camera) re-uses the octree's light, no injection.
    const auto s =
            runVct("bench cornell --width 16 --height 16 --voxel-res 16 --bounces 2 --frames 1 "
                   "--static-light --json");
    ASSERT_EQ(s.exitCode, 0) << s.err;
    const auto js = nlohmann::json::parse(s.out);
    expectBenchJson(js, "vct", 1);
    EXPECT_FALSE(js["stages"].contains("inject"));
    EXPECT_FALSE(js["stages"].contains("bounce"));
    EXPECT_TRUE(js["static_light"].get<bool>());

    // direct: renderImage per frame; the total is a stage, no voxel resolution.
    const auto d = runVct("bench --mode direct --width 16 --height 16 --frames 3 --json");
    ASSERT_EQ(d.exitCode, 0) << d.err;
    const auto jd = nlohmann::json::parse(d.out);
    expectBenchJson(jd, "direct", 3);
    EXPECT_TRUE(jd["stages"].contains("total"));
    EXPECT_TRUE(jd["voxel_res"].is_null());

    // Without --json: a line per stage and the frame.
    const auto t = runVct("bench --width 16 --height 16 --voxel-res 16 --frames 1");
    ASSERT_EQ(t.exitCode, 0) << t.err;
    EXPECT_NE(t.out.find("median frame"), std::string::npos) << t.out;
}

TEST(Cli, BenchRejectsBadInput) {
    TempDir dir;
    const std::string missing = dir.file("missing.json");
    const BadRun bad[] = {
            {"bench " + missing + " --frames 1", "missing.json"},
            {"bench --frames 0", "--frames"},
            {"bench --width 0 --frames 1", "width"},
            {"bench --voxel-res 48 --frames 1", "voxel-res"},
            {"bench --spp -1 --frames 1", "spp"},
            {"bench --fps 0 --frames 1", "--fps"},
    };
    for (const BadRun& c : bad) {
        const auto r = runVct(c.args);
        EXPECT_EQ(r.exitCode, 2) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_TRUE(r.out.empty()) << c.args << "\n" << r.out;
    }
    // Usage errors, as CLI11 reports them elsewhere in the app.
    for (const char* args : {"bench --frames abc", "bench --mode voxels", "bench --no-such-flag",
                             "bench --mode direct --static-light"})
        EXPECT_EQ(runVct(args).exitCode, 1) << args;
}

// An animated scene: a point light moving across a floor under a box, the camera dollying.
std::string animatedScene(const TempDir& dir) {
    writeText(dir.file("floor.obj"),
              "v -1 0 -1\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nv -0.2 0 -0.2\nv -0.2 0.4 -0.2\nv 0.2 0.4 -0.2\n"
              "f 1 2 3 4\nf 5 6 7\n");
    const std::string path = dir.file("anim.json");
    writeText(path, R"({"camera": {"position": [0, 2, 2], "target": [0, 0, 0],
                         "animation": {"keys": [{"t": 0}, {"t": 1, "position": [0.5, 2, 2]}]}},
                        "lights": [{"type": "point", "position": [-0.5, 1, 0], "intensity": [2, 2, 2],
                                    "animation": {"keys": [{"t": 0}, {"t": 1, "position": [0.5, 1, 0]}]}}],
                        "meshes": [{"file": "floor.obj"}],
                        "render": {"width": 24, "height": 16, "voxel_resolution": 32}})");
    return path;
}

TEST(Cli, FramesRenderASequenceAndFrameKAloneMatchesIt) {
    TempDir dir;
    const std::string scene = animatedScene(dir);
    const std::string pattern = dir.file("f_%03d.exr");
    const auto r = runVct("render " + scene + " --frames 0:2 --fps 2 --stats-json " + dir.file("stats.json") +
                          " -o " + pattern);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    for (int k = 0; k <= 2; ++k) EXPECT_TRUE(fs::exists(dir.file("f_00" + std::to_string(k) + ".exr"))) << k;
    // Per-frame stage times: the issue's stages for every frame, the octree built on frame 0 only.
    std::ifstream in(dir.file("stats.json"));
    const auto j = nlohmann::json::parse(in);
    ASSERT_EQ(j["frames"].size(), 3u);
    for (size_t k = 0; k < 3; ++k) {
        const auto& f = j["frames"][k];
        EXPECT_EQ(f["frame"].get<int>(), int(k));
        for (const char* stage : {"octree", "inject", "filter", "gather"})
            EXPECT_TRUE(f["ms"].contains(stage)) << "frame " << k << " stage " << stage;
        EXPECT_GT(f["total_ms"].get<double>(), 0.0);
    }
    EXPECT_GT(j["frames"][0]["ms"]["octree"].get<double>(), 0.0);
    EXPECT_EQ(j["frames"][1]["ms"]["octree"].get<double>(), 0.0);  // reused: the geometry is static
    // --frame 2 renders the instant alone, from scratch: the same image as the sequence's.
    const auto alone = runVct("render " + scene + " --frame 2 --fps 2 -o " + dir.file("alone.exr"));
    ASSERT_EQ(alone.exitCode, 0) << alone.err;
    const Result<Image> a = readImage(dir.file("alone.exr")), b = readImage(dir.file("f_002.exr"));
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->pixels, b->pixels);
    // And the animation changes the picture between frames.
    const Result<Image> first = readImage(dir.file("f_000.exr"));
    ASSERT_TRUE(first.ok());
    EXPECT_NE(first->pixels, b->pixels);
}

// `vct bench` on a scene with animated lights moves them (frame K at t = K / fps) and keeps the
// last frame's light: each frame costs what the motion changed.
TEST(Cli, BenchMovesAnimatedLightsAndRefiltersWhatTheyChanged) {
    TempDir dir;
    const std::string scene = animatedScene(dir);
    const std::string size = " --width 16 --height 16 --voxel-res 16 --json";
    // --static-light: the lights hold their t = 0 values, nothing to inject after the warm-up.
    const auto still = runVct("bench " + scene + size + " --frames 1 --static-light");
    ASSERT_EQ(still.exitCode, 0) << still.err;
    const auto js = nlohmann::json::parse(still.out);
    EXPECT_FALSE(js["light_animation"].get<bool>());
    EXPECT_FALSE(js["stages"].contains("inject"));  // the light held at t = 0
    // The frame of a moving camera traces its G-buffer.
    EXPECT_FALSE(js["gbuffer_kept"].get<bool>());
    EXPECT_TRUE(js["stages"].contains("gbuffer"));
    // Moving: 24 frames/s, the point light crossing the floor in 1 s; frames 1 and 2 inject.
    const auto moving = runVct("bench " + scene + size + " --frames 2");
    ASSERT_EQ(moving.exitCode, 0) << moving.err;
    const auto jm = nlohmann::json::parse(moving.out);
    expectBenchJson(jm, "vct", 2);
    EXPECT_TRUE(jm["light_animation"].get<bool>());
    EXPECT_EQ(jm["fps"].get<double>(), 24.0);
    EXPECT_GT(jm["stages"]["inject"].get<double>(), 0.0);
    // The camera holds still: the warm-up frame's G-buffer serves the timed frames.
    EXPECT_TRUE(jm["gbuffer_kept"].get<bool>());
    EXPECT_FALSE(jm["stages"].contains("gbuffer"));
    const auto nodes = jm["octree_nodes"].get<uint64_t>();
    const auto refiltered = jm["refiltered_nodes"].get<uint64_t>();
    EXPECT_GT(refiltered, 0u);  // the light moved: what it lights changed
    EXPECT_LE(refiltered, nodes);
    // At 0.5 frames/s the animation (keys at 0 and 1 s) has ended by frame 1 (t = 2 s): frame 1
    // injects the light at its end, frames 2 and 3 find it still, inject nothing, re-filter no node.
    const auto ended = runVct("bench " + scene + size + " --frames 3 --fps 0.5");
    ASSERT_EQ(ended.exitCode, 0) << ended.err;
    const auto je = nlohmann::json::parse(ended.out);
    EXPECT_EQ(je["stages"].value("inject", 0.0), 0.0);      // the median of 3 frames, 2 without injection
    EXPECT_EQ(je["refiltered_nodes"].get<uint64_t>(), 0u);  // the last frame's
    // Without an animation, the default: as if every light had moved, a full filter per frame.
    const auto forget = runVct("bench" + size + " --frames 1");
    ASSERT_EQ(forget.exitCode, 0) << forget.err;
    const auto jf = nlohmann::json::parse(forget.out);
    EXPECT_FALSE(jf["light_animation"].get<bool>());
    EXPECT_EQ(jf["refiltered_nodes"].get<uint64_t>(), jf["octree_nodes"].get<uint64_t>());
}

TEST(Cli, FramesNeedAFrameNumberPatternInTheOutputName) {
    TempDir dir;
    const std::string scene = animatedScene(dir);
    const auto r = runVct("render " + scene + " --frames 0:1 -o " + dir.file("still.png"));
    EXPECT_EQ(r.exitCode, 1);  // a usage error
    EXPECT_NE(r.err.find("no %d pattern"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.file("still.png")));
    const auto bad = runVct("render " + scene + " --frames 3:1 -o " + dir.file("f_%d.png"));
    EXPECT_EQ(bad.exitCode, 1);
    EXPECT_NE(bad.err.find("--frames 3:1"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace vct
