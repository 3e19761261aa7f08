target_sources(vct_lib PRIVATE voxelize.cpp merge.cpp)
