target_sources(vct_lib PRIVATE build.cpp sample.cpp)
