# The millviz CLI: one file per command (its flags and a short body calling runs/), and main. Nothing
# includes app/.
add_executable(millviz main.cpp cli_run.cpp cli_table1.cpp cli_figures.cpp cli_ensemble.cpp cli_tools.cpp cli_study.cpp)
target_link_libraries(millviz PRIVATE millviz_runs)
target_compile_definitions(millviz PRIVATE MILLVIZ_VERSION="${PROJECT_VERSION}")
if(TARGET CLI11::CLI11)
  target_link_libraries(millviz PRIVATE CLI11::CLI11)
endif()
