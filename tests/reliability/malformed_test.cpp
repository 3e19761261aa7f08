// The malformed-input corpus (tests/data/malformed, written by make_corpus.py there) through the
// `vct` binary: every broken file is exit code 2 with a message that names the file and the place
// (line, JSON pointer, accessor, node, GLB chunk), and a failed render leaves no file behind — no
// output and no temporary. Missing textures and .mtl files are one warning and a fallback colour.
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run.h"
#include "support/test_scenes.h"
#include "vct/core/log.h"
#include "vct/image/image.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

namespace fs = std::filesystem;
using test::runVct;
using test::shellQuote;
using test::TempDir;

const fs::path kCorpus = fs::path(VCT_TEST_DATA_DIR) / "malformed";

// Small renders: the loaders fail before any pixel; the few that load finish in milliseconds.
const std::string kSmall = " --width 32 --height 24 --voxel-res 32";

struct BadFile {
    std::string file;                 // relative to tests/data/malformed
    std::vector<std::string> places;  // each must be in the message (with the file's name)
};

// Each entry: the message must name the file (its file name) and every string of `places`.
const std::vector<BadFile> kBadScenes = {
        // OBJ / MTL: file:line.
        {"obj/truncated_face.obj", {"truncated_face.obj:4:", "2 corners"}},
        {"obj/truncated_vertex.obj", {"truncated_vertex.obj:3:", "vertex coordinate 3"}},
        {"obj/index_out_of_range.obj", {"index_out_of_range.obj:4:", "index 9 out of range"}},
        {"obj/negative_index_out_of_range.obj", {"negative_index_out_of_range.obj:4:", "index -4"}},
        {"obj/index_zero.obj", {"index_zero.obj:4:", "index 0 out of range"}},
        {"obj/texcoord_index_out_of_range.obj",
         {"texcoord_index_out_of_range.obj:6:", "texture coordinate index 3"}},
        {"obj/normal_index_out_of_range.obj", {"normal_index_out_of_range.obj:5:", "normal index 2"}},
        {"obj/huge_index.obj", {"huge_index.obj:4:", "malformed face index"}},
        {"obj/nan_vertex.obj", {"nan_vertex.obj:2:", "not finite"}},
        {"obj/inf_vertex.obj", {"inf_vertex.obj:3:", "not finite"}},
        {"obj/overflow_vertex.obj", {"overflow_vertex.obj:2:", "not finite"}},
        {"obj/garbage_vertex.obj", {"garbage_vertex.obj:2:", "not a number"}},
        {"obj/nan_normal.obj", {"nan_normal.obj:4:", "normal component 1 is not finite"}},
        {"obj/inf_texcoord.obj", {"inf_texcoord.obj:4:", "texture coordinate 1 is not finite"}},
        {"obj/no_triangles.obj", {"no_triangles.obj: no triangles"}},
        {"obj/mtl_truncated.obj",
         {"mtl_truncated.obj:1: mtllib", "mtl_truncated.mtl:2:", "Kd has 2 numbers"}},
        {"obj/mtl_nan.obj", {"mtl_nan.obj:1: mtllib", "mtl_nan.mtl:3:", "Ke component 1 is not finite"}},
        {"obj/huge_coordinates.obj", {"huge_coordinates.obj", "vertex 1", "1e+18"}},
        // Found by fuzz_obj: lines that end in a lone CR (docs/RELIABILITY.md).
        {"obj/fuzz_cr_line_ends.obj", {"fuzz_cr_line_ends.obj:10:", "index 1 out of range"}},
        {"obj/cr_index_out_of_range.obj", {"cr_index_out_of_range.obj:4:", "index 9 out of range"}},
        // Found by fuzz_obj: skin weight joints that tinyobjloader converts to int unchecked.
        {"obj/fuzz_vw_joint.obj", {"fuzz_vw_joint.obj:2:", "vw value 1"}},
        {"obj/vw_joint_overflow.obj", {"vw_joint_overflow.obj:4:", "vw joint 1 is not an index"}},
        {"obj/vw_joint_nan.obj", {"vw_joint_nan.obj:4:", "vw joint 1 is not an index", "0e999"}},
        {"obj/vw_joint_long_mantissa.obj", {"vw_joint_long_mantissa.obj:4:", "vw joint 1 is not an index"}},
        // glTF / GLB: accessor, node, mesh primitive, buffer uri, GLB chunk, JSON line.
        {"gltf/index_out_of_range.gltf", {"accessor 1 (indices of mesh 0 primitive 0)", "index 7"}},
        {"gltf/wrong_accessor_type.gltf", {"accessor 0 (POSITION of mesh 0 primitive 0)", "got FLOAT VEC2"}},
        {"gltf/wrong_index_component_type.gltf", {"accessor 1 (indices", "got FLOAT SCALAR"}},
        {"gltf/huge_count.gltf", {"accessor 0 (POSITION", "count 4294967295"}},
        {"gltf/huge_count_without_view.gltf", {"accessor 0 (POSITION", "count 1000000000"}},
        {"gltf/view_outside_buffer.gltf", {"bufferView 0", "exceeds buffer 0"}},
        {"gltf/huge_byte_length.gltf", {"'uri'", "Buffer"}},  // tinygltf's message: the buffer's uri
        {"gltf/missing_bin.gltf", {"missing.bin"}},
        {"gltf/nan_position.gltf", {"accessor 0", "vertex 1 position is not finite"}},
        {"gltf/inf_normal.gltf", {"accessor 1 (NORMAL of mesh 0 primitive 0)", "vertex 1 is not finite"}},
        {"gltf/node_cycle.gltf", {"node 0", "cycle"}},
        {"gltf/self_child.gltf", {"node 0", "cycle"}},
        {"gltf/deep_nodes.gltf", {"node 1001", "deeper than 1000"}},
        {"gltf/missing_node.gltf", {"scene node 7 does not exist"}},
        {"gltf/missing_mesh.gltf", {"node 0: mesh 3 does not exist"}},
        {"gltf/missing_material.gltf", {"mesh 0 primitive 0: material 2 does not exist"}},
        {"gltf/unknown_mode.gltf", {"mesh 0 primitive 0: unknown mode 9"}},
        {"gltf/wrong_json_type.gltf", {"'count' property"}},  // tinygltf names the key, not the index
        {"gltf/nodes_not_an_array.gltf", {"scene node 0 does not exist"}},
        {"gltf/truncated.gltf", {"parse error at line"}},
        {"gltf/non_utf8.gltf", {"parse error at line", "UTF-8"}},
        {"gltf/truncated.glb", {"GLB header: length 444 exceeds the file size 424"}},
        {"gltf/glb_huge_length.glb", {"GLB header: length 4294967280"}},
        {"gltf/glb_huge_chunk.glb", {"GLB chunk 0 (JSON): length 2147483632"}},
        {"gltf/glb_version_1.glb", {"GLB header: version 1"}},
        {"gltf/glb_header_only.glb", {"GLB header", "12 bytes"}},
        {"gltf/glb_bin_past_end.glb", {"GLB chunk 1 (BIN)", "at byte 400"}},
        // Scene JSON: JSON pointer, or line:column for syntax errors.
        {"json/wrong_type_width.json", {"/render/width", "expected an integer"}},
        {"json/width_zero.json", {"/render/width", "0 is not in 1..16384"}},
        {"json/absurd_size.json", {"/render/width", "1000000"}},
        {"json/voxel_res_3.json", {"/render/voxel_resolution", "3 is not a power of two"}},
        {"json/voxel_res_absurd.json", {"/render/voxel_resolution", "1048576"}},
        {"json/negative_bounces.json", {"/render/bounces", "-1"}},
        {"json/camera_position_is_target.json", {"/camera/target", "is the camera position"}},
        {"json/camera_up_along_view.json", {"/camera/up", "parallel"}},
        {"json/camera_fov_zero.json", {"/camera/fov_y_deg"}},
        {"json/wrong_type_meshes.json", {"/meshes", "expected an array"}},
        {"json/no_meshes.json", {"/meshes", "no meshes"}},
        {"json/missing_mesh_file.json", {"/meshes/0/file", "not_there.obj"}},
        {"json/bad_mesh_inside.json", {"/meshes/0/file", "index_out_of_range.obj:4:"}},
        {"json/bad_gltf_inside.json", {"/meshes/0/file", "node_cycle.gltf", "node 0"}},
        {"json/negative_scale.json", {"/meshes/0/scale/1", "not positive"}},
        {"json/huge_coordinates.json", {"/meshes/0", "1e+18"}},
        {"json/unknown_light_type.json", {"/lights/0/type", "laser"}},
        {"json/light_wrong_type.json", {"/lights/0/intensity", "got a string"}},
        {"json/spot_absurd_angle.json", {"/lights/0/outer_deg", "720"}},
        {"json/zero_light_direction.json", {"/lights/0/direction", "zero length"}},
        {"json/albedo_above_one.json", {"/meshes/0/material/albedo/0"}},
        {"json/env_map_missing.json", {"/environment/map", "not_there.exr"}},
        {"json/env_map_corrupt.json", {"/environment/map", "truncated.png"}},
        {"json/overflow_number.json", {"/lights/0/intensity/0", "line 3, column 17"}},
        {"json/float_overflow.json", {"/meshes/0/translate/0", "32-bit float"}},
        {"json/nan_literal.json", {"nan_literal.json:2:22:"}},
        {"json/truncated.json", {"truncated.json:2:23:", "unexpected end of input"}},
        {"json/duplicate_key.json", {"/render/width", "duplicate key"}},
        {"json/deep_nesting.json", {"/meshes/0/0", "nested deeper than 64"}},
        {"json/non_utf8.json", {"non_utf8.json:1:27:", "UTF-8"}},
        {"json/not_an_object.json", {"expected an object"}},
};

