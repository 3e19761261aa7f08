set(octree_test_sources octree_test.cpp filter_test.cpp sample_test.cpp reference.cpp)
# Octree::findNode calls mortonEncode from voxelize.cpp; until that file is part of vct_lib the
# test links weak stand-ins (morton_fallback.cpp), which the library's definitions override.
get_target_property(vct_lib_sources vct_lib SOURCES)
if(NOT vct_lib_sources MATCHES "/voxelize/[^;]*\\.cpp")
  list(APPEND octree_test_sources morton_fallback.cpp)
endif()
vct_test(octree_tests unit ${octree_test_sources})
