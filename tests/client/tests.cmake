# Tests of the runout CLI. Included by tests/CMakeLists.txt; CMAKE_CURRENT_LIST_DIR is this file's folder
# (tests/client), as in tests/proto/tests.cmake.
add_test(NAME cli_run
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/cli_test.sh $<TARGET_FILE:runout> ${CMAKE_SOURCE_DIR})
# Runs three short columns (one Voronoi, built with CGAL): well under a minute on a CI core.
set_tests_properties(cli_run PROPERTIES TIMEOUT 600 LABELS "client;e2e")

# Unit tests: argument helpers and printing (pure), and the transport and watch loop against an in-process
# fake server (a ROUTER on tcp://127.0.0.1:*, the bound port read back).
add_executable(test_client
  ${CMAKE_CURRENT_LIST_DIR}/test_analyze.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_args.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_keys.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_printing.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_transport.cpp
)
target_link_libraries(test_client PRIVATE runout_client GTest::gtest_main)
gtest_discover_tests(test_client TEST_PREFIX "test_client." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS client)

if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(test_client PRIVATE -Wno-restrict)  # GCC bug 105329, see client/client.cmake
endif()
# Against the real server, when its target exists.
if(TARGET runoutd)
  add_test(NAME cli_service
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/service_test.sh $<TARGET_FILE:runout> $<TARGET_FILE:runoutd>
                   ${CMAKE_SOURCE_DIR})
  set_tests_properties(cli_service PROPERTIES TIMEOUT 300 LABELS "client;e2e")  # about 5 s
  # CURVE keys end to end: keygen, runoutd --users, the client's key options and refusals (about 10 s).
  add_test(NAME cli_auth
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/auth_test.sh $<TARGET_FILE:runout> $<TARGET_FILE:runoutd>)
  set_tests_properties(cli_auth PROPERTIES TIMEOUT 120 LABELS "client;e2e")
endif()

# analyze and plot on planted local summaries (gnuplot draws the figures): a few seconds.
add_test(NAME cli_analyze COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/analyze_test.sh $<TARGET_FILE:runout>)
set_tests_properties(cli_analyze PROPERTIES TIMEOUT 120 LABELS "client;e2e")
