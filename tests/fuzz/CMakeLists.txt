# libFuzzer harnesses (configure with clang and -DMILLVIZ_FUZZ=ON; tests/fuzz/run.sh does it).
add_executable(millviz_fuzz_scene fuzz_scene.cpp)
target_link_libraries(millviz_fuzz_scene PRIVATE millviz_scenes)
target_link_options(millviz_fuzz_scene PRIVATE -fsanitize=fuzzer)
add_executable(millviz_fuzz_trajectory fuzz_trajectory.cpp)
target_link_libraries(millviz_fuzz_trajectory PRIVATE millviz_sim)
target_link_options(millviz_fuzz_trajectory PRIVATE -fsanitize=fuzzer)
