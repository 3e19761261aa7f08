# libFuzzer targets for the readers of untrusted input: OBJ+MTL, glTF/GLB, the scene JSON and
# images (scripts/fuzz.sh builds the `fuzz` preset and runs each for a bounded time).
#
# Built with clang's -fsanitize=fuzzer,address,undefined from only the sources the readers need
# (src/vct/core, scene, image — taken from vct_lib's source list, so nothing is listed twice). The
# header-only parsers (tinyobjloader, tinygltf, stb_image) are compiled from their Debian headers
# into the fuzz library, instrumented, instead of linking Debian's uninstrumented shared objects:
# the same code, but the fuzzer sees its branches and ASan its memory accesses.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "VCT_BUILD_FUZZERS needs clang (libFuzzer): use `cmake --preset fuzz`, or "
                      "-DCMAKE_CXX_COMPILER=clang++")
endif()

get_target_property(vct_sources vct_lib SOURCES)
list(FILTER vct_sources INCLUDE REGEX "/src/vct/(core|scene|image)/[^/]+\\.cpp$")

set(vct_fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

add_library(vct_fuzz_lib STATIC ${vct_sources} third_party.cpp)
target_include_directories(vct_fuzz_lib PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(vct_fuzz_lib
  PUBLIC vct_options glm::glm fmt::fmt TBB::tbb OpenEXR::OpenEXR OpenEXR::OpenEXRCore nlohmann_json::nlohmann_json)
# The include directories of the header-only parsers, without their shared objects.
target_include_directories(vct_fuzz_lib SYSTEM PRIVATE
  $<TARGET_PROPERTY:tinyobjloader::tinyobjloader,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:TinyGLTF::TinyGLTF,INTERFACE_INCLUDE_DIRECTORIES>
  ${stb_INCLUDE_DIRS})
target_compile_options(vct_fuzz_lib PUBLIC ${vct_fuzz_flags} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(vct_fuzz_lib PUBLIC -fsanitize=address,undefined)
# stb_image calls memcpy(NULL, p, 0) for an empty chunk when it has no buffer yet (found by
# fuzz_image, docs/RELIABILITY.md): undefined by the letter of C, a no-op in glibc, and in Debian's
# header, which vct cannot patch. Every other UBSan check stays on for the parsers.
set_source_files_properties(third_party.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=nonnull-attribute)

set(vct_fuzzers fuzz_obj fuzz_gltf fuzz_scene_json fuzz_image)
foreach(name IN LISTS vct_fuzzers)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE vct_fuzz_lib)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE VCT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
add_custom_target(fuzzers DEPENDS ${vct_fuzzers})
