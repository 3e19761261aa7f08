vct_test(vct_tests render injection_test.cpp furnace_test.cpp gather_test.cpp frame_test.cpp flicker_test.cpp gather_scale_test.cpp simd_test.cpp
         quality_scenes_test.cpp)
vct_test(vct_scene_tests scenes sponza_test.cpp)
