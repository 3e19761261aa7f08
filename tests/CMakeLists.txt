include(GoogleTest)

# vct_test(NAME LABEL sources...): one GoogleTest binary per folder and label.
# Labels: 'unit' (fast, pure functions), 'render' (renders small images), 'cli' (runs the vct
# binary), 'scenes' (reads ../shared/scenes and skips itself with a message when they are absent),
# 'corpus' (Debian's assimp-testmodels; skips itself when the package is absent).
function(vct_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vct_lib vct_test_support GTest::gtest GTest::gtest_main
                                        nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    VCT_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    VCT_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output"
    VCT_SHARED_SCENES_DIR="${PROJECT_SOURCE_DIR}/../shared/scenes"
    VCT_CLI_PATH="$<TARGET_FILE:vct>")
  add_dependencies(${name} vct)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endfunction()

add_library(vct_test_support STATIC support/test_scenes.cpp support/run.cpp)
target_compile_definitions(vct_test_support PRIVATE VCT_CLI_PATH="$<TARGET_FILE:vct>"
                                                    VCT_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
target_include_directories(vct_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(vct_test_support PUBLIC vct_lib)

add_subdirectory(image)
add_subdirectory(scene)
add_subdirectory(voxelize)
add_subdirectory(render)
add_subdirectory(cli)
add_subdirectory(octree)
add_subdirectory(vct)
add_subdirectory(reliability)

# The layering rules of src/ (which folder may include which): the table and its check are
# tests/layering/check_layering.cmake (plain CMake); docs/architecture.md shows the same table.
add_test(NAME Layering.IncludesFollowTheTable
         COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}/src -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.cmake)
set_tests_properties(Layering.IncludesFollowTheTable PROPERTIES LABELS unit)
