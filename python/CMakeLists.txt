# The Python module millviz (docs/python.md): the compiled core _millviz (pybind11, Debian's pybind11-dev)
# linking runs/, and the package python/millviz/ beside it in build/python/millviz/, the folder the set-up
# puts on the system Python's path (scripts/setup.sh writes a millviz.pth).
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE ${MILLVIZ_SYSTEM_PYTHON})
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_millviz millviz_module.cpp)
target_link_libraries(_millviz PRIVATE millviz_runs nlohmann_json::nlohmann_json)
target_compile_definitions(_millviz PRIVATE MILLVIZ_VERSION="${PROJECT_VERSION}")
set(MILLVIZ_PY_DIR ${CMAKE_BINARY_DIR}/python/millviz)
set_target_properties(_millviz PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MILLVIZ_PY_DIR})
configure_file(millviz/__init__.py ${MILLVIZ_PY_DIR}/__init__.py COPYONLY)
