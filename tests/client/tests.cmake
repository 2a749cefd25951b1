# End-to-end tests of the runout CLI. Included by tests/CMakeLists.txt; CMAKE_CURRENT_LIST_DIR is this
# file's folder (tests/client), as in tests/proto/tests.cmake.
add_test(NAME cli_run
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/cli_test.sh $<TARGET_FILE:runout> ${CMAKE_SOURCE_DIR})
# Runs three short columns (one Voronoi, built with CGAL): well under a minute on a CI core.
set_tests_properties(cli_run PROPERTIES TIMEOUT 600 LABELS "client;e2e")
