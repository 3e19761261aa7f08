cmake_minimum_required(VERSION 3.25)
project(vct VERSION 0.1.0 DESCRIPTION "Voxel cone tracing on a sparse voxel octree" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VCT_X86_64_V3 "Compile for x86-64-v3 (AVX2, FMA, BMI2): -march=x86-64-v3" ON)
option(VCT_WERROR "Treat compiler warnings as errors" ON)
option(VCT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VCT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VCT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(VCT_BUILD_FUZZERS "Build the libFuzzer targets of fuzz/ (clang only; see scripts/fuzz.sh)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(PkgConfig REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
pkg_check_modules(stb REQUIRED IMPORTED_TARGET stb)

# Flags shared by every target of the project.
add_library(vct_options INTERFACE)
target_compile_options(vct_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                             -Wno-missing-field-initializers)
# GCC 12 reports -Wrestrict false positives inside libstdc++'s std::string at -O3 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(vct_options INTERFACE -Wno-restrict)
endif()
if(VCT_WERROR)
  target_compile_options(vct_options INTERFACE -Werror)
endif()
if(VCT_X86_64_V3)
  target_compile_options(vct_options INTERFACE -march=x86-64-v3)
elseif(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # Without AVX, GCC notes that functions passing 32-byte vector values (the filter's GCC vector
  # extensions) have another ABI than in an AVX build; they are internal to their translation
  # unit, and no such call crosses one.
  target_compile_options(vct_options INTERFACE -Wno-psabi)
endif()
target_compile_options(vct_options INTERFACE $<$<CONFIG:Release>:-O3>)
target_compile_definitions(vct_options INTERFACE GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL
                                                  VCT_VERSION="${PROJECT_VERSION}")
if(VCT_SANITIZE)
  target_compile_options(vct_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                               -fno-sanitize-recover=undefined)
  target_link_options(vct_options INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(src)
if(VCT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(VCT_BUILD_BENCHMARKS)
  add_subdirectory(bench)  # vct_benchmarks (Google Benchmark); not run by ctest
endif()

if(VCT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
