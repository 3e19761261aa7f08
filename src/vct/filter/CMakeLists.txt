target_sources(vct_lib PRIVATE mipmap.cpp)
