target_sources(vct_lib PRIVATE cone_batch.cpp cone_trace.cpp)
