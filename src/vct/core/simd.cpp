#include "vct/core/simd.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>

namespace vct {
namespace {

SimdPath initialPath() {
    const char* env = std::getenv("VCT_SIMD");
    if (env && std::strcmp(env, "scalar") == 0) return SimdPath::kScalar;
    if (env && std::strcmp(env, "avx2") == 0) return std::min(SimdPath::kAvx2, detectedSimdPath());
    return detectedSimdPath();
}

std::atomic<SimdPath>& activePath() {
    static std::atomic<SimdPath> path{initialPath()};
    return path;
}

}  // namespace

SimdPath detectedSimdPath() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) return SimdPath::kScalar;
    // libgcc's feature bits include the OS's saving of the zmm registers (XCR0).
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
        __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw"))
        return SimdPath::kAvx512;
    return SimdPath::kAvx2;
#endif
    return SimdPath::kScalar;
}

SimdPath activeSimdPath() {
    return activePath().load(std::memory_order_relaxed);
}

void setSimdPath(SimdPath path) {
    path = std::min(path, detectedSimdPath());
    activePath().store(path, std::memory_order_relaxed);
}

const char* simdPathName(SimdPath path) {
    switch (path) {
        case SimdPath::kAvx512:
            return "avx512";
        case SimdPath::kAvx2:
            return "avx2";
        case SimdPath::kScalar:
            break;
    }
    return "scalar";
}

}  // namespace vct