// Images, read by `vct compare` (and, through a scene, as environment maps).
const std::vector<BadFile> kBadImages = {
        {"image/empty.png", {"file is empty"}},
        {"image/truncated.png", {"PNG chunk 'IDAT' at byte 33 declares 41 bytes; 8 follow it"}},
        {"image/huge_dimensions.png", {"too large"}},
        {"image/huge_but_valid_dimensions.png", {"too large"}},
        {"image/garbage.hdr", {"99999x99999 pixels is more than the 268435456 allowed"}},
        {"image/truncated.exr", {"unexpected end of file"}},
        {"image/huge_window.exr", {"2000000001x2000000001 pixels"}},
        {"image/lines_past_end.exr", {"100000 scanlines do not fit"}},
        // Found by fuzz_image: OpenEXR allocates an attribute's declared 1.8 GB before reading it.
        {"image/fuzz_huge_attribute.exr", {"attribute 'neOrder' declares 1879048192 bytes"}},
        {"image/fuzz_chlist_overrun.exr", {"Out of data parsing 'channels'"}},  // OpenEXR's C core says
        // Found by fuzz_image: the message shows an unknown chunk's unprintable bytes as '?' (stb's
        // quotes them raw), and a chunk length must not be reserved before it is read.
        {"image/fuzz_empty_idat.png", {"PNG chunk '??0?' at byte 45 declares 805371904 bytes"}},
        {"image/fuzz_huge_idat.png", {"PNG chunk 'IDAT' at byte 33 declares 1346517033 bytes; 51 follow it"}},
        {"image/inverted_window.exr", {"data window"}},
        {"image/over_limit.exr",
         {"1048576x512 pixels is more than the 268435456 allowed"}},  // refused before 6 GiB are allocated
};

