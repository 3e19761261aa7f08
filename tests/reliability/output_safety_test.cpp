// Output safety through the `vct` binary: an image is written to a temporary file beside the
// target and renamed onto it, so a render that fails — while loading, while rendering, or while
// writing — leaves an existing output byte for byte as it was, and no temporary behind.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run.h"
#include "support/test_scenes.h"
#include "vct/image/image.h"

namespace vct {
namespace {

namespace fs = std::filesystem;
using test::runVct;
using test::shellQuote;
using test::TempDir;

const fs::path kCorpus = fs::path(VCT_TEST_DATA_DIR) / "malformed";

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::vector<std::string> listing(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
    return names;
}

TEST(OutputSafety, FailedRendersLeaveAnExistingOutputUntouched) {
    TempDir dir;
    for (const char* name : {"out.png", "out.exr"}) {
        SCOPED_TRACE(name);
        const std::string out = dir.file(name);
        const auto good = runVct("render --width 24 --height 16 --voxel-res 32 -o " + out);
        ASSERT_EQ(good.exitCode, 0) << good.err;
        const std::string before = slurp(out);
        ASSERT_FALSE(before.empty());
        const std::string bad = shellQuote((kCorpus / "obj/index_out_of_range.obj").string());
        const std::string failing[] = {
                // fails while loading
                "render " + bad + " -o " + out,
                // fails on a value, after loading
                "render --width 0 -o " + out,
                // fails while rendering: the octree's limit is only known once the scene is voxelized
                "render --width 24 --height 16 --voxel-res 64 --max-memory 0.001 -o " + out,
        };
        for (const std::string& args : failing) {
            const auto r = runVct(args);
            EXPECT_EQ(r.exitCode, 2) << args << "\n" << r.err;
            EXPECT_EQ(slurp(out), before) << args;
        }
    }
    // Only the two outputs are there: no `.tmp-<pid>` files.
    std::vector<std::string> names = listing(dir.path);
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"out.exr", "out.png"}));
}

TEST(OutputSafety, AFailedWriteRemovesItsTemporary) {
    // The target is a directory: the temporary is written, the rename onto it fails.
    TempDir dir;
    fs::create_directory(dir.file("taken.png"));
    const auto r = runVct("render --width 16 --height 16 --voxel-res 32 -o " + dir.file("taken.png"));
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find("taken.png"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_directory(dir.file("taken.png")));
    EXPECT_EQ(listing(dir.path), std::vector<std::string>{"taken.png"});
}

TEST(OutputSafety, ASuccessfulRenderReplacesTheOutputWholly) {
    TempDir dir;
    const std::string out = dir.file("out.exr");
    ASSERT_EQ(runVct("render --width 24 --height 16 --voxel-res 32 -o " + out).exitCode, 0);
    const auto r = runVct("render --width 8 --height 4 --voxel-res 32 -o " + out);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    Result<Image> image = readImage(out);
    ASSERT_TRUE(image.ok()) << image.error().message;
    EXPECT_EQ(image->width, 8);
    EXPECT_EQ(image->height, 4);
    EXPECT_EQ(listing(dir.path), std::vector<std::string>{"out.exr"});
}

}  // namespace
}  // namespace vct
