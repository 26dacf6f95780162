find_package(GTest REQUIRED)
include(GoogleTest)

# The explicit timeouts below are for the normal build; in the sanitized build (tests/sanitize/run.sh)
# tests run up to about 9 times slower under ASan + UBSan (cli_cluster: 30 s, 258 s), so there they are
# eight times as long (test discovery's 60 s is not scaled: listing the tests runs no simulation).
if(MILLVIZ_SANITIZE)
  set(MILLVIZ_TIMEOUT_SCALE 8)
else()
  set(MILLVIZ_TIMEOUT_SCALE 1)
endif()
math(EXPR MILLVIZ_TIMEOUT_300 "300 * ${MILLVIZ_TIMEOUT_SCALE}")

add_executable(millviz_unit_tests test_kinematics.cpp test_contacts.cpp test_energy.cpp test_frames.cpp
                                  test_stiff.cpp test_determinism.cpp test_scenes.cpp test_reaction.cpp
                                  test_replay.cpp test_engine_parts.cpp test_proximity.cpp test_ignition.cpp
                                  test_format.cpp test_claims.cpp test_progress.cpp)
target_link_libraries(millviz_unit_tests PRIVATE millviz_runs millviz_validation millviz_output millviz_sim GTest::gtest_main)
target_compile_definitions(millviz_unit_tests PRIVATE MILLVIZ_TEST_SCENES="${CMAKE_CURRENT_SOURCE_DIR}/scenes")
gtest_discover_tests(millviz_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_test(NAME cli_bad_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.sh $<TARGET_FILE:millviz>
                                    ${CMAKE_CURRENT_SOURCE_DIR}/scenes/broken ${CMAKE_CURRENT_BINARY_DIR}/cli_scratch)
set_tests_properties(cli_bad_input PROPERTIES LABELS unit)

add_test(NAME cli_determinism COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_determinism.sh $<TARGET_FILE:millviz>
                                      ${CMAKE_CURRENT_BINARY_DIR}/determinism_scratch)
set_tests_properties(cli_determinism PROPERTIES LABELS unit)

find_package(glm REQUIRED)
pkg_check_modules(CAIRO_T REQUIRED IMPORTED_TARGET cairo)
add_executable(millviz_image_tests image/test_image.cpp)
target_link_libraries(millviz_image_tests PRIVATE millviz_figures millviz_render millviz_sim glm::glm PkgConfig::CAIRO_T nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(millviz_image_tests PRIVATE MILLVIZ_IMAGE_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}/image")
# Every image test on both GL back ends (render/gl_context.h): OSMesa, and EGL on the surfaceless platform
# (test names prefixed egl.), against the same baselines.
gtest_discover_tests(millviz_image_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS image ENVIRONMENT MILLVIZ_TEST_GL=osmesa)
gtest_discover_tests(millviz_image_tests TEST_PREFIX egl. DISCOVERY_TIMEOUT 60 PROPERTIES LABELS image ENVIRONMENT MILLVIZ_TEST_GL=egl)

add_test(NAME cli_convergence COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_convergence.sh $<TARGET_FILE:millviz>
                                      ${CMAKE_CURRENT_BINARY_DIR}/convergence_scratch)
set_tests_properties(cli_convergence PROPERTIES LABELS unit)

add_test(NAME cli_compare COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_compare.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/compare_scratch)
set_tests_properties(cli_compare PROPERTIES LABELS unit)
add_test(NAME cli_study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_study.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/study_scratch)
set_tests_properties(cli_study PROPERTIES LABELS unit ENVIRONMENT MILLVIZ_TIMEOUT_SCALE=${MILLVIZ_TIMEOUT_SCALE})

add_test(NAME cli_cache COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_cache.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/cache_scratch)
set_tests_properties(cli_cache PROPERTIES LABELS unit)

add_test(NAME cli_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_resume.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/resume_scratch)
set_tests_properties(cli_resume PROPERTIES LABELS unit)
# CLI tests never touch the user's cache
set_tests_properties(cli_bad_input cli_determinism PROPERTIES ENVIRONMENT MILLVIZ_CACHE_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli_cache)

add_test(NAME stiff_suite COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stiff_suite.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/stiff_scratch)
set_tests_properties(stiff_suite PROPERTIES LABELS stiff)

# The dependency direction of ARCHITECTURE.md: each folder includes only what it may
add_test(NAME architecture_includes COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.py ${CMAKE_SOURCE_DIR})
set_tests_properties(architecture_includes PROPERTIES LABELS unit)
# The Python module (python/, docs/python.md) against the CLI's outputs, with pytest (Debian's python3-pytest)
add_test(NAME python_module COMMAND ${MILLVIZ_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties(python_module PROPERTIES LABELS unit TIMEOUT ${MILLVIZ_TIMEOUT_300}
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MILLVIZ_BIN=$<TARGET_FILE:millviz>;MILLVIZ_PY_SCRATCH=${CMAKE_CURRENT_BINARY_DIR}/python_scratch")
# docs/scenes.md is what the scene schema generates (millviz list --keys --markdown)
add_test(NAME scene_schema_doc COMMAND sh -c "\"$0\" list --keys --markdown | diff -u \"$1\" -" $<TARGET_FILE:millviz> ${CMAKE_SOURCE_DIR}/docs/scenes.md)
set_tests_properties(scene_schema_doc PROPERTIES LABELS unit)
# No function over 60 lines outside tests/ (the longest printed)
add_test(NAME function_length COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py ${CMAKE_SOURCE_DIR} 60)
set_tests_properties(function_length PROPERTIES LABELS unit)
add_test(NAME doc_citations COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_refs.py ${CMAKE_SOURCE_DIR})
set_tests_properties(doc_citations PROPERTIES LABELS unit)

add_test(NAME cli_ensemble COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_ensemble.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/ensemble_scratch)
set_tests_properties(cli_ensemble PROPERTIES LABELS unit)

add_test(NAME cli_full_disk COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_full_disk.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/full_disk_scratch)
set_tests_properties(cli_full_disk PROPERTIES LABELS unit)

add_test(NAME cli_shared_cache COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_shared_cache.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/shared_cache_scratch)
set_tests_properties(cli_shared_cache PROPERTIES LABELS unit)
add_test(NAME cli_table1 COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_table1.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/table1_scratch)
set_tests_properties(cli_table1 PROPERTIES LABELS unit)

# The suite again (but four long tests, named in run.sh), built with ASan + UBSan in build-asan/
# (tests/sanitize/run.sh); not inside itself
if(NOT MILLVIZ_SANITIZE)
  add_test(NAME sanitized_suite COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sanitize/run.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/../build-asan)
  # RUN_SERIAL: it builds and runs the suite on every core itself, so it does not share them with the others
  set_tests_properties(sanitized_suite PROPERTIES LABELS sanitize TIMEOUT 3600 RUN_SERIAL TRUE)
endif()

# libFuzzer harnesses of the scene and trajectory loaders under ASan + UBSan, about a minute in all (both
# fuzz at once, 30 s each; tests/fuzz/run.sh builds them with clang in build-fuzz/)
add_test(NAME fuzz_loaders COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/../build-fuzz 30)
set_tests_properties(fuzz_loaders PROPERTIES LABELS fuzz TIMEOUT 1800 RUN_SERIAL TRUE)  # builds on every core

# An ensemble through a real one-node Slurm cluster on localhost, started and stopped by the test (root,
# slurm-wlm and munge from scripts/install-deps.sh); about 30 s
add_test(NAME cli_cluster COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_cluster.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/cluster_scratch)
set_tests_properties(cli_cluster PROPERTIES LABELS cluster TIMEOUT ${MILLVIZ_TIMEOUT_300} ENVIRONMENT MILLVIZ_TIMEOUT_SCALE=${MILLVIZ_TIMEOUT_SCALE})

# The snapshots and snapshots.pvd of a small real run read with VTK's own readers (vtkPolyDataReader,
# vtkXMLPolyDataReader), from Debian's python3-vtk9, which installs for the system's python3.
add_test(NAME vtk_snapshots COMMAND ${MILLVIZ_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/vtk_snapshots.py $<TARGET_FILE:millviz>
                                    ${CMAKE_CURRENT_BINARY_DIR}/vtk_scratch)
set_tests_properties(vtk_snapshots PROPERTIES LABELS unit TIMEOUT ${MILLVIZ_TIMEOUT_300})

# ParaView's pvpython opens snapshots.pvd and reports the time values (Debian paraview, about 440 MB
# installed: not in CI). Only with -DMILLVIZ_PARAVIEW_TESTS=ON and pvpython found; label paraview.
option(MILLVIZ_PARAVIEW_TESTS "add the test that opens the snapshots' .pvd in ParaView's pvpython" OFF)
if(MILLVIZ_PARAVIEW_TESTS)
  find_program(MILLVIZ_PVPYTHON pvpython REQUIRED)
  add_test(NAME paraview_pvd COMMAND ${MILLVIZ_PVPYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/paraview_pvd.py $<TARGET_FILE:millviz>
                                     ${CMAKE_CURRENT_BINARY_DIR}/paraview_scratch)
  set_tests_properties(paraview_pvd PROPERTIES LABELS paraview TIMEOUT ${MILLVIZ_TIMEOUT_300})
endif()

# The mutation check (tests/mutation.py): six deliberate faults, each built in a scratch copy, each must
# make its guarding tests fail. Six Release builds (about 15-25 min on 2 cores): not in CI. Only with
# -DMILLVIZ_MUTATION_TESTS=ON; label mutation.
option(MILLVIZ_MUTATION_TESTS "add the mutation check (six faults, each built and tested)" OFF)
if(MILLVIZ_MUTATION_TESTS)
  add_test(NAME mutation COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mutation.py ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mutation_scratch)
  set_tests_properties(mutation PROPERTIES LABELS mutation TIMEOUT 7200)
endif()

# The report (millviz report) of a small real run in Debian's chromium, headless, over the DevTools
# protocol (python3-websockets); keeps browser_scratch/report.png. Label browser; in CI's default run.
add_executable(millviz_report_fixture report_fixture.cpp)
target_link_libraries(millviz_report_fixture PRIVATE millviz_figures millviz_output millviz_util)
add_test(NAME browser_report COMMAND ${MILLVIZ_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser_report.py $<TARGET_FILE:millviz>
                                     ${CMAKE_CURRENT_BINARY_DIR}/browser_scratch $<TARGET_FILE:millviz_report_fixture>)
set_tests_properties(browser_report PROPERTIES LABELS browser TIMEOUT ${MILLVIZ_TIMEOUT_300})

add_test(NAME cli_progress COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_progress.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/progress_scratch)
set_tests_properties(cli_progress PROPERTIES LABELS unit)

add_test(NAME cli_gl_backends COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_gl_backends.sh $<TARGET_FILE:millviz> ${CMAKE_CURRENT_BINARY_DIR}/gl_backends_scratch)
set_tests_properties(cli_gl_backends PROPERTIES LABELS image)

# Seconds the longest tests take (in the sanitized build where they run there, else in this one; 2 cores):
# with no measured costs (a fresh build folder) ctest starts the costliest first, so that no long test is
# left to run alone at the end while the other core idles (docs/testing.md "Time of the whole suite").
set(millviz_test_costs stiff_suite 60 cli_study 72 cli_ensemble 55 cli_table1 53 python_module 36 cli_cluster 33
                       browser_report 23 cli_shared_cache 21 cli_resume 20 cli_progress 18 cli_determinism 15)
while(millviz_test_costs)
  list(POP_FRONT millviz_test_costs name cost)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${cost})
  endif()
endwhile()
