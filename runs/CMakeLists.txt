# millviz_runs: everything between a parsed command line and the files: one run's pipeline (plan,
# trajectory store, advance, writers, manifest), batches of runs grouped by trajectory and their executors
# (threads, forked workers, a Slurm array), Table 1, the figure sets, ensembles (plan, task, collect,
# statistics), studies over scene keys, the cache commands, the HTML report, and the studies of the engine (convergence, bench).
add_library(millviz_runs STATIC run.cpp pipeline.cpp trajectory_store.cpp batch.cpp table1.cpp figure_set.cpp check.cpp
                                bench.cpp ensemble.cpp ensemble_plan.cpp slurm.cpp ensemble_stats.cpp frames.cpp
                                convergence.cpp progress.cpp report.cpp cache.cpp compare.cpp study.cpp)
target_include_directories(millviz_runs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(millviz_runs PUBLIC millviz_figures millviz_validation millviz_output millviz_sim millviz_render
                                          millviz_scenes millviz_util PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
target_compile_definitions(millviz_runs PRIVATE MILLVIZ_VERSION="${PROJECT_VERSION}")
# git revision of the build (regenerated at every build, rewritten only when it changes)
add_custom_target(millviz_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/git_revision.h
          -P ${CMAKE_SOURCE_DIR}/scripts/git_revision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/git_revision.h)
add_dependencies(millviz_runs millviz_git_revision)
