target_sources(vct_lib PRIVATE
  scene.cpp
  animation.cpp
  texture.cpp
  texture_cache.cpp
  load_obj.cpp
  load_gltf.cpp
  scene_json.cpp
  cornell_box.cpp)
