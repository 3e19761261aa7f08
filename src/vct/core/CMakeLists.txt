target_sources(vct_lib PRIVATE check.cpp log.cpp simd.cpp)
