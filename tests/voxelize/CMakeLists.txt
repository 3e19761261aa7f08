# The voxelizer (src/vct/voxelize): exact overlap, clipped coverage, merging, determinism.
vct_test(voxelize_tests unit voxelize_test.cpp)
