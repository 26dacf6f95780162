find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(millviz_unit_tests test_kinematics.cpp test_contacts.cpp test_energy.cpp test_frames.cpp)
target_link_libraries(millviz_unit_tests PRIVATE millviz_sim GTest::gtest_main)
gtest_discover_tests(millviz_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
