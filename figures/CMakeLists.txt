# millviz_figures: the paper's Figures 2-6 (recipes, data, cairo and Pango plots) and the validation report.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-svg cairo-pdf pangocairo)
add_library(millviz_figures STATIC plot.cpp figures.cpp bands.cpp)
target_include_directories(millviz_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(millviz_figures PUBLIC millviz_validation millviz_output millviz_render millviz_scenes PRIVATE PkgConfig::CAIRO nlohmann_json::nlohmann_json)
