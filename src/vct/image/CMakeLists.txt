target_sources(vct_lib PRIVATE image_io.cpp metrics.cpp)
