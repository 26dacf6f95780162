# millviz_render: GL context (OSMesa or EGL surfaceless, both opened at run time), sphere-impostor
# renderer, colour map, overlay and text (cairo, Pango), PNG (stb), video (libav). Takes plain frame data; does not depend on sim/.
# The OSMesa and EGL headers give types and constants only: nothing links to libOSMesa or libEGL.
pkg_check_modules(OSMESA REQUIRED osmesa)
pkg_check_modules(EGL REQUIRED egl)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(LIBAV IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
find_package(glm REQUIRED)
pkg_check_modules(PANGO REQUIRED IMPORTED_TARGET cairo pangocairo pangoft2 fontconfig)

set(video_source video_none.cpp)
if(LIBAV_FOUND)
  set(video_source video_libav.cpp)
else()
  message(WARNING "FFmpeg development files not found: millviz builds without --video")
endif()
add_library(millviz_render STATIC colormap.cpp gl_context.cpp renderer.cpp image.cpp overlay.cpp text.cpp ${video_source})
target_include_directories(millviz_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# never merged into a unity build (the sanitized build's, tests/sanitize/run.sh): renderer.cpp calls GL
# through the context's entry points (gl_api.h), which the GL headers of its neighbours would shadow
set_target_properties(millviz_render PROPERTIES UNITY_BUILD OFF)
target_include_directories(millviz_render PRIVATE ${OSMESA_INCLUDE_DIRS} ${EGL_INCLUDE_DIRS})
target_link_libraries(millviz_render PUBLIC millviz_util PkgConfig::STB PkgConfig::PANGO PRIVATE glm::glm ${CMAKE_DL_LIBS})
if(LIBAV_FOUND)
  target_link_libraries(millviz_render PRIVATE PkgConfig::LIBAV)
endif()
