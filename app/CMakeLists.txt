# The millviz CLI: plans what a command needs, runs it, writes outputs. Nothing includes app/.
add_executable(millviz main.cpp run.cpp pipeline.cpp trajectory_store.cpp commands.cpp bench.cpp ensemble.cpp ensemble_plan.cpp slurm.cpp ensemble_stats.cpp frames.cpp convergence.cpp progress.cpp report.cpp cache.cpp)
target_link_libraries(millviz PRIVATE millviz_validation millviz_output millviz_sim millviz_render millviz_figures millviz_scenes millviz_util nlohmann_json::nlohmann_json)
# git revision of the build (regenerated at every build, rewritten only when it changes)
add_custom_target(millviz_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/git_revision.h
          -P ${CMAKE_SOURCE_DIR}/scripts/git_revision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/git_revision.h)
add_dependencies(millviz millviz_git_revision)
target_include_directories(millviz PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(millviz PRIVATE MILLVIZ_VERSION="${PROJECT_VERSION}")
if(TARGET CLI11::CLI11)
  target_link_libraries(millviz PRIVATE CLI11::CLI11)
endif()
