# The millviz CLI: plans what a command needs, runs it, writes outputs. Nothing includes app/.
add_executable(millviz main.cpp run.cpp frames.cpp convergence.cpp)
target_link_libraries(millviz PRIVATE millviz_sim millviz_render millviz_figures millviz_scenes nlohmann_json::nlohmann_json)
target_compile_definitions(millviz PRIVATE MILLVIZ_GIT_REVISION="${MILLVIZ_GIT_REVISION}"
                                           MILLVIZ_VERSION="${PROJECT_VERSION}")
if(TARGET CLI11::CLI11)
  target_link_libraries(millviz PRIVATE CLI11::CLI11)
endif()
