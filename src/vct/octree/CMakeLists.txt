target_sources(vct_lib PRIVATE build.cpp dynamic.cpp sample.cpp)
