# millviz_scenes: scene files (TOML) and their typed, validated representation with units.
# Depends on util/ only.
set(SCENE_FILES base run01 run02 run03 run04 run05 run06 run07 run08 run09 run10 run11 run12 run13 run14 run15 run16)
set(EMBED ${CMAKE_CURRENT_BINARY_DIR}/embedded_scenes.inc)
set(EMBED_CONTENT "struct EmbeddedScene { const char* name; const char* text; };\nconst EmbeddedScene kEmbeddedScenes[] = {\n")
set(SCENE_PATHS)
foreach(s ${SCENE_FILES})
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${s}.toml TXT)
  string(APPEND EMBED_CONTENT "  {\"${s}\", R\"millviz_scene(${TXT})millviz_scene\"},\n")
  list(APPEND SCENE_PATHS ${CMAKE_CURRENT_SOURCE_DIR}/${s}.toml)
endforeach()
string(APPEND EMBED_CONTENT "};\n")
file(WRITE ${EMBED}.new "${EMBED_CONTENT}")
file(COPY_FILE ${EMBED}.new ${EMBED} ONLY_IF_DIFFERENT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SCENE_PATHS})

add_library(millviz_scenes STATIC scene.cpp)
target_include_directories(millviz_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(millviz_scenes PUBLIC millviz_util PRIVATE tomlplusplus::tomlplusplus)
