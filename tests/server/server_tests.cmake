# test_server: runoutd end to end (real runoutd and runout-worker processes over tcp://127.0.0.1 port 0)
# and its request handlers alone. test_python_client: examples/python_client.py against a real runoutd.
# Included from tests/server/tests.cmake. docs/server.md lists what each test shows.
find_package(cppzmq REQUIRED)
add_executable(test_server
  ${CMAKE_CURRENT_LIST_DIR}/test_server_handlers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_jobs.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_crash.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_errors.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_auth.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_auth_units.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_store_safety.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_server_limits.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_worker_protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_backend_units.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_remote_units.cpp
)
target_link_libraries(test_server PRIVATE runout_runoutd cppzmq GTest::gtest_main)
# test_remote_units.cpp drives the remote backend (internal to runoutd) without sockets.
target_include_directories(test_server PRIVATE ${CMAKE_SOURCE_DIR}/server/runoutd/src)
target_compile_definitions(test_server PRIVATE RUNOUTD_PATH="$<TARGET_FILE:runoutd>")
add_dependencies(test_server runoutd runout-worker)
gtest_discover_tests(test_server TEST_PREFIX "test_server." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_test(NAME test_python_client
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test_python_client.sh $<TARGET_FILE:runoutd>
                 ${CMAKE_SOURCE_DIR}/examples/python_client.py)
set_tests_properties(test_python_client PROPERTIES TIMEOUT 120)

# The Slurm backend against a real one-node Slurm (tests/slurm/cluster.sh): skipped (77) only where Slurm
# cannot start; RUNOUT_SLURM_REQUIRED=1 makes that a failure. Alone: it loads both cores for minutes.
add_test(NAME slurm_backend COMMAND bash ${CMAKE_SOURCE_DIR}/tests/slurm/backend_test.sh $<TARGET_FILE:runoutd>)
set_tests_properties(slurm_backend PROPERTIES TIMEOUT 1200 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# The remote backend with real remote workers in network namespaces (tests/remote/remote_test.sh):
# skipped (77) only where namespaces cannot be made (not root, no iproute2); RUNOUT_REMOTE_REQUIRED=1
# makes that a failure. Serial: it uses the fixed test network 10.77.0.0/24.
add_test(NAME remote_backend
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/remote/remote_test.sh $<TARGET_FILE:runoutd>
                 $<TARGET_FILE:runout-worker> $<TARGET_FILE:runout>)
set_tests_properties(remote_backend PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
