cmake_minimum_required(VERSION 3.25)
project(millviz VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Determinism: no fast-math, no FMA contraction (results must not depend on the compiler's fusing
# choices), no -march=native (the binary's results must not depend on the build machine's CPU).
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off -fno-fast-math)
# Position-independent code in every library, so that the Python module (python/, a shared object) links
# them too; -fno-semantic-interposition keeps the inlining of a non-PIC build (the same arithmetic: no
# fast-math, no contraction).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# A static library's sources compile without waiting for the libraries it links (they are only needed
# at link time): a clean Release build on 2 cores 161 -> 142 s; the sanitized unity build gains more.
set(CMAKE_OPTIMIZE_DEPENDENCIES ON)
add_compile_options(-fno-semantic-interposition)

# Fuzzing build (tests/fuzz/run.sh): clang with libFuzzer, AddressSanitizer and UndefinedBehaviorSanitizer
option(MILLVIZ_FUZZ "build the libFuzzer harnesses (clang only)" OFF)
if(MILLVIZ_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Sanitizer build (tests/sanitize/run.sh, CTest label sanitize): the whole suite under AddressSanitizer
# and UndefinedBehaviorSanitizer in its own build folder
option(MILLVIZ_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(MILLVIZ_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(MILLVIZ_SANITIZE=1)  # e.g. the ensemble's workers run LeakSanitizer before _exit
endif()

find_package(OpenMP REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(OpenSSL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)

enable_testing()

add_subdirectory(util)
add_subdirectory(scenes)
add_subdirectory(sim)
add_subdirectory(output)
add_subdirectory(validation)
add_subdirectory(render)
add_subdirectory(figures)
add_subdirectory(runs)
add_subdirectory(app)
# The system python3 (Debian's, for which python3-numpy, python3-pandas, python3-vtk9 ... install), also
# when another python3 comes first on PATH
find_program(MILLVIZ_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH DOC "the system python3")
if(NOT MILLVIZ_SYSTEM_PYTHON)
  find_program(MILLVIZ_SYSTEM_PYTHON NAMES python3 REQUIRED)
endif()
add_subdirectory(python)
add_subdirectory(tests)
if(MILLVIZ_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
add_subdirectory(bench)
