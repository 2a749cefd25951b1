# Unit tests of server/ modules. Included from tests/CMakeLists.txt (after find_package(GTest)).
# test_store: the SQLite job store (docs/job-store.md); SQLite is linked directly to inspect the file.
# Imported targets are directory-scoped, so SQLite is found again here.
find_package(SQLite3 REQUIRED)
add_executable(test_store
  ${CMAKE_CURRENT_LIST_DIR}/test_job_store.cpp
)
target_link_libraries(test_store PRIVATE runout_store SQLite::SQLite3 GTest::gtest_main)
gtest_discover_tests(test_store TEST_PREFIX "test_store." DISCOVERY_TIMEOUT 60)
include(${CMAKE_CURRENT_LIST_DIR}/server_tests.cmake)
