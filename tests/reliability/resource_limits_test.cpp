// Resource limits through the `vct` binary: the octree's pools are sized before they are
// allocated, so a voxel resolution whose pools exceed --max-memory fails with the estimate and the
// limit in the message, without having used that memory; the voxelization counts its memory as it
// goes and stops at the limit; the default limit is ¾ of the RAM.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cstdint>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run.h"
#include "support/test_scenes.h"

namespace vct {
namespace {

using test::TempDir;

struct Measured {
    int exitCode = -1;
    std::string err;
    long maxRssKiB = 0;  // of vct itself, from wait4
};

// Runs vct without a shell, so that wait4 reports the peak resident memory of vct alone.
Measured runMeasured(const std::vector<std::string>& args) {
    TempDir dir;
    const std::string errPath = dir.file("stderr");
    std::vector<std::string> argv = {VCT_CLI_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (std::string& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
        const int fd = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
        if (fd >= 0) ::dup2(fd, 2);
        const int null = ::open("/dev/null", O_RDWR);
        if (null >= 0) ::dup2(null, 1);
        ::execv(cargv[0], cargv.data());
        ::_exit(127);
    }
    Measured m;
    int status = 0;
    rusage usage{};
    if (pid > 0 && ::wait4(pid, &status, 0, &usage) == pid) {
        m.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        m.maxRssKiB = usage.ru_maxrss;
    }
    std::ifstream in(errPath);
    std::stringstream ss;
    ss << in.rdbuf();
    m.err = ss.str();
    return m;
}

TEST(ResourceLimits, TooFineAVoxelResolutionFailsBeforeAllocatingWithEstimateAndLimit) {
    // The built-in Cornell box at R = 512: its voxelization takes about 100 MiB of cells and keys
    // (peak RSS 191 MiB), its octree pools about 850 MiB (halves). A limit of 400 MiB lets the voxelization
    // through and stops the pools; 50 MiB stops the voxelization itself.
    TempDir out;
    const Measured pools =
            runMeasured({"render", "--voxel-res", "512", "--max-memory", "400", "-o", out.file("box.png")});
    ASSERT_EQ(pools.exitCode, 2) << pools.err;
    std::smatch match;
    ASSERT_TRUE(std::regex_search(
            pools.err, match,
            std::regex(R"(pools would need ([0-9.]+) MiB, over the limit of 400\.0 MiB \(--max-memory\))")))
            << pools.err;
    const double needMiB = std::stod(match[1]);
    EXPECT_GT(needMiB, 700.0);
    // Had the pools been allocated, their resize (which value-initializes every byte) would have
    // made the process at least that large; it stays below (voxelization takes ~190 MiB, ASan more).
    EXPECT_LT(double(pools.maxRssKiB) / 1024.0, needMiB) << "peak RSS " << pools.maxRssKiB << " KiB";

    const Measured voxels =
            runMeasured({"render", "--voxel-res", "512", "--max-memory", "50", "-o", out.file("box.png")});
    ASSERT_EQ(voxels.exitCode, 2) << voxels.err;
    ASSERT_TRUE(std::regex_search(
            voxels.err, match,
            std::regex(
                    R"(voxelization at R = 512 would need more than ([0-9.]+) MiB, over the limit of 50\.0 MiB)")))
            << voxels.err;
    // It stopped at the limit: its peak is well below that of the whole voxelization (measured
    // 92 MiB against 191 MiB; 64 MiB of margin for allocator and sanitizer differences).
    EXPECT_LT(double(voxels.maxRssKiB), double(pools.maxRssKiB) - 64.0 * 1024.0)
            << "peak RSS " << voxels.maxRssKiB << " KiB vs " << pools.maxRssKiB << " KiB";
    EXPECT_TRUE(std::filesystem::is_empty(out.path));
}

uint64_t memTotalBytes() {
    std::ifstream in("/proc/meminfo");
    std::string key;
    uint64_t kib = 0;
    std::string unit;
    while (in >> key >> kib >> unit)
        if (key == "MemTotal:") return kib * 1024;
    return 0;
}

TEST(ResourceLimits, DefaultMemoryLimitIsThreeQuartersOfTheRam) {
    TempDir dir;
    test::writeText(dir.file("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const auto r = test::runVct("info " + dir.file("tri.obj") + " --octree --voxel-res 16");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const uint64_t limit = nlohmann::json::parse(r.out)["octree"]["bytes"]["limit"].get<uint64_t>();
    const uint64_t ram = memTotalBytes();
    ASSERT_GT(ram, 0u);
    // sysconf's physical pages are /proc/meminfo's MemTotal; 64 KiB covers the kB rounding.
    EXPECT_NEAR(double(limit), double(ram) * 0.75, 65536.0);
    // An explicit --max-memory replaces it (MiB).
    const auto e = test::runVct("info " + dir.file("tri.obj") + " --octree --voxel-res 16 --max-memory 100");
    ASSERT_EQ(e.exitCode, 0) << e.err;
    EXPECT_EQ(nlohmann::json::parse(e.out)["octree"]["bytes"]["limit"].get<uint64_t>(), 100u << 20);
}

}  // namespace
}  // namespace vct
