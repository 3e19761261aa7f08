#include "vct/core/simd.h"

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace vct {
namespace {

SimdPath initialPath() {
    const char* env = std::getenv("VCT_SIMD");
    if (env && std::strcmp(env, "scalar") == 0) return SimdPath::kScalar;
    return detectedSimdPath();
}

std::atomic<SimdPath>& activePath() {
    static std::atomic<SimdPath> path{initialPath()};
    return path;
}

}  // namespace

SimdPath detectedSimdPath() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return SimdPath::kAvx2;
#endif
    return SimdPath::kScalar;
}

SimdPath activeSimdPath() {
    return activePath().load(std::memory_order_relaxed);
}

void setSimdPath(SimdPath path) {
    if (path == SimdPath::kAvx2 && detectedSimdPath() == SimdPath::kScalar) path = SimdPath::kScalar;
    activePath().store(path, std::memory_order_relaxed);
}

const char* simdPathName(SimdPath path) {
    return path == SimdPath::kAvx2 ? "avx2" : "scalar";
}

}  // namespace vct
