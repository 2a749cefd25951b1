add_executable(test_analysis
  ${CMAKE_CURRENT_LIST_DIR}/test_fits.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_correlation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_profile.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_energy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_force_network.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_scaling.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_study.cpp
)
target_link_libraries(test_analysis PRIVATE runout_analysis GTest::gtest_main)
gtest_discover_tests(test_analysis TEST_PREFIX "test_analysis.")

# shared/base (no dependencies beyond the standard library).
add_executable(test_shared_base ${CMAKE_CURRENT_LIST_DIR}/test_hex.cpp)
target_link_libraries(test_shared_base PRIVATE runout_shared_base GTest::gtest_main)
gtest_discover_tests(test_shared_base TEST_PREFIX "test_shared_base.")
