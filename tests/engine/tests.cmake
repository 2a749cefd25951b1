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
  ${CMAKE_CURRENT_LIST_DIR}/test_column_progress.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_record.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_sleep.cpp)
target_link_libraries(test_engine PRIVATE runout_engine GTest::gtest_main)
# The prefix lets `ctest -R test_engine` select this suite.
gtest_discover_tests(test_engine TEST_PREFIX "test_engine." PROPERTIES TIMEOUT 600)

# test_patch: the contact geometry of the patch law (engine/src/narrow/patch.h, a private header), alone so it
# builds and runs without the solver tests.
add_executable(test_patch ${CMAKE_CURRENT_LIST_DIR}/narrow/test_patch.cpp ${CMAKE_CURRENT_LIST_DIR}/narrow/alloc_counter.cpp)
target_include_directories(test_patch PRIVATE ${CMAKE_SOURCE_DIR}/engine/src)
target_link_libraries(test_patch PRIVATE runout_engine GTest::gtest_main)
gtest_discover_tests(test_patch TEST_PREFIX "test_patch.")
