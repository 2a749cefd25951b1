# test_shape: included by tests/CMakeLists.txt after find_package(GTest) and include(GoogleTest).
add_executable(test_shape
  ${CMAKE_CURRENT_LIST_DIR}/test_polyhedron_ops.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_voronoi_column.cpp)
target_link_libraries(test_shape PRIVATE runout_shape GTest::gtest_main)
gtest_discover_tests(test_shape)