void expectNames(const test::RunResult& r, const BadFile& c, const std::string& what) {
    EXPECT_EQ(r.exitCode, 2) << what << "\n" << r.err;
    EXPECT_NE(r.err.find(fs::path(c.file).filename().string()), std::string::npos) << what << "\n" << r.err;
    for (const std::string& place : c.places)
        EXPECT_NE(r.err.find(place), std::string::npos) << what << ": no '" << place << "' in\n" << r.err;
    EXPECT_NE(r.err.find("vct: error: "), std::string::npos) << what << "\n" << r.err;
    // No raw input bytes reach the terminal: control bytes never, and bytes ≥ 0x80 only as part of
    // the file's own name (the corpus names are ASCII; non_utf8 files quote nothing).
    for (const char ch : r.err)
        EXPECT_TRUE(ch == '\n' ||
                    (static_cast<unsigned char>(ch) >= 0x20 && static_cast<unsigned char>(ch) < 0x7f))
                << what << ": byte " << int(static_cast<unsigned char>(ch)) << " in\n"
                << r.err;
}

// The cases of kBadScenes in one folder (obj/, gltf/, json/): one test each, so that CTest runs
// them side by side.
void expectBadScenes(const std::string& folder) {
    size_t tried = 0;
    for (const BadFile& c : kBadScenes) {
        if (!c.file.starts_with(folder + "/")) continue;
        ++tried;
        SCOPED_TRACE(c.file);
        const std::string path = (kCorpus / c.file).string();
        ASSERT_TRUE(fs::is_regular_file(path)) << path;
        TempDir out;
        const auto render = runVct("render " + shellQuote(path) + kSmall + " -o " + out.file("out.png"));
        expectNames(render, c, "render");
        // Nothing in the output folder: neither the image nor its temporary.
        EXPECT_TRUE(fs::is_empty(out.path)) << c.file;
        expectNames(runVct("info " + shellQuote(path)), c, "info");
    }
    EXPECT_GT(tried, 0u);
}

