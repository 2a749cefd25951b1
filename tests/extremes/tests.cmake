# The extremes matrix (tests/extremes/test_extremes.cpp): small in CI (about two minutes), full with
# RUNOUT_EXTREMES_FULL=1 (bench/extremes.sh).
add_executable(test_extremes ${CMAKE_CURRENT_LIST_DIR}/test_extremes.cpp)
target_link_libraries(test_extremes PRIVATE runout_pipeline GTest::gtest_main)
gtest_discover_tests(test_extremes TEST_PREFIX "test_extremes." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS "engine;extremes" TIMEOUT 600)
