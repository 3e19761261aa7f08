vct_test(octree_tests unit octree_test.cpp filter_test.cpp sample_test.cpp dynamic_test.cpp reference.cpp)