TEST(Malformed, BadObjAndMtlAreExitTwoNamingFileAndLineAndLeaveNoFile) {
    expectBadScenes("obj");
}

TEST(Malformed, BadGltfAndGlbAreExitTwoNamingFileAndPlaceAndLeaveNoFile) {
    expectBadScenes("gltf");
}

TEST(Malformed, BadSceneJsonIsExitTwoNamingFileAndPointerAndLeavesNoFile) {
    expectBadScenes("json");
}

// What the checks behind the fuzz findings must still accept: CR-only line ends (as tinyobjloader
// reads them) and well-formed skin weights load as the same triangle as a plain file.
TEST(Malformed, OldMacLineEndsAndSkinWeightsLoad) {
    for (const char* file : {"obj/cr_line_ends.obj", "obj/vw_valid.obj"}) {
        SCOPED_TRACE(file);
        const auto r = runVct("info " + shellQuote((kCorpus / file).string()));
        ASSERT_EQ(r.exitCode, 0) << r.err;
        const auto j = nlohmann::json::parse(r.out);
        EXPECT_EQ(j["triangles"].get<int>(), 1);
        EXPECT_EQ(j["bounds"]["max"], nlohmann::json::parse("[1.0, 1.0, 0.0]"));
    }
}

TEST(Malformed, EveryBadImageIsExitTwoNamingTheFile) {
    const std::string good = (kCorpus / "image/good.png").string();
    for (const BadFile& c : kBadImages) {
        SCOPED_TRACE(c.file);
        const std::string path = (kCorpus / c.file).string();
        ASSERT_TRUE(fs::is_regular_file(path)) << path;
        expectNames(runVct("compare " + shellQuote(path) + " " + shellQuote(good)), c, "compare");
    }
    // The good ones read: 4x4, the PNG as sRGB-encoded 8-bit, the EXR as 0.25 everywhere.
    Result<Image> exr = readImage((kCorpus / "image/good.exr").string());
    ASSERT_TRUE(exr.ok()) << exr.error().message;
    EXPECT_EQ(exr->width, 4);
    for (const vec3& p : exr->pixels) EXPECT_EQ(p, vec3(0.25f));
    Result<Image> png = readImage(good);
    ASSERT_TRUE(png.ok()) << png.error().message;
    EXPECT_EQ(png->height, 4);
    // A lower limit refuses them by their headers (16 pixels > 15).
    for (const char* name : {"image/good.png", "image/good.exr"}) {
        Result<Image> limited = readImage((kCorpus / name).string(), ReadOptions{.maxPixels = 15});
        ASSERT_FALSE(limited.ok()) << name;
        EXPECT_NE(limited.error().message.find("4x4 pixels is more than the 15 allowed"), std::string::npos)
                << limited.error().message;
    }
}

TEST(Malformed, BadCommandLineValuesAreExitTwoNamingTheOptionAndLeaveNoFile) {
    const std::string scene = shellQuote((kCorpus / "obj/degenerate.obj").string());
    const std::vector<std::pair<std::string, std::string>> cases = {
            {"--width 0", "--width"},
            {"--height 100000", "--height"},
            {"--voxel-res 3", "--voxel-res 3"},
            {"--voxel-res 1048576", "--voxel-res 1048576"},
            {"--spp -1", "--spp -1"},
            {"--bounces -1", "--bounces -1"},
            {"--time-limit -1", "--time-limit"},
            {"--exposure nan", "--exposure"},
            {"--max-distance inf", "--max-distance"},
            {"--cone-aperture-deg 0", "--cone-aperture-deg"},
            {"--step-factor 0", "--step-factor"},
            {"--diffuse-cones 0", "--diffuse-cones"},
            {"--ao-strength 2", "--ao-strength"},
            {"--gather-scale 3", "--gather-scale"},
            {"--photon-spacing 0.1", "--photon-spacing"},
            {"--photon-spacing nan", "--photon-spacing"},
            {"--mode voxels --level 40", "--level"},
            {"--level -1", "--level -1"},
            {"--width -1", "--width"},
            {"--diffuse-cones -1", "--diffuse-cones -1"},
            {"--max-memory 0", "--max-memory 0"},
            {"--max-memory -5", "--max-memory -5"},
    };
    for (const auto& [args, option] : cases) {
        SCOPED_TRACE(args);
        TempDir out;
        // Small, so that a value wrongly accepted renders quickly (and fails the test, not the clock).
        const std::string small = args.find("--voxel-res") == std::string::npos ? " --voxel-res 32 " : " ";
        const auto r = runVct("render " + scene + small + args + " -o " + out.file("out.exr"));
        EXPECT_EQ(r.exitCode, 2) << r.err;
        EXPECT_NE(r.err.find(option), std::string::npos) << r.err;
        EXPECT_TRUE(fs::is_empty(out.path));
    }
}

