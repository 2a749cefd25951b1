# test_engine: included by tests/CMakeLists.txt after find_package(GTest) and include(GoogleTest).
# Physics against closed forms (PHYSICS.md 3-4), contact geometry edge cases, determinism and the
# numerical guard of the column run.
add_executable(test_engine
  ${CMAKE_CURRENT_LIST_DIR}/test_restitution.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_friction.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_energy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_rotation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_contacts_geometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_column.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_record.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_sleep.cpp
  ${CMAKE_CURRENT_LIST_DIR}/step/test_golden_trajectory.cpp)
target_link_libraries(test_engine PRIVATE runout_engine GTest::gtest_main)
# The prefix lets `ctest -R test_engine` select this suite.
gtest_discover_tests(test_engine TEST_PREFIX "test_engine." PROPERTIES TIMEOUT 600)
