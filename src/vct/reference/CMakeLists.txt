target_sources(vct_lib PRIVATE path_tracer.cpp)
