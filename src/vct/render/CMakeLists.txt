target_sources(vct_lib PRIVATE
  ray_scene.cpp
  surface.cpp
  lights.cpp
  gbuffer.cpp
  direct.cpp
  voxel_view.cpp
  vct.cpp
  upsample.cpp
  indirect_filter.cpp
  gather_plan.cpp
  renderer.cpp)
