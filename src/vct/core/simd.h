// Which instruction set the hot kernels use (the cone tracer's brick lookups). The build's
// baseline is x86-64-v3 (CMake option VCT_X86_64_V3); kernels for wider sets are compiled with
// per-function target attributes and chosen at run time, so one binary runs on any x86-64 and
// uses what the CPU has. The scalar kernels stay as the reference: tests compare both paths.
#pragma once

namespace vct {

// Ordered: a path includes the ones before it (the AVX-512 path's kernels other than the cone
// march are AVX2's).
enum class SimdPath { kScalar, kAvx2, kAvx512 };

/// The widest path this CPU supports.
SimdPath detectedSimdPath();

/// The path the kernels use: detectedSimdPath(), unless the environment variable VCT_SIMD is
/// "scalar" or "avx2" (read once; a path the CPU lacks falls back to the widest it has) or
/// setSimdPath was called (likewise). Process-wide.
SimdPath activeSimdPath();
void setSimdPath(SimdPath path);

const char* simdPathName(SimdPath path);

}  // namespace vct
