vct_test(scene_tests unit
  scene_json_test.cpp
  obj_loader_test.cpp
  gltf_loader_test.cpp
  texture_test.cpp
  animation_test.cpp)
target_link_libraries(scene_tests PRIVATE PkgConfig::stb)
