# Unit tests of proto/ (the JSON codecs). Included from tests/CMakeLists.txt.
add_executable(test_proto
  ${CMAKE_CURRENT_LIST_DIR}/test_column_config.cpp
)
target_link_libraries(test_proto PRIVATE runout_proto GTest::gtest_main)
# The example configs in examples/ are decoded by the tests.
target_compile_definitions(test_proto PRIVATE RUNOUT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(test_proto DISCOVERY_TIMEOUT 60)
