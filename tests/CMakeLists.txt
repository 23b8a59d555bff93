find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(dobibs_tests
  test_trajectory.cpp
  test_plant.cpp
  test_wind.cpp
  test_controller.cpp
  test_error_dynamics.cpp
  test_config.cpp
  test_simulator.cpp)
target_link_libraries(dobibs_tests PRIVATE dobibs_cli GTest::gtest_main)
target_compile_options(dobibs_tests PRIVATE ${DOBIBS_WARNINGS})
target_compile_definitions(dobibs_tests PRIVATE DOBIBS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(dobibs_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
