// `vct info` on the real scenes of ../shared/scenes reports the triangle counts their READMEs
// state. Skipped, with a message, when the scenes are absent.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run.h"

namespace vct {
namespace {

struct SharedScene {
    const char* path;
    int triangles;  // from the scene's README
};

class SharedScenes : public ::testing::TestWithParam<SharedScene> {};

TEST_P(SharedScenes, InfoReportsTheReadmeTriangleCount) {
    const std::string path = std::string(VCT_SHARED_SCENES_DIR) + "/" + GetParam().path;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared scene absent: " << path;
    const auto r = test::runVct("info '" + path + "'");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["triangles"].get<int>(), GetParam().triangles);
}

INSTANTIATE_TEST_SUITE_P(Readme, SharedScenes,
                         ::testing::Values(SharedScene{"cornell-box/CornellBox-Original.obj", 36},
                                           SharedScene{"cornell-box/CornellBox-Sphere.obj", 2188},
                                           SharedScene{"crytek-sponza/sponza.obj", 262249},
                                           SharedScene{"dabrovic-sponza/sponza.obj", 66450},
                                           SharedScene{"sibenik/sibenik.obj", 75284},
                                           SharedScene{"conference/conference.obj", 331179},
                                           SharedScene{"damaged-helmet/DamagedHelmet.gltf", 15452}),
                         [](const auto& param) {
                             std::string name =
                                     std::filesystem::path(param.param.path).parent_path().string();
                             for (char& c : name)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return name + "_" + std::to_string(param.index);
                         });

}  // namespace
}  // namespace vct
