# The voxelizer (src/vct/voxelize): exact overlap, clipped coverage, merging, determinism.
vct_test(voxelize_tests unit voxelize_test.cpp)
# Crytek Sponza from ../shared/scenes at R = 512: timing and counts (skips when absent).
vct_test(voxelize_scene_tests scenes voxelize_scene_test.cpp)
