# One library holds every pass; the folders name the pipeline stages.
add_library(vct_lib STATIC)
target_include_directories(vct_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vct_lib
  PUBLIC vct_options glm::glm fmt::fmt TBB::tbb
  PRIVATE embree tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF OpenEXR::OpenEXR OpenEXR::OpenEXRCore PkgConfig::stb
          nlohmann_json::nlohmann_json)

add_subdirectory(vct/core)
add_subdirectory(vct/scene)
add_subdirectory(vct/image)
add_subdirectory(vct/voxelize)
add_subdirectory(vct/octree)
add_subdirectory(vct/filter)
add_subdirectory(vct/inject)
add_subdirectory(vct/cone)
add_subdirectory(vct/render)
add_subdirectory(vct/reference)
add_subdirectory(apps)
