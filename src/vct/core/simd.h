// Which instruction set the hot kernels use (the cone tracer's brick lookups). The build's
// baseline is x86-64-v3 (CMake option VCT_X86_64_V3); kernels for wider sets are compiled with
// per-function target attributes and chosen at run time, so one binary runs on any x86-64 and
// uses what the CPU has. The scalar kernels stay as the reference: tests compare both paths.
#pragma once

namespace vct {

enum class SimdPath { kScalar, kAvx2 };

/// The widest path this CPU supports.
SimdPath detectedSimdPath();

/// The path the kernels use: detectedSimdPath(), unless the environment variable VCT_SIMD is
/// "scalar" (read once) or setSimdPath was called. Process-wide.
SimdPath activeSimdPath();
void setSimdPath(SimdPath path);

const char* simdPathName(SimdPath path);

}  // namespace vct
