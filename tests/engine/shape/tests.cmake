# test_shape: included by tests/CMakeLists.txt after find_package(GTest) and include(GoogleTest).
add_executable(test_shape
  ${CMAKE_CURRENT_LIST_DIR}/polyhedron_ops_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/voronoi_column_test.cpp)
target_link_libraries(test_shape PRIVATE runout_shape GTest::gtest_main)
gtest_discover_tests(test_shape)
