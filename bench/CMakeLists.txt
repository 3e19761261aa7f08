# Google Benchmark programs: per-stage throughput on the built-in Cornell box. Not registered with
# CTest; run them by hand (docs/PERFORMANCE.md), e.g. build/release/bench/vct_benchmarks.
find_package(benchmark REQUIRED)

add_executable(vct_benchmarks vct_benchmarks.cpp)
target_link_libraries(vct_benchmarks PRIVATE vct_lib benchmark::benchmark)
