target_sources(vct_lib PRIVATE cone_trace.cpp)
