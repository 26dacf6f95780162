# millviz_util: atomic file writes, formatting, SHA-256, checked binary serialisation, constants.
# Depends on nothing else of millviz; every other folder may use it.
add_library(millviz_util STATIC io.cpp hash.cpp serial.cpp stats.cpp)
target_include_directories(millviz_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(millviz_util PRIVATE OpenSSL::Crypto)
