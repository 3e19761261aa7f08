target_sources(vct_lib PRIVATE inject.cpp)
