# millviz_validation: the paper's claims, each owned once (the paper's words, the measurement under each
# definition, the rule, the verdict), evaluated by the same code for one seed or many. Reads run folders
# through output/.
add_library(millviz_validation STATIC measures.cpp claims.cpp)
target_include_directories(millviz_validation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(millviz_validation PUBLIC millviz_output millviz_sim millviz_scenes millviz_util PRIVATE nlohmann_json::nlohmann_json)