std::vector<std::string> warningLines(const std::string& err) {
    std::vector<std::string> lines;
    size_t start = 0;
    while (start < err.size()) {
        size_t end = err.find('\n', start);
        if (end == std::string::npos) end = err.size();
        const std::string line = err.substr(start, end - start);
        if (line.starts_with("vct: warning: ")) lines.push_back(line);
        start = end + 1;
    }
    return lines;
}

// A missing texture (referenced by two materials): exit 0, one warning naming it, and the image
// of the twin file without the texture, exactly (tolerance 0: the fallback is the material's
// constant colour, and the renderer is deterministic for a seed).
void expectFallback(const std::string& file, const std::string& twin) {
    SCOPED_TRACE(file);
    TempDir dir;
    const std::string args = kSmall + " --mode direct --spp 1";
    const auto a =
            runVct("render " + shellQuote((kCorpus / file).string()) + args + " -o " + dir.file("a.exr"));
    ASSERT_EQ(a.exitCode, 0) << a.err;
    const auto warnings = warningLines(a.err);
    ASSERT_EQ(warnings.size(), 1u) << a.err;
    EXPECT_NE(warnings[0].find("not_there.png"), std::string::npos) << warnings[0];
    const auto b =
            runVct("render " + shellQuote((kCorpus / twin).string()) + args + " -o " + dir.file("b.exr"));
    ASSERT_EQ(b.exitCode, 0) << b.err;
    EXPECT_TRUE(warningLines(b.err).empty()) << b.err;
    Result<Image> ia = readImage(dir.file("a.exr")), ib = readImage(dir.file("b.exr"));
    ASSERT_TRUE(ia.ok() && ib.ok());
    ASSERT_EQ(ia->pixels.size(), ib->pixels.size());
    for (size_t i = 0; i < ia->pixels.size(); ++i) ASSERT_EQ(ia->pixels[i], ib->pixels[i]) << "pixel " << i;
    // The surface is lit and seen: the fallback is the colour, not black.
    EXPECT_GT(luminance(test::meanPixel(*ia)), 0.0f);
}

TEST(Malformed, MissingTextureIsOneWarningAndTheConstantColour) {
    expectFallback("obj/missing_texture.obj", "obj/no_texture.obj");
    expectFallback("gltf/missing_texture.gltf", "gltf/no_texture.gltf");
}

TEST(Malformed, MissingMtlIsOneWarningAndTheDefaultMaterial) {
    const auto r = runVct("info " + shellQuote((kCorpus / "obj/missing_mtl.obj").string()));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto warnings = warningLines(r.err);
    ASSERT_EQ(warnings.size(), 1u) << r.err;
    EXPECT_NE(warnings[0].find("not_there.mtl"), std::string::npos);
    EXPECT_EQ(nlohmann::json::parse(r.out)["materials"].get<int>(), 1);  // the default one
}

TEST(Malformed, NonUtf8NamesLoadAndArePrintedAsValidJson) {
    // Object, group and material names in Latin-1: only labels.
    const auto r = runVct("info " + shellQuote((kCorpus / "obj/non_utf8_names.obj").string()));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["triangles"].get<int>(), 1);
    // A file name in Latin-1: `info` prints it (as U+FFFD) instead of failing on the JSON output.
    TempDir dir;
    const std::string latin1 = dir.file("caf\xe9.obj");
    fs::copy_file(kCorpus / "obj/degenerate.obj", latin1);
    const auto named = runVct("info " + shellQuote(latin1));
    ASSERT_EQ(named.exitCode, 0) << named.err;
    const auto j = nlohmann::json::parse(named.out);
    EXPECT_NE(j["file"].get<std::string>().find("caf\xef\xbf\xbd.obj"), std::string::npos);
    TempDir out;
    const auto rendered = runVct("render " + shellQuote(latin1) + kSmall + " -o " + out.file("caf\xe9.png"));
    EXPECT_EQ(rendered.exitCode, 0) << rendered.err;
    EXPECT_TRUE(fs::is_regular_file(out.file("caf\xe9.png")));
    // Missing, it is named with its bytes as they are.
    const auto missing = runVct("info " + shellQuote(dir.file("\xff\xfe.obj")));
    EXPECT_EQ(missing.exitCode, 2);
    EXPECT_NE(missing.err.find("\xff\xfe.obj"), std::string::npos) << missing.err;
}

