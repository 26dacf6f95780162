# millviz_output: the run folder. Every file name of a run, the CSV and VTK writers with their headers,
# and the readers (figures/ reads runs only through it). Depends on sim/ (its record types) and util/.
add_library(millviz_output STATIC run_folder.cpp)
target_include_directories(millviz_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(millviz_output PUBLIC millviz_sim millviz_scenes millviz_util PRIVATE nlohmann_json::nlohmann_json)
