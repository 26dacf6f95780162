# Micro-benchmarks of the kernels (Google Benchmark). The throughput figure is `millviz bench`.
find_package(benchmark REQUIRED)
add_executable(millviz_bench_kernels bench_kernels.cpp)
target_link_libraries(millviz_bench_kernels PRIVATE millviz_sim benchmark::benchmark)
add_executable(millviz_bench_render bench_render.cpp)
target_link_libraries(millviz_bench_render PRIVATE millviz_render benchmark::benchmark)