TEST(Malformed, FifosAndDevicesAreRefusedInsteadOfBlocking) {
    // Opening a FIFO for reading blocks until a writer comes, and /dev/zero never ends: each is
    // refused by its type (a 20 s bound turns a regression into a failure, not a hung suite).
    TempDir dir;
    for (const char* name : {"f.obj", "f.gltf", "f.json", "f.exr"})
        ASSERT_EQ(::mkfifo(dir.file(name).c_str(), 0600), 0);
    for (const char* name : {"f.obj", "f.gltf", "f.json"}) {
        const auto r = runVct("info " + dir.file(name), 20);
        EXPECT_EQ(r.exitCode, 2) << name << "\n" << r.err;
        EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    }
    const auto c = runVct("compare " + dir.file("f.exr") + " " + dir.file("f.exr"), 20);
    EXPECT_EQ(c.exitCode, 2) << c.err;
    EXPECT_NE(c.err.find("not a regular file"), std::string::npos) << c.err;
    test::writeText(dir.file("zero.json"), R"({"meshes": [{"file": ")" +
                                                   (kCorpus / "obj/degenerate.obj").string() +
                                                   R"("}], "environment": {"map": "/dev/zero"}})");
    const auto z = runVct("info " + dir.file("zero.json"), 20);
    EXPECT_EQ(z.exitCode, 2) << z.err;
    EXPECT_NE(z.err.find("/environment/map"), std::string::npos) << z.err;
}

// In process: the MTL format's one-number colour is grey, which tinyobjloader alone reads as red.
TEST(Malformed, OneNumberMtlColourIsGreyAndTwoNumbersAreAnError) {
    TempDir dir;
    test::writeText(dir.file("g.mtl"), "newmtl g\nKd 0.5\nKs 0.25\nKe 0\n");
    test::writeText(dir.file("g.obj"), "mtllib g.mtl\nv 0 0 0\nv +1 0 0\nv 0 +1. 0\nusemtl g\nf 1 2 3\n");
    Scene scene;
    TextureCache textures(scene);
    const Status s = loadObj(dir.file("g.obj"), scene, MeshImport{}, textures);
    ASSERT_TRUE(s.ok()) << s.error().message;
    ASSERT_EQ(scene.materials.size(), 1u);
    EXPECT_EQ(scene.materials[0].albedo, vec3(0.5f));
    EXPECT_EQ(scene.materials[0].specular, vec3(0.25f));
    EXPECT_EQ(scene.materials[0].emission, vec3(0.0f));
    EXPECT_EQ(scene.worldBounds().max, vec3(1.0f, 1.0f, 0.0f));  // "+1" is 1, not an error

    test::writeText(dir.file("g.mtl"), "newmtl g\nKd 0.5 0.5\n");
    Scene other;
    TextureCache otherTextures(other);
    const Status bad = loadObj(dir.file("g.obj"), other, MeshImport{}, otherTextures);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("g.mtl:2: Kd has 2 numbers"), std::string::npos)
            << bad.error().message;
    (void)takeWarnings();
}

// A negative MTL value in any colour is replaced, not only in Kd (a negative Ke is negative light).
TEST(Malformed, NegativeMtlValuesAreReplacedByZeroWithAWarning) {
    TempDir dir;
    test::writeText(dir.file("n.mtl"), "newmtl n\nKd 0.5 0.5 0.5\nKs -0.1 0 0\nKe 0 -2 1\n");
    test::writeText(dir.file("n.obj"), "mtllib n.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl n\nf 1 2 3\n");
    (void)takeWarnings();
    Scene scene;
    TextureCache textures(scene);
    ASSERT_TRUE(loadObj(dir.file("n.obj"), scene, MeshImport{}, textures).ok());
    EXPECT_EQ(scene.materials[0].albedo, vec3(0.5f));
    EXPECT_EQ(scene.materials[0].specular, vec3(0.0f));
    EXPECT_EQ(scene.materials[0].emission, vec3(0.0f, 0.0f, 1.0f));
    const auto warnings = takeWarnings();
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("material 'n'"), std::string::npos);
}

}  // namespace
}  // namespace vct
