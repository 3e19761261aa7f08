vct_test(octree_tests unit half_test.cpp octree_test.cpp filter_test.cpp sample_test.cpp cone_batch_test.cpp dynamic_test.cpp reference.cpp)
