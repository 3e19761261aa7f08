vct_test(cli_tests cli cli_test.cpp)
vct_test(shared_scene_tests scenes shared_scenes_test.cpp)
